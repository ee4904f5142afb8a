#include "daemon/daemon.h"

#include <fcntl.h>
#include <grp.h>
#include <malloc.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spdlog/async.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/inotify.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <future>
#include <memory>
#include <thread>
#include <vector>

#ifdef ARMCTL_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

#include "config/config.h"
#include "config/input_file.h"
#include "config/schema.h"
#include "daemon/backends.h"
#include "daemon/control_server.h"
#include "daemon/peer_access.h"
#include "daemon/unique_fd.h"
#include "protocol/json.h"
#include "protocol/protocol.h"
#include "runtime/alloc/alloc_hook.h"
#include "runtime/control_core.h"
#include "runtime/cpu_sets.h"
#include "runtime/last_resort.h"
#include "runtime/offline_sim.h"
#include "runtime/periodic_loop.h"
#include "runtime/rt_setup.h"
#include "runtime/telemetry_writer.h"

namespace armctl {

namespace {

constexpr std::size_t kTelemetryCapacity = 1u << 15;  // 32 s of ticks at 1 kHz
constexpr std::size_t kEventCapacity = 256;
constexpr std::size_t kHeapPrefault = 64u << 20;
constexpr std::size_t kStackPrefault = 256u << 10;
constexpr double kSettleS = 2.0;  // contouring statistics skip the first 2 s, as simulate does

double elapsed_s(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

void notify(const std::string& msg) {
#ifdef ARMCTL_HAVE_SYSTEMD
  sd_notify(0, msg.c_str());
#else
  (void)msg;
#endif
}

// Writes text to path (create_new: never over an existing file), every step checked, the
// close too: a full disk shows at the flush, not at the write. "" or what failed (strerror).
std::string write_whole_file(const std::string& path, const std::string& text, bool create_new) {
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), create_new ? "wx" : "w");
  const bool written = f != nullptr && std::fputs(text.c_str(), f) >= 0 && std::fflush(f) == 0 &&
                       std::ferror(f) == 0;
  const int write_errno = errno;
  const bool closed = f != nullptr && std::fclose(f) == 0;
  if (written && closed) return "";
  return std::strerror(write_errno != 0 ? write_errno : (errno != 0 ? errno : EIO));
}

// Logs each real-time set-up step; false if any failed (an error under enforce, else a warning).
bool log_rt_steps(const std::vector<RtStep>& steps, bool enforce) {
  bool ok = true;
  for (const RtStep& s : steps) {
    if (s.ok) {
      spdlog::info("real-time: {}: ok ({})", s.name, s.detail);
    } else {
      spdlog::log(enforce ? spdlog::level::err : spdlog::level::warn, "real-time: {}: FAILED: {}",
                  s.name, s.detail);
      ok = false;
    }
  }
  return ok;
}

std::string gains_json(const ControllerConfig& c) {
  JsonObject o;
  const auto add = [&o](const char* key, const Vec2& g) { o.add_pair(key, g(0), g(1)); };
  if (c.type == ControllerKind::kSyntheticVelocity) {
    for_each_gain(c.synthetic_velocity, add);
  } else {
    for_each_gain(c.inverse_dynamics, add);
  }
  return o.str();
}

class Daemon {
 public:
  Daemon(const DaemonOptions& opts, std::shared_ptr<const Config> cfg)
      : opts_(opts), active_(std::move(cfg)) {}
  int run();

 private:
  // run() in four parts: before the loop (signals, CPUs, logging, the HAL, real-time set-up,
  // telemetry, the socket, the core); the loop thread's start; the supervisor's event loop
  // until exit; the orderly end (0 V, the summary). Each returns the exit status (0: go on).
  int set_up();     // the process: signals, CPUs, logging, the HAL, real-time set-up
  int set_up_io();  // telemetry, the black box, the control socket, the core
  int start_loop();
  int supervise();
  int finish(int exit_code);
  void setup_logging();
  std::string handle(const Request& r, const PeerCredentials& peer);
  std::string status_json();
  // {"minor": N, "major": N}: the loop thread's page faults since it began running.
  std::string loop_page_faults_json() const;
  std::string reload(const std::string& file);
  void finish_reload();
  // Waits until the loop has taken what was handed to it (taken() true); false after a bounded
  // time.
  bool wait_for_loop(const std::function<bool()>& taken) const;
  void drain_events();
  // A black box the writer has just written: its status and config beside it, and a log line.
  void finish_black_box();
  void live_line();
  void shutdown_loop();
  // Every wake-up: SIGTERM/SIGINT end the run; any number of SIGHUPs make one reload.
  void handle_signals();
  void watch_config();
  void config_changed();

