// The parts that run on more than one thread, each driven the way the daemon drives it, with
// both sides busy at once: the telemetry writer draining the ring, the status snapshot read
// while the loop publishes, and configurations handed to a running loop and freed after. They
// assert what must hold; run under ThreadSanitizer (scripts/sanitize thread) they also prove
// the handovers free of data races.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "runtime/periodic_loop.h"
#include "runtime/seqlock.h"
#include "runtime/spsc_ring.h"
#include "runtime/telemetry_csv.h"
#include "runtime/telemetry_writer.h"
#include "support/sim_loop.h"
#include "support/test_support.h"

namespace armctl {
namespace {

// A disk that fills up (here /dev/full: every write fails with ENOSPC) must not go unnoticed:
// the writer says what failed, counts only rows that reached the file and keeps its
// statistics; the loop never waits for it.
TEST(ThreadedTelemetry, AFailedWriteIsReportedAndNotCountedAsWritten) {
  SpscRing<TickRecord> ring(1024);
  TelemetryWriter writer(ring, "/dev/full", 1, 0.0);
  EXPECT_EQ(writer.error(), "");
  writer.start();
  TickRecord r;
  r.state = LoopState::kRunning;
  for (std::uint64_t k = 0; k < 500; ++k) {
    r.tick = k;
    r.ec_m = k % 2 ? 1e-3 : -1e-3;
    while (!ring.push(r)) std::this_thread::yield();
  }
  writer.stop();
  EXPECT_EQ(writer.rows_written(), 0u);
  EXPECT_NE(writer.error().find("/dev/full: telemetry write failed (No space left on device)"),
            std::string::npos)
      << writer.error();
  EXPECT_DOUBLE_EQ(writer.contour_pp_m(), 2e-3) << "the statistics go on without the file";
  EXPECT_EQ(ring.size(), 0u) << "the writer kept draining the ring";
}

// The ticks in a telemetry file, after checking that it starts with the header.
std::vector<std::uint64_t> ticks_in(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::uint64_t> ticks;
  if (!std::getline(in, line) || line.rfind("tick,t,state,", 0) != 0) return ticks;
  while (std::getline(in, line)) ticks.push_back(std::strtoull(line.c_str(), nullptr, 10));
  return ticks;
}

// How many times a file rotates when these records are written at this limit: the row that
// takes a file to max_bytes is the last in it (TelemetryWriter's guarantee, independent of
// how fast or how often the writer drains).
std::uint64_t expected_rotations(const std::vector<TickRecord>& records, std::uint64_t max_bytes) {
  std::uint64_t rotations = 0;
  std::uint64_t bytes = csv_header_bytes(true);
  char row[kCsvRowMaxBytes];
  for (const TickRecord& r : records) {
    bytes += format_csv_row(row, r, true);
    if (bytes >= max_bytes) {
      ++rotations;
      bytes = csv_header_bytes(true);
    }
  }
  return rotations;
}

// A long run's telemetry is bounded: at max_bytes the file moves to PATH.1 (PATH.1 to PATH.2,
// the oldest beyond `keep` goes), and the files left hold the newest rows, whole and in order.
// The writer drains on its own schedule while the producer pauses now and then; the outcome
// must not depend on either.
TEST(ThreadedTelemetry, FilesRotateAtTheLimitKeepingTheNewestInOrder) {
  char dir_template[] = "/tmp/armctl-rotate-XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string path = std::string(dir_template) + "/run.csv";
  const std::string previous_run = "tick,t,state,the previous run\n";
  std::ofstream(path) << previous_run;
  SpscRing<TickRecord> ring(1024);
  constexpr std::uint64_t kRecords = 6000;
  constexpr std::uint64_t kMaxBytes = 64 << 10;
  std::vector<TickRecord> records(kRecords);
  for (std::uint64_t k = 0; k < kRecords; ++k) {
    records[k].state = LoopState::kRunning;
    records[k].tick = k;
    records[k].t_s = static_cast<double>(k) * 1e-3;
    records[k].u = {std::sin(0.01 * static_cast<double>(k)), 0.5};
  }
  const std::uint64_t expected = expected_rotations(records, kMaxBytes);
  ASSERT_GE(expected, 3u) << "the test must rotate past keep = 2";
  {
    TelemetryWriter writer(ring, path, 1, 0.0, {kMaxBytes, 2});
    {
      std::ifstream previous(path + ".1");
      std::string line;
      ASSERT_TRUE(std::getline(previous, line));
      EXPECT_EQ(line + "\n", previous_run) << "a restart keeps the last run's file";
    }
    writer.start();
    for (std::uint64_t k = 0; k < kRecords; ++k) {
      while (!ring.push(records[k])) std::this_thread::yield();
      if (k % 1000 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    writer.stop();
    EXPECT_EQ(writer.rows_written(), kRecords);
    EXPECT_EQ(writer.rotations(), expected);
    EXPECT_EQ(writer.error(), "");
  }
  EXPECT_FALSE(std::ifstream(path + ".3").good()) << "only keep = 2 files are kept";
  const std::vector<std::uint64_t> older = ticks_in(path + ".2"), old = ticks_in(path + ".1"),
                                   now = ticks_in(path);
  ASSERT_FALSE(older.empty());
  ASSERT_FALSE(old.empty());
  // `now` may hold the header alone: the last row can end exactly at a rotation.
  std::vector<std::uint64_t> all = older;
  all.insert(all.end(), old.begin(), old.end());
  all.insert(all.end(), now.begin(), now.end());
  bool consecutive = true;
  for (std::size_t i = 1; i < all.size(); ++i)
    consecutive = consecutive && all[i] == all[i - 1] + 1;
  EXPECT_TRUE(consecutive) << "rows lost or reordered across the files";
  EXPECT_EQ(all.back(), kRecords - 1);
  for (const std::string& rotated : {path + ".1", path + ".2"}) {
    const std::uintmax_t size = std::filesystem::file_size(rotated);
    EXPECT_GE(size, kMaxBytes) << rotated;
    EXPECT_LT(size, kMaxBytes + kCsvRowMaxBytes)
        << rotated << ": past the limit by more than a row";
  }
  EXPECT_LT(std::filesystem::file_size(path), kMaxBytes);
  std::filesystem::remove_all(dir_template);
}

// A file that is not telemetry (a config named by mistake) is neither renamed nor overwritten.
TEST(ThreadedTelemetry, AFileThatIsNotTelemetryIsRefusedAndKept) {
  char dir_template[] = "/tmp/armctl-notcsv-XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string path = std::string(dir_template) + "/sim.yaml";
  std::ofstream(path) << "loop:\n  period_s: 0.001\n";
  SpscRing<TickRecord> ring(16);
  for (const std::uint64_t max_bytes : {std::uint64_t{0}, std::uint64_t{1} << 20}) {
    try {
      TelemetryWriter writer(ring, path, 1, 0.0, {max_bytes, 2});
      ADD_FAILURE() << "accepted a config file as the telemetry path (max_bytes " << max_bytes
                    << ")";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": exists and is not armctl telemetry"),
                std::string::npos)
          << e.what();
    }
  }
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "loop:") << "the file was changed";
  EXPECT_FALSE(std::filesystem::exists(path + ".1")) << "the file was moved aside";
  std::filesystem::remove_all(dir_template);
}

// A FIFO with no reader is refused at once (it would block open(2)); with a reader that never
// reads, the writer loses rows (counted) instead of blocking, and stop() returns.
TEST(ThreadedTelemetry, AFifoNeverBlocksTheWriter) {
  char dir_template[] = "/tmp/armctl-fifo-XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string path = std::string(dir_template) + "/fifo";
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  SpscRing<TickRecord> ring(1024);
  try {
    TelemetryWriter writer(ring, path, 1, 0.0);
    ADD_FAILURE() << "a FIFO with no reader was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": telemetry path is a FIFO with no reader (start the reader first)");
  }
  const int reader = ::open(path.c_str(), O_RDONLY | O_NONBLOCK);  // opens, never reads
  ASSERT_GE(reader, 0);
  {
    TelemetryWriter writer(ring, path, 1, 0.0);
    writer.start();
    TickRecord r;
    r.state = LoopState::kRunning;
    // 5000 rows of ~300 bytes: several times a pipe's 64 KiB.
    for (std::uint64_t k = 0; k < 5000; ++k) {
      r.tick = k;
      while (!ring.push(r)) std::this_thread::yield();
    }
    writer.stop();  // returns: nothing blocks on the full pipe
    EXPECT_GT(writer.sink_dropped(), 0u);
    EXPECT_EQ(writer.rows_written() + writer.sink_dropped(), 5000u)
        << "every row is either written whole or counted as dropped";
    EXPECT_EQ(writer.error(), "");
  }
  ::close(reader);
  std::filesystem::remove_all(dir_template);
}

// The black box keeps the last `capacity` ticks, whatever the decimation, and writes them when
// a fault latches: the file ends with the fault tick; only one per fault.
TEST(ThreadedTelemetry, TheBlackBoxHoldsTheLastTicksUpToTheFault) {
  char dir_template[] = "/tmp/armctl-bb-XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  SpscRing<TickRecord> ring(1024);
  TelemetryWriter writer(ring, "", 100, 0.0);  // no file, and decimation would hide ticks
  writer.set_black_box({300, dir_template});
  writer.start();
  TickRecord r;
  for (std::uint64_t k = 0; k < 1000; ++k) {
    r.tick = k;
    r.state = k < 900 ? LoopState::kRunning : LoopState::kFault;
    r.u = {k < 900 ? 1.0 : 0.0, 0.0};
    while (!ring.push(r)) std::this_thread::yield();
  }
  writer.stop();
  EXPECT_EQ(writer.black_boxes(), 1u) << "one fault, one black box";
  const std::string path = writer.last_black_box();
  EXPECT_NE(path.find(std::string(dir_template) + "/blackbox-"), std::string::npos) << path;
  EXPECT_NE(path.find("-tick900.csv"), std::string::npos) << path;
  const std::vector<std::uint64_t> ticks = ticks_in(path);
  ASSERT_EQ(ticks.size(), 300u);
  EXPECT_EQ(ticks.front(), 601u);
  EXPECT_EQ(ticks.back(), 900u) << "the last row is the fault tick";
  std::filesystem::remove_all(dir_template);
}

// A device or a pipe is written as it is: never renamed, whatever the limit.
TEST(ThreadedTelemetry, ADeviceIsNeverRotated) {
  SpscRing<TickRecord> ring(1024);
  TelemetryWriter writer(ring, "/dev/null", 1, 0.0, {1, 2});
  TickRecord r;
  for (std::uint64_t k = 0; k < 100; ++k) {
    r.tick = k;
    ASSERT_TRUE(ring.push(r));
  }
  writer.stop();
  EXPECT_EQ(writer.rows_written(), 100u);
  EXPECT_EQ(writer.rotations(), 0u);
  EXPECT_EQ(writer.error(), "");
  EXPECT_FALSE(std::filesystem::exists("/dev/null.1"));
}

TEST(ThreadedTelemetry, WriterThreadWritesEveryRecordTheLoopPushesInOrder) {
  char dir_template[] = "/tmp/armctl-threads-XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string path = std::string(dir_template) + "/run.csv";
  SpscRing<TickRecord> ring(1024);
  constexpr std::uint64_t kRecords = 100'000;
  {
    TelemetryWriter writer(ring, path, 1, 0.0);
    writer.start();
    std::thread loop([&] {
      TickRecord r;
      r.state = LoopState::kRunning;
      for (std::uint64_t k = 0; k < kRecords; ++k) {
        r.tick = k;
        r.t_s = static_cast<double>(k) * 1e-3;
        while (!ring.push(r)) std::this_thread::yield();  // here every record must get through
      }
    });
    loop.join();
    writer.stop();
    EXPECT_EQ(writer.rows_written(), kRecords);
  }
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));  // the header
  std::uint64_t rows = 0;
  bool in_order = true;
  while (std::getline(in, line)) {
    in_order = in_order && std::strtoull(line.c_str(), nullptr, 10) == rows;
    ++rows;
  }
  EXPECT_EQ(rows, kRecords);
  EXPECT_TRUE(in_order);
  std::remove(path.c_str());
  rmdir(dir_template);
}

