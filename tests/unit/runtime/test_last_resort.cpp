// The last resort (runtime/last_resort.h): a process that dies mid-motion (a SIGSEGV, an
// abort, an exception escaping a noexcept function) writes 0 V and disables the amplifier on
// its way out. Each case runs the daemon's ControlCore in a forked child until the arm is
// driven, kills it the way named, and reads the child's last HAL writes from shared memory.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <memory>
#include <stdexcept>

#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/last_resort.h"
#include "runtime/offline_sim.h"
#include "support/fake_hal.h"
#include "support/test_support.h"
#ifdef ARMCTL_HAVE_COMEDI
#include "support/comedi_fixtures.h"
#endif

namespace armctl {
namespace last_resort_test {

// What the child's HAL did last, in memory the parent still sees after the child died.
struct SharedOutputs {
  int writes = 0;             // write() calls with a non-zero command
  double last_u[2] = {};      // the last voltage written [V] (write or write_zero)
  double max_abs_u = 0.0;     // the largest |u| written before the end [V]
  bool enabled = false;       // the amplifier enable as last set
  int ao_code[2] = {-1, -1};  // the fake Comedi device's AO codes after the last instruction
};

SharedOutputs* shared() {
  static SharedOutputs* s = [] {
    void* p = mmap(nullptr, sizeof(SharedOutputs), PROT_READ | PROT_WRITE,
                   MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    return static_cast<SharedOutputs*>(p);
  }();
  return s;
}

enum class Death { kSegfault, kAbort, kThrowInNoexcept, kSignalFromOutside };

void throw_runtime_error() { throw std::runtime_error("escaped"); }
// Through a pointer the compiler cannot see through: the throw reaches the noexcept boundary
// at run time, as a bug would.
void (*volatile g_thrower)() = throw_runtime_error;
void call_noexcept() noexcept { g_thrower(); }

[[noreturn]] void die(Death how) {
  switch (how) {
    case Death::kSegfault: {
      // A real invalid access, not a raise(): a page mapped with no access at all (a null
      // pointer would be caught first by UBSan in the sanitizer builds).
      void* page = mmap(nullptr, 4096, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      *static_cast<volatile int*>(page) = 1;
      break;
    }
    case Death::kAbort:
      std::abort();
    case Death::kThrowInNoexcept:
      call_noexcept();
      break;
    case Death::kSignalFromOutside:
      kill(getpid(), SIGSEGV);  // as `kill -SEGV PID` would
      break;
  }
  std::_Exit(3);  // not reached
}

// Runs `drive` in a child (it arms the last resort and ticks until the arm is driven, then
// dies `how`); returns the child's wait status.
int run_child(const std::function<void()>& drive) {
  *shared() = SharedOutputs{};
  const pid_t pid = fork();
  if (pid == 0) {
    drive();
    std::_Exit(4);  // drive() must not return
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

void expect_died_safe(int status, int signal) {
  ASSERT_TRUE(WIFSIGNALED(status))
      << "exit status " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  EXPECT_EQ(WTERMSIG(status), signal) << "the signal is re-raised with its default action";
  const SharedOutputs& s = *shared();
  EXPECT_GT(s.writes, 10) << "the arm was not driven before the crash";
  EXPECT_GT(s.max_abs_u, 0.05);
  EXPECT_EQ(s.last_u[0], 0.0) << "the last voltage written is 0 V";
  EXPECT_EQ(s.last_u[1], 0.0);
  EXPECT_FALSE(s.enabled) << "the amplifier is disabled";
}

// Every output and enable of the child's HAL mirrored into shared memory.
void mirror_outputs(test::FakeHal& hal) {
  hal.on_output = [](const Eigen::Vector2d& u) {
    SharedOutputs& s = *shared();
    s.last_u[0] = u(0);
    s.last_u[1] = u(1);
    s.max_abs_u = std::max(s.max_abs_u, u.cwiseAbs().maxCoeff());
    if (u.cwiseAbs().maxCoeff() > 0.0) ++s.writes;
  };
  hal.on_enable = [](bool on) { shared()->enabled = on; };
}

// The daemon's order on `inner`, mirrored: the core primed, the last resort armed (and disarmed
// at once for an orderly end), start, `ticks` ticks that must reach Running, then death `how`.
[[noreturn]] void drive_then_die(const Config& cfg, Hal& inner, FaultInjector* faults,
                                 std::uint64_t ticks, Death how, bool disarm_first = false) {
  test::FakeHal hal(inner);
  mirror_outputs(hal);
  ControlCore core(cfg, hal, faults);
  core.prime();
  arm_last_resort(&hal, &core, nullptr, 1'000'000);
  if (disarm_first) disarm_last_resort();
  core.command(Command::kStart);
  TickRecord rec;
  for (std::uint64_t k = 0; k < ticks; ++k) core.tick(k, rec);
  if (rec.state != LoopState::kRunning) std::_Exit(5);
  die(how);
}

// The simulated plant, ControlCore at 1 kHz, 200 ticks of tracking, then death.
[[noreturn]] void drive_sim(Death how, bool disarm_first = false) {
  const std::shared_ptr<const Config> cfg = test::shipped_sim_config();
  SimHal sim(sim_plant_params(cfg->plant, cfg->loop.period_s));
  drive_then_die(*cfg, sim, &sim, 200, how, disarm_first);
}

TEST(LastResort, ASegfaultMidMotionWritesZeroVolts) {
  expect_died_safe(run_child([] { drive_sim(Death::kSegfault); }), SIGSEGV);
}

TEST(LastResort, AnAbortMidMotionWritesZeroVolts) {
  expect_died_safe(run_child([] { drive_sim(Death::kAbort); }), SIGABRT);
}

TEST(LastResort, AnExceptionEscapingNoexceptWritesZeroVolts) {
  expect_died_safe(run_child([] { drive_sim(Death::kThrowInNoexcept); }), SIGABRT);
}

TEST(LastResort, ASignalSentFromOutsideWritesZeroVolts) {
  expect_died_safe(run_child([] { drive_sim(Death::kSignalFromOutside); }), SIGSEGV);
}

// The handler also tells the loop: the core's next tick is a fault at 0 V, whatever a tick in
// flight was about to write.
TEST(LastResort, NotArmedTheCrashIsPlainAndNothingIsWritten) {
  const int status = run_child([] { drive_sim(Death::kAbort, /*disarm_first=*/true); });
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGABRT);
  EXPECT_NE(shared()->last_u[0], 0.0) << "disarmed: the handler must not touch the HAL";
}

#ifdef ARMCTL_HAVE_COMEDI
// Hands the backend the fake device and mirrors the AO codes into shared memory after every
// instruction list, so that the parent sees what the device held when the child died.
std::unique_ptr<comedi::ComediDevice> mirrored_device(comedi::FakeComediDevice& f, unsigned ao) {
  return std::make_unique<test::BorrowedDevice>(f, [ao](const comedi::FakeComediDevice& d) {
    shared()->ao_code[0] = static_cast<int>(d.value(ao, 0));
    shared()->ao_code[1] = static_cast<int>(d.value(ao, 1));
  });
}

// The rig's backend (config/rig.yaml on a fake Sensoray 626): after a SIGSEGV mid-motion the
// device holds the zero-volt code on both D/As.
TEST(LastResort, OnTheComediBackendTheDeviceIsLeftAtZeroVolts) {
  const ConfigResult r = load_config(test::source_path("config/rig.yaml"));
  ASSERT_TRUE(r.config) << test::joined(r.errors);
  const Config& cfg = *r.config;
  const unsigned ao = static_cast<unsigned>(cfg.hal.comedi.dacs[0].subdevice);
  int zero_code[2] = {-1, -1};
  {
    comedi::FakeComediDevice f(comedi::s626_device_info());
    comedi::ComediHal hal(cfg.hal.comedi, mirrored_device(f, ao));
    (void)hal.write_zero();
    zero_code[0] = static_cast<int>(f.value(ao, 0));
    zero_code[1] = static_cast<int>(f.value(ao, 1));
  }
  const int status = run_child([&cfg, ao] {
    comedi::FakeComediDevice f(comedi::s626_device_info());
    comedi::ComediHal comedi_hal(cfg.hal.comedi, mirrored_device(f, ao));
    Config running = cfg;
    running.run.approach = ApproachMode::kNone;  // Running from the first tick
    running.run.max_start_offset_m = 0.17;       // from q(0), 160 mm off the circle's start
    // The fake's encoders never move, so the command grows; 50 ticks stay below the frozen-
    // encoder limit.
    drive_then_die(running, comedi_hal, nullptr, 50, Death::kSegfault);
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  EXPECT_EQ(WTERMSIG(status), SIGSEGV);
  EXPECT_GT(shared()->max_abs_u, 0.0) << "the arm was not driven before the crash";
  EXPECT_EQ(shared()->ao_code[0], zero_code[0]) << "D/A 0 not at its 0 V code";
  EXPECT_EQ(shared()->ao_code[1], zero_code[1]) << "D/A 1 not at its 0 V code";
  EXPECT_FALSE(shared()->enabled);
}
#endif

}  // namespace last_resort_test
}  // namespace armctl