  DaemonOptions opts_;
  std::shared_ptr<const Config> active_;
  std::shared_ptr<const Config> pending_;
  std::shared_ptr<spdlog::logger> log_;
  std::unique_ptr<Hal> hal_;
  std::unique_ptr<ControlCore> core_;
  MonotonicClock clock_;
  std::unique_ptr<SpscRing<TickRecord>> telemetry_ring_;
  std::unique_ptr<SpscRing<LoopEvent>> events_;
  std::unique_ptr<PeriodicLoop> loop_;
  std::unique_ptr<TelemetryWriter> writer_;
  std::thread loop_thread_;
  std::promise<void> loop_ready_;  // the loop thread's set-up is done (start_loop)
  std::atomic<bool> loop_go_{false};
  std::vector<RtStep> thread_steps_;
  CpuPlan cpus_;              // the loop's CPU and everyone else's
  int loop_tid_ = 0;          // the loop thread's kernel id, for its page-fault counters in /proc
  bool loop_joined_ = false;  // faults_end_ is final (supervisor thread only)
  PageFaults faults_begin_{}, faults_end_{};
  std::uint64_t allocs_begin_ = 0;
  ControlServer server_;
  UniqueFd signal_fd_;
  UniqueFd inotify_fd_;      // run.reload_on_change: the config file's directory
  UniqueFd dma_latency_fd_;  // /dev/cpu_dma_latency, held open while the daemon runs
  std::string watched_name_;
  std::chrono::steady_clock::time_point reload_due_{};
  bool reload_pending_ = false;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::string telemetry_path_;
  bool exiting_ = false;
  bool telemetry_error_logged_ = false;
  bool rt_ok_ = true;  // every real-time step so far succeeded
  std::string last_fault_;
  std::uint64_t black_boxes_seen_ = 0;
  std::string black_box_file_;
  LoopState last_logged_state_ = LoopState::kReady;
};

// Every logged line passes through here: control characters in what came from outside (a
// path, a request, a config value) are escaped, so that nothing logged can forge a line or
// send a terminal escape.
class PrintableSink final : public spdlog::sinks::sink {
 public:
  explicit PrintableSink(std::shared_ptr<spdlog::sinks::sink> inner) : inner_(std::move(inner)) {}
  void log(const spdlog::details::log_msg& msg) override {
    const std::string_view text(msg.payload.data(), msg.payload.size());
    const bool clean = std::none_of(text.begin(), text.end(), [](char ch) {
      const auto c = static_cast<unsigned char>(ch);
      return c < 0x20 || c == 0x7f;
    });
    if (clean) {
      inner_->log(msg);
      return;
    }
    const std::string safe = printable(std::string(text));
    spdlog::details::log_msg copy(msg);
    copy.payload = spdlog::string_view_t(safe.data(), safe.size());
    inner_->log(copy);
  }
  void flush() override { inner_->flush(); }
  void set_pattern(const std::string& pattern) override { inner_->set_pattern(pattern); }
  void set_formatter(std::unique_ptr<spdlog::formatter> f) override {
    inner_->set_formatter(std::move(f));
  }