TEST(ThreadedStatus, SnapshotReadsAreNeverTorn) {
  SeqLock<TickRecord> snapshot;
  constexpr std::uint64_t kStores = 200'000;
  std::thread loop([&] {
    TickRecord r;
    for (std::uint64_t k = 1; k <= kStores; ++k) {
      r.tick = k;
      const auto x = static_cast<double>(k);
      r.q = {x, -x};
      r.u = {2.0 * x, 3.0 * x};
      snapshot.store(r);
    }
  });
  std::uint64_t reads = 0, torn = 0, last = 0, backwards = 0;
  TickRecord r;
  while (last < kStores) {
    if (!snapshot.load(r)) continue;
    ++reads;
    const auto x = static_cast<double>(r.tick);
    if (r.q[0] != x || r.q[1] != -x || r.u[0] != 2.0 * x || r.u[1] != 3.0 * x) ++torn;
    if (r.tick < last) ++backwards;
    last = r.tick;
  }
  loop.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_GT(reads, 0u);
}

TEST(ThreadedReload, ConfigurationsHandedToARunningLoopAreAppliedAndRetiredOnce) {
  const auto shipped = test::shipped_sim_config();
  ASSERT_TRUE(shipped);
  test::SimLoop sim(shipped, 1024, 1024);
  ControlCore& core = sim.core;
  SpscRing<TickRecord>& telemetry = sim.telemetry;
  SpscRing<LoopEvent>& events = sim.events;
  PeriodicLoop& loop = sim.loop;

  // The supervisor's side: offer a new configuration (a live-reloadable gain changed), wait
  // until the loop lets go of the old one, free it. The loop thread runs meanwhile.
  std::atomic<bool> done{false};
  std::thread loop_thread([&] {
    while (!done.load(std::memory_order_acquire)) {
      loop.run_ticks(10);
      TickRecord r;
      while (telemetry.pop(r)) {
      }
      LoopEvent e;
      while (events.pop(e)) {
      }
    }
  });
  constexpr int kReloads = 200;
  const Config* active = shipped.get();
  std::vector<std::unique_ptr<Config>> owned;
  int retired = 0;
  double last_ki = 0.0;
  for (int i = 0; i < kReloads; ++i) {
    auto next = std::make_unique<Config>(*shipped);
    last_ki = 4.0 + 0.01 * i;
    next->controller.synthetic_velocity.ki = Vec2(last_ki, last_ki);
    while (!core.offer_config(next.get())) std::this_thread::yield();
    const Config* old = nullptr;
    while ((old = core.take_retired()) == nullptr) std::this_thread::yield();
    EXPECT_EQ(old, active) << "the loop must retire exactly the configuration it ran";
    ++retired;
    active = next.get();
    owned.push_back(std::move(next));
  }
  done.store(true, std::memory_order_release);
  loop_thread.join();
  EXPECT_EQ(retired, kReloads);
  EXPECT_EQ(core.config_version(), static_cast<std::uint32_t>(1 + kReloads));
  EXPECT_EQ(&core.config(), active);
  EXPECT_DOUBLE_EQ(core.config().controller.synthetic_velocity.ki(0), last_ki);
  EXPECT_EQ(core.state(), LoopState::kRunning) << to_string(core.fault());
}

}  // namespace
}  // namespace armctl