 private:
  std::shared_ptr<spdlog::sinks::sink> inner_;
};

void Daemon::setup_logging() {
  // The logger's thread inherits the supervisor's housekeeping CPUs; named for ps -L / top -H.
  spdlog::init_thread_pool(8192, 1, [] { pthread_setname_np(pthread_self(), "armctl-log"); });
  auto sink =
      std::make_shared<PrintableSink>(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  log_ = std::make_shared<spdlog::async_logger>("armctld", sink, spdlog::thread_pool(),
                                                spdlog::async_overflow_policy::overrun_oldest);
  // Under systemd the journal stamps the time; keep the level.
  log_->set_pattern(getenv("JOURNAL_STREAM") ? "<%l> %v" : "%H:%M:%S.%e %^%l%$ %v");
  spdlog::set_default_logger(log_);
}

std::string Daemon::loop_page_faults_json() const {
  PageFaults now = faults_end_;
  if (!loop_joined_) {
    const std::optional<PageFaults> live = task_page_faults(loop_tid_);
    if (!live) return "null";
    now = *live;
  }
  JsonObject o;
  o.add("minor", static_cast<long long>(now.minor - faults_begin_.minor))
      .add("major", static_cast<long long>(now.major - faults_begin_.major));
  return o.str();
}

std::string Daemon::status_json() {
  TickRecord r;
  const bool have = loop_->last_record(r);
  const Config& c = *active_;
  const LoopCounters& n = loop_->counters();
  JsonObject o;
  o.add("ok", true)
      .add("state", to_string(core_->state()))
      .add("fault", to_string(core_->fault()))
      .add("tick", static_cast<unsigned long long>(have ? r.tick : 0))
      .add("ticks_run", static_cast<unsigned long long>(n.ticks.load()))
      .add("uptime_s", elapsed_s(started_))
      .add("t_s", have ? r.t_s : 0.0)
      .add("overruns", static_cast<unsigned long long>(n.overruns.load()))
      .add("missed_periods", static_cast<unsigned long long>(n.missed_periods.load()))
      .add("telemetry_dropped", static_cast<unsigned long long>(n.telemetry_dropped.load()))
      .add("telemetry_rows", static_cast<unsigned long long>(writer_->rows_written()))
      .add("telemetry_file", telemetry_path_)
      .add("telemetry_error", writer_->error())
      .add("telemetry_rotations", static_cast<unsigned long long>(writer_->rotations()))
      .add("telemetry_sink_dropped", static_cast<unsigned long long>(writer_->sink_dropped()))
      .add("blackbox_file", black_box_file_)
      .add("blackboxes", static_cast<unsigned long long>(black_boxes_seen_))
      .raw("loop_allocations",
           allocations_counted() ? std::to_string(counted_allocations() - allocs_begin_) : "null")
      .raw("loop_page_faults", loop_page_faults_json())
      // Bytes of heap in use by the whole process (glibc's mallinfo2, on this thread): flat in
      // steady state, so a soak sees a leak even inside the prefaulted, locked heap.
      .add("heap_in_use_bytes", static_cast<unsigned long long>(mallinfo2().uordblks))
      .raw("loop_cpu", cpus_.loop_cpu >= 0 ? std::to_string(cpus_.loop_cpu) : "null")
      .add("housekeeping_cpus", cpu_list_text(cpus_.housekeeping))
      .add("allowed_cpus", cpu_list_text(cpus_.allowed))
      .add("hal", hal_->name())
      .add("controller", to_string(c.controller.type))
      .raw("gains", gains_json(c.controller))
      .add("config_file", c.source_path)
      .add("started_config_file", opts_.config_path)
      .add("config_hash", c.hash)
      .add("config_version", core_->config_version())
      .add("config_applied_tick", static_cast<unsigned long long>(core_->applied_tick()))
      .raw("wake_latency_us", timing_json(loop_->wake_latency().summary()))
      .raw("exec_us", timing_json(loop_->exec_time().summary()))
      .add_pair("q", r.q[0], r.q[1])
      .add_pair("y", r.y[0], r.y[1])
      .add_pair("y_d", r.yd[0], r.yd[1])
      .add_pair("u", r.u[0], r.u[1])
      .add("ec_m", r.ec_m)
      .add("contour_pp_m", writer_->contour_pp_m())
      .add("contour_rms_m", writer_->contour_rms_m())
      .add("contour_true_pp_m", writer_->contour_true_pp_m())
      .add("settle_s", kSettleS);
  if (!have) o.add("note", "no tick has run yet");
  return o.str();
}

std::string Daemon::reload(const std::string& file) {
  const std::string path = file.empty() ? active_->source_path : file;
  const std::string old_path = active_->source_path;
  if (pending_) return error_response("a reload is still being applied; try again");
  ConfigResult res = load_config(path);
  if (!res.config) {
    std::string list = "[";
    for (std::size_t i = 0; i < res.errors.size(); ++i) {
      list += (i ? ",\"" : "\"") + json_escape(res.errors[i]) + "\"";
    }
    list += "]";
    spdlog::warn("reload of {} rejected, {} error(s); running configuration kept", path,
                 res.errors.size());
    for (const auto& e : res.errors) spdlog::warn("  {}", e);
    return JsonObject().add("ok", false).add("error", res.errors.front()).raw("errors", list).str();
  }
  const LoopState s = core_->state();
  const bool moving = s == LoopState::kRunning || s == LoopState::kStopping;
  if (std::string why = reload_refusal(*active_, *res.config, moving); !why.empty()) {
    spdlog::warn("reload of {} rejected: {}; running configuration kept", path, why);
    return error_response(path + ": " + why);
  }
  pending_ = res.config;
  // The tick at which validation finished, to report how soon the swap followed it.
  TickRecord at_validation;
  const std::uint64_t validated_tick = loop_->last_record(at_validation) ? at_validation.tick : 0;
  const std::uint32_t before = core_->config_version();
  if (!core_->offer_config(pending_.get())) {
    pending_.reset();
    return error_response("the loop has not taken the previous configuration yet");
  }
  // The loop takes it at the start of its next tick.
  if (!wait_for_loop([&] { return core_->config_version() != before; })) {
    return error_response(
        "the loop did not take the new configuration in time; it will when "
        "it next ticks");
  }
  finish_reload();
  if (active_->source_path != old_path) {
    // Defined: the file a reload applied is the daemon's configuration file from now on; SIGHUP,
    // `armctl reload` without a file and run.reload_on_change all follow it.
    spdlog::info("config file is now {} (was {}); SIGHUP and run.reload_on_change follow it",
                 printable(active_->source_path), printable(old_path));
    inotify_fd_.reset();
    if (active_->run.reload_on_change) watch_config();
  }
  const auto tick = static_cast<unsigned long long>(core_->applied_tick());
  spdlog::info("applied config {} ({}) at tick {}", active_->hash, path, tick);
  char msg[128];
  std::snprintf(msg, sizeof msg, "applied config %s at tick %llu", active_->hash.c_str(), tick);
  return JsonObject()
      .add("ok", true)
      .add("message", msg)
      .add("config_hash", active_->hash)
      .add("config_version", core_->config_version())
      .add("applied_tick", tick)
      .add("ticks_after_validation", static_cast<unsigned long long>(tick - validated_tick))
      .str();
}

bool Daemon::wait_for_loop(const std::function<bool()>& taken) const {
  // A tick normally comes within a period; a loaded machine or a sanitizer build may take far
  // longer. A stalled loop is a fault of its own (loop.stall_limit_ms), so the wait is bounded.
  const double limit_s = std::max(1.0, 100.0 * active_->loop.period_s);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<std::int64_t>(limit_s * 1e6));
  while (!taken()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  return true;
}

void Daemon::finish_reload() {
  if (!pending_) return;
  if (const Config* old = core_->take_retired()) {
    (void)old;  // == active_.get(): freed below, off the loop thread
    active_ = std::move(pending_);
    pending_.reset();
  }
}

std::string Daemon::handle(const Request& r, const PeerCredentials& peer) {
  if (r.cmd == "status") return status_json();
  if (r.cmd == "reload") {
    // The daemon may read what the client cannot, and a reload's errors quote the file: a
    // client's FILE is read only if the client could read it itself (peer_access.h).
    if (!r.file.empty()) {
      if (const std::string refusal = peer_read_refusal(peer, r.file); !refusal.empty()) {
        spdlog::warn("reload refused: {} (PID {})", refusal, peer.pid);
        return error_response(refusal);
      }
    }
    return reload(r.file);
  }
  const LoopState s = core_->state();
  if (r.cmd == "start") {
    if (s != LoopState::kReady) {
      return error_response(std::string("cannot start in state ") + to_string(s) +
                            (s == LoopState::kFault ? " (clear-fault first)" : ""));
    }
    core_->command(Command::kStart);
  } else if (r.cmd == "stop") {
    if (s != LoopState::kRunning) {
      return error_response(std::string("nothing to stop in state ") + to_string(s));
    }
    core_->command(Command::kStop);
  } else if (r.cmd == "clear-fault") {
    if (s != LoopState::kFault) return error_response("no fault to clear");
    core_->command(Command::kClearFault);
  }
  // The loop takes a command at its next tick. Wait for that, so that the next request,
  // pipelined or not, sees the state this one left: `start` then `stop` in one write stops the
  // arm it started.
  (void)wait_for_loop([&] { return !core_->command_pending(); });
  spdlog::info("command {} accepted", r.cmd);
  return JsonObject().add("ok", true).add("command", r.cmd).str();
}

void Daemon::drain_events() {
  LoopEvent ev;
  while (events_->pop(ev)) {
    if (ev.config_applied) {
      spdlog::info("tick {}: configuration version {} in force", ev.tick, ev.config_version);
    }
    if (ev.state == LoopState::kFault) {
      last_fault_ = to_string(ev.fault);
      spdlog::error("tick {}: FAULT: {}; outputs at 0 V, latched until clear-fault", ev.tick,
                    to_string(ev.fault));
      if (ev.fault == FaultCode::kHalRead || ev.fault == FaultCode::kHalWrite) {
        spdlog::error("HAL {}: {}", hal_->name(), hal_->last_error());
      }
    } else if (ev.state != last_logged_state_) {
      spdlog::info("tick {}: state {}", ev.tick, to_string(ev.state));
    }
    last_logged_state_ = ev.state;
    notify(std::string("STATUS=") + to_string(ev.state) +
           (ev.state == LoopState::kFault ? std::string(": ") + to_string(ev.fault) : ""));
  }
}

void Daemon::finish_black_box() {
  const std::uint64_t n = writer_->black_boxes();
  if (n == black_boxes_seen_) return;
  black_boxes_seen_ = n;
  const std::string path = writer_->last_black_box();
  if (path.rfind("cannot write", 0) == 0) {
    spdlog::error("black box: {}", path);
    return;
  }
  black_box_file_ = path;
  // The status now (a few ms after the fault: state, fault, counters) and the config in force.
  const auto write_beside = [&](const std::string& file, const std::string& text) {
    if (const std::string e = write_whole_file(file, text, true); !e.empty()) {
      spdlog::error("black box: cannot write {}: {}", printable(file), e);
    }
  };
  write_beside(path + ".status.json", status_json() + "\n");
  write_beside(path + ".yaml", active_->text);
  spdlog::error(
      "black box: {} (the last {} s of ticks up to the fault; status and config beside it)", path,
      active_->blackbox.seconds);
}

void Daemon::live_line() {
  TickRecord r;
  if (!loop_->last_record(r)) return;
  const TimingSummary lat = loop_->wake_latency().summary();
  const TimingSummary ex = loop_->exec_time().summary();
  const double pp = writer_->contour_pp_m();
  char pp_text[32];
  if (std::isnan(pp)) {
    std::snprintf(pp_text, sizeof pp_text, "(settling) ");  // no sample after settle_s yet
  } else {
    std::snprintf(pp_text, sizeof pp_text, "%.6f m", pp);
  }
  std::printf(
      "[%7.1f s] %-8s tick %8llu  t %6.2f s  ec %+9.6f m  p-p %s  latency p99 %4.0f us  "
      "exec p99 %3.0f us  overruns %llu  drops %llu\n",
      elapsed_s(started_), to_string(r.state), static_cast<unsigned long long>(r.tick), r.t_s,
      r.ec_m, pp_text, lat.p99_us, ex.p99_us,
      static_cast<unsigned long long>(loop_->counters().overruns.load()),
      static_cast<unsigned long long>(loop_->counters().telemetry_dropped.load()));
  std::fflush(stdout);
}

// run.reload_on_change: watch the directory, not the file, because editors save by writing a
// new file and renaming it over the old one.
void Daemon::watch_config() {
  const std::string& path = active_->source_path;
  const auto slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  watched_name_ = slash == std::string::npos ? path : path.substr(slash + 1);
  inotify_fd_.reset(inotify_init1(IN_NONBLOCK | IN_CLOEXEC));
  if (!inotify_fd_.valid() ||
      inotify_add_watch(inotify_fd_.get(), dir.c_str(), IN_CLOSE_WRITE | IN_MOVED_TO) < 0) {
    spdlog::warn("run.reload_on_change: cannot watch {}: {}; reload by SIGHUP or armctl reload",
                 dir, std::strerror(errno));
    inotify_fd_.reset();
    return;
  }
  spdlog::info("run.reload_on_change: reloading {} when it is written", path);
}

void Daemon::config_changed() {
  alignas(inotify_event) char buf[4096];
  ssize_t n;
  while ((n = read(inotify_fd_.get(), buf, sizeof buf)) > 0) {
    for (char* p = buf; p < buf + n;) {
      const auto* ev = reinterpret_cast<const inotify_event*>(p);
      if (ev->len > 0 && watched_name_ == ev->name) {
        // An editor may write in several steps; reload once it has been quiet for 200 ms.
        reload_pending_ = true;
        reload_due_ = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
      }
      p += sizeof(inotify_event) + ev->len;
    }
  }
}

void Daemon::handle_signals() {
  signalfd_siginfo si{};
  bool hup = false;
  // A bounded number per wake-up: a signal storm cannot hold the supervisor here.
  for (int i = 0;
       i < 64 && read(signal_fd_.get(), &si, sizeof si) == static_cast<ssize_t>(sizeof si); ++i) {
    if (si.ssi_signo == SIGHUP) {
      hup = true;
    } else if (!exiting_) {
      spdlog::info("{}: stopping safely", strsignal(static_cast<int>(si.ssi_signo)));
      exiting_ = true;
    }
  }
  if (hup && !exiting_) {
    spdlog::info("SIGHUP: reloading {}", printable(active_->source_path));
    spdlog::info("reload: {}", reload(""));
  }
}

void Daemon::shutdown_loop() {
  const LoopState s = core_->state();
  if (s == LoopState::kRunning) core_->command(Command::kStop);
  // The ramp takes run.stop_ramp_s; allow a second more before forcing the loop out (it writes
  // 0 V on its way out in any case).
  const auto limit =
      std::chrono::steady_clock::now() +
      std::chrono::milliseconds(static_cast<int>(active_->run.stop_ramp_s * 1e3) + 1000);
  while (std::chrono::steady_clock::now() < limit) {
    const LoopState now = core_->state();
    if (now == LoopState::kReady || now == LoopState::kFault) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  loop_->request_exit();
  if (loop_thread_.joinable()) loop_thread_.join();
  loop_joined_ = true;
  drain_events();
  writer_->stop();
  finish_black_box();  // one the last drain wrote
}

int Daemon::run() {
  if (const int rc = set_up(); rc != 0) return rc;
  if (const int rc = start_loop(); rc != 0) return rc;
  return finish(supervise());
}

int Daemon::set_up() {
  // Signals go to the signalfd only: block them before any thread starts (threads inherit the
  // mask; the logger's thread pool is the first).
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGTERM);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &mask, nullptr);
  signal(SIGPIPE, SIG_IGN);
  signal_fd_.reset(signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK));

  // Before any other thread starts, so that each inherits it: this (the supervisor) and every
  // thread but the loop run off the loop's CPU.
  const Config& cfg = *active_;
  cpus_ = plan_cpus(cfg.loop.cpu, allowed_cpus());
  const int housekeeping_err = set_thread_cpus(cpus_.housekeeping);
  setup_logging();
  spdlog::info("armctld: config {} (hash {}), backend {}, controller {}", cfg.source_path, cfg.hash,
               to_string(cfg.hal.backend), to_string(cfg.controller.type));

  try {
    hal_ = make_hal(cfg);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    spdlog::shutdown();
    return 2;
  }
  const bool enforce = cfg.loop.realtime == RealtimePolicy::kEnforce;
#ifdef ARMCTL_SANITIZED
  // ASan's shadow memory cannot be locked; a sanitized build is for finding bugs, not timing.
  ProcessRt prt;
  prt.steps.push_back({"mlockall", false, "skipped: sanitizer build"});
#else
  ProcessRt prt = setup_process_realtime(kHeapPrefault);
#endif
  if (housekeeping_err != 0) {
    prt.steps.push_back(
        {"housekeeping affinity", false,
         "CPUs " + cpu_list_text(cpus_.housekeeping) + ": " + std::strerror(housekeeping_err)});
  } else {
    prt.steps.push_back({"housekeeping affinity", true,
                         "supervisor, telemetry, logger on CPUs " +
                             cpu_list_text(cpus_.housekeeping) +
                             (cpus_.shared ? " (the loop's CPU is the only one: shared)" : "")});
  }
  dma_latency_fd_.reset(prt.dma_latency_fd);
  rt_ok_ = log_rt_steps(prt.steps, enforce);
  if (!rt_ok_ && enforce) {
    spdlog::error("loop.realtime is enforce: refusing to run without real-time set-up");
    spdlog::shutdown();
    return 2;
  }
  return set_up_io();
}

int Daemon::set_up_io() {
  const Config& cfg = *active_;
  telemetry_path_ = opts_.telemetry_path.empty() ? cfg.telemetry.path : opts_.telemetry_path;
  telemetry_ring_ = std::make_unique<SpscRing<TickRecord>>(kTelemetryCapacity);
  events_ = std::make_unique<SpscRing<LoopEvent>>(kEventCapacity);
  try {
    const TelemetryFiles files{static_cast<std::uint64_t>(cfg.telemetry.max_mb) << 20,
                               cfg.telemetry.keep};
    writer_ = std::make_unique<TelemetryWriter>(*telemetry_ring_, telemetry_path_,
                                                cfg.telemetry.decimation, kSettleS, files);
  } catch (const std::exception& e) {
    spdlog::error("telemetry.path: {}", e.what());
    spdlog::shutdown();
    return 2;
  }
  if (cfg.blackbox.seconds > 0.0) {
    // systemd's StateDirectory= (/var/lib/armctl), else /tmp; STATE_DIRECTORY may list several.
    std::string dir = cfg.blackbox.dir;
    if (dir.empty()) {
      const char* state = std::getenv("STATE_DIRECTORY");
      dir = state != nullptr && *state != '\0'
                ? std::string(state).substr(0, std::string(state).find(':'))
                : "/tmp";
    }
    writer_->set_black_box(
        {static_cast<std::size_t>(std::ceil(cfg.blackbox.seconds / cfg.loop.period_s)), dir});
    spdlog::info("black box: the last {} s of ticks go to {} on a fault", cfg.blackbox.seconds,
                 printable(dir));
  }
  if (std::string error; !server_.open(cfg.socket, error)) {
    spdlog::error("{}", error);
    spdlog::shutdown();
    return 2;
  }
  spdlog::info("control socket {} (mode {:04o})", printable(cfg.socket.path), cfg.socket.mode);
  core_ = std::make_unique<ControlCore>(cfg, *hal_);
  core_->prime();
  const auto period_ns = static_cast<std::int64_t>(std::llround(cfg.loop.period_s * 1e9));
  // From here to the orderly end, a crash or an abort on any thread writes 0 V first.
  last_resort_alt_stack();
  arm_last_resort(hal_.get(), core_.get(), cfg.socket.path.c_str(), period_ns);
  loop_ = std::make_unique<PeriodicLoop>(
      *core_, clock_, period_ns, cfg.loop.overrun_limit, *telemetry_ring_, *events_,
      static_cast<std::int64_t>(std::llround(cfg.loop.stall_limit_ms * 1e6)));
  writer_->start();
  return 0;
}

int Daemon::start_loop() {
  const Config& cfg = *active_;
  // The promise is a member, not a local: set_value() may still touch the shared state after
  // wait() returns, so it must outlive this function (the thread is joined before it goes).
  auto ready = loop_ready_.get_future();
  const int priority = cfg.loop.priority;
  loop_thread_ = std::thread([this, priority] {
    pthread_setname_np(pthread_self(), "armctl-loop");
    thread_steps_ = setup_thread_realtime(priority, cpus_.loop_cpu, kStackPrefault);
    last_resort_alt_stack();
    // The baselines are taken before set_value(), which orders them before every read of them
    // by the supervisor (status). The thread then only spins until the go, touching nothing new.
    loop_tid_ = static_cast<int>(gettid());
    faults_begin_ = thread_page_faults();
    allocs_begin_ = counted_allocations();
    loop_ready_.set_value();
    while (!loop_go_.load(std::memory_order_acquire)) std::this_thread::yield();
    count_allocations_on_this_thread(true);
    loop_->run();
    count_allocations_on_this_thread(false);
    faults_end_ = thread_page_faults();
  });
  ready.wait();
  const bool enforce = cfg.loop.realtime == RealtimePolicy::kEnforce;
  rt_ok_ = log_rt_steps(thread_steps_, enforce) && rt_ok_;
  if (!rt_ok_ && enforce) {
    spdlog::error("loop.realtime is enforce: refusing to run without real-time set-up");
    loop_->request_exit();
    loop_go_.store(true);
    loop_thread_.join();
    disarm_last_resort();
    writer_->stop();
    server_.close();
    spdlog::shutdown();
    return 2;
  }
  loop_go_.store(true, std::memory_order_release);
  if (cfg.run.autostart) {
    core_->command(Command::kStart);
    spdlog::info("run.autostart: tracking starts now");
  } else {
    spdlog::info("Ready at 0 V; `armctl start` begins tracking (run.autostart is false)");
  }
  if (cfg.run.reload_on_change) watch_config();
  notify("READY=1\nSTATUS=Ready");
  return 0;
}

int Daemon::supervise() {
  std::uint64_t watchdog_usec = 0;
#ifdef ARMCTL_HAVE_SYSTEMD
  if (sd_watchdog_enabled(0, &watchdog_usec) <= 0) watchdog_usec = 0;
#endif
  std::uint64_t last_ticks = 0;
  auto last_ping = std::chrono::steady_clock::now();
  auto last_live = std::chrono::steady_clock::now();
  int exit_code = 0;
  std::vector<pollfd> fds;

  while (!exiting_) {
    fds.clear();
    fds.push_back({signal_fd_.get(), POLLIN, 0});
    fds.push_back({inotify_fd_.get(), POLLIN, 0});  // poll ignores a negative fd
    server_.add_pollfds(fds);
    // Requests left over from the last wake-up's budget: look at the signals and go on.
    (void)poll(fds.data(), fds.size(), server_.has_queued_work() ? 0 : 50);
    if (fds[0].revents & POLLIN) handle_signals();
    if (fds[1].revents & POLLIN) config_changed();
    if (reload_pending_ && std::chrono::steady_clock::now() >= reload_due_) {
      reload_pending_ = false;
      spdlog::info("{} changed: reloading", active_->source_path);
      spdlog::info("reload: {}", reload(""));
    }
    if (!exiting_) {
      server_.service(fds, 2, [this](const Request& r, const PeerCredentials& peer) {
        return handle(r, peer);
      });
    }
    finish_reload();
    drain_events();
    finish_black_box();
    if (!telemetry_error_logged_) {
      if (const std::string e = writer_->error(); !e.empty()) {
        spdlog::error("{}", e);  // the loop goes on; status and the exit status tell it too
        telemetry_error_logged_ = true;
      }
    }
    if (const Config* stray = core_->take_retired()) (void)stray;  // none expected

    const std::uint64_t ticks = loop_->counters().ticks.load();
    if (watchdog_usec > 0 && ticks != last_ticks &&
        elapsed_s(last_ping) * 1e6 >= static_cast<double>(watchdog_usec) / 2.0) {
      notify("WATCHDOG=1");  // only while the loop makes progress
      last_ticks = ticks;
      last_ping = std::chrono::steady_clock::now();
    }
    if (opts_.live && elapsed_s(last_live) >= 1.0) {
      live_line();
      last_live = std::chrono::steady_clock::now();
    }
    if (opts_.duration_s > 0.0) {
      TickRecord r;
      if (loop_->last_record(r) && r.state == LoopState::kRunning && r.t_s >= opts_.duration_s) {
        spdlog::info("--duration {} s reached: stopping safely", opts_.duration_s);
        exiting_ = true;
      } else if (core_->state() == LoopState::kFault) {
        // A bounded run that faulted cannot reach its duration: end it (outputs are at 0 V).
        spdlog::error("--duration run ended by a fault: {}", to_string(core_->fault()));
        exiting_ = true;
        exit_code = 1;
      }
    }
  }
  return exit_code;
}

int Daemon::finish(int exit_code) {
  notify("STOPPING=1");
  shutdown_loop();
  // The loop wrote 0 V on its way out; the HAL stays open until the process ends, so a crash
  // from here on still writes 0 V (harmless twice).
  const std::string summary = status_json();
  const TimingSummary lat = loop_->wake_latency().summary();
  const TimingSummary ex = loop_->exec_time().summary();
  const auto& n = loop_->counters();
  if (!opts_.summary_path.empty()) {
    if (const std::string e = write_whole_file(opts_.summary_path, summary + "\n", false);
        !e.empty()) {
      spdlog::error("--summary {}: cannot write: {}", printable(opts_.summary_path), e);
      exit_code = 1;
    }
  }
  std::printf(
      "armctld: stopped at 0 V after %.1f s, %llu ticks, state %s\n"
      "  contouring error after %.0f s: p-p %.6f m, rms %.6f m\n"
      "  wake-up latency [us]: min %.1f  mean %.1f  p50 %.0f  p99 %.0f  p99.9 %.0f  max %.1f\n"
      "  execution time  [us]: min %.1f  mean %.1f  p50 %.0f  p99 %.0f  p99.9 %.0f  max %.1f\n"
      "  overruns %llu, missed periods %llu, telemetry dropped %llu, rows written %llu\n"
      "  loop thread: %s allocations, %ld minor / %ld major page faults while running\n",
      elapsed_s(started_), static_cast<unsigned long long>(n.ticks.load()),
      to_string(core_->state()), kSettleS, writer_->contour_pp_m(), writer_->contour_rms_m(),
      lat.min_us, lat.mean_us, lat.p50_us, lat.p99_us, lat.p999_us, lat.max_us, ex.min_us,
      ex.mean_us, ex.p50_us, ex.p99_us, ex.p999_us, ex.max_us,
      static_cast<unsigned long long>(n.overruns.load()),
      static_cast<unsigned long long>(n.missed_periods.load()),
      static_cast<unsigned long long>(n.telemetry_dropped.load()),
      static_cast<unsigned long long>(writer_->rows_written()),
      allocations_counted() ? std::to_string(counted_allocations() - allocs_begin_).c_str()
                            : "(not counted: sanitizer build)",
      faults_end_.minor - faults_begin_.minor, faults_end_.major - faults_begin_.major);
  std::fflush(stdout);
  if (const std::string e = writer_->error(); !e.empty()) {
    // The run's record is incomplete: say so at the end too, and fail the run.
    spdlog::error("{}", e);
    exit_code = 1;
  }
  server_.close();
  inotify_fd_.reset();
  disarm_last_resort();  // hal_ goes with this object
  dma_latency_fd_.reset();
  spdlog::info("armctld: exit {}", exit_code);
  spdlog::shutdown();
  return exit_code;
}

}  // namespace

int run_daemon(const DaemonOptions& opts) {
  ConfigResult res = load_config(opts.config_path);
  if (!res.config) {
    for (const auto& e : res.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  if (const std::vector<std::string> host = check_on_this_host(*res.config); !host.empty()) {
    for (const auto& e : host) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  Daemon d(opts, res.config);
  return d.run();
}

}  // namespace armctl
