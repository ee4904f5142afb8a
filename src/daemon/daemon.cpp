#include "daemon/daemon.h"

#include <malloc.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "base/json.h"
#include "base/unique_fd.h"
#include "config/config.h"
#include "config/input_file.h"
#include "config/output_file.h"
#include "daemon/backends.h"
#include "daemon/commands.h"
#include "daemon/config_watch.h"
#include "daemon/control_server.h"
#include "daemon/daemon_files.h"
#include "daemon/daemon_log.h"
#include "daemon/daemon_process.h"
#include "daemon/loop_events.h"
#include "daemon/loop_thread.h"
#include "daemon/peer_access.h"
#include "daemon/reload.h"
#include "daemon/run_text.h"
#include "daemon/signals.h"
#include "daemon/status.h"
#include "protocol/protocol.h"
#include "runtime/control_core.h"
#include "runtime/cpu_sets.h"
#include "runtime/last_resort.h"
#include "runtime/offline_sim.h"
#include "runtime/periodic_loop.h"
#include "runtime/rt_setup.h"
#include "runtime/telemetry_writer.h"

namespace armctl {

namespace daemon_detail {

void Daemon::drain_events() {
  LoopEvent ev;
  while (events_->pop(ev)) {
    // The HAL's error text belongs to the loop thread until the loop reports a HAL fault (the
    // event orders this read after the loop's write): read it for that event only, never for
    // the others (a data race, found by the TSan gate).
    const bool hal_fault = ev.state == LoopState::kFault &&
                           (ev.fault == FaultCode::kHalRead || ev.fault == FaultCode::kHalWrite);
    const std::string hal_error = hal_fault ? std::string(hal_->last_error()) : std::string();
    const EventReport report = describe_event(ev, last_logged_state_, hal_->name(), hal_error);
    for (const EventLine& line : report.lines) {
      if (line.error) {
        spdlog::error("{}", line.text);
      } else {
        spdlog::info("{}", line.text);
      }
    }
    last_logged_state_ = ev.state;
    notify(report.notify);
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
    if (const auto e = write_file(file, text, Existing::kKeep)) {
      spdlog::error("black box: {}", *e);
    }
  };
  write_beside(path + ".status.json", status_json() + "\n");
  write_beside(path + ".yaml", config_.active().text);
  if (!config_.active().trajectory_source.empty()) {
    // The trajectory in force came from its own file (start --trajectory): kept beside too.
    write_beside(path + ".trajectory.yaml", config_.active().trajectory_text);
  }
  spdlog::error(
      "black box: {} (the last {} s of ticks up to the fault; status and config beside it)", path,
      config_.active().blackbox.seconds);
}

void Daemon::live_line() {
  TickRecord r;
  if (!loop_->last_record(r)) return;
  LiveFigures f = live_figures(r, *loop_, *writer_);
  f.uptime_s = elapsed_s(started_);
  std::fputs(live_line_text(f).c_str(), stdout);
  std::fflush(stdout);
}

void Daemon::watch_config() { (void)watch_.watch(config_.active().source_path); }

void Daemon::handle_signals() {
  const SignalsRead sig = read_signals(signal_fd_.get());
  if (sig.stop_signal != 0 && !exiting_) {
    spdlog::info("{}: stopping safely", strsignal(sig.stop_signal));
    exiting_ = true;
  }
  if (sig.hup && !exiting_) {
    spdlog::info("SIGHUP: reloading {}", printable(config_.active().source_path));
    spdlog::info("reload: {}", reload(""));
  }
}

void Daemon::shutdown_loop() {
  // Stop category 1: the controlled stop along the path (run.stop_time_s), then the release
  // ramp to 0 V (run.stop_ramp_s), then the loop ends. Allow a second more than both before
  // forcing the loop out (it writes 0 V on its way out in any case).
  const auto begin = std::chrono::steady_clock::now();
  const RunConfig& run = config_.active().run;
  const LoopState s = core_->state();
  if (driven(s) && s != LoopState::kReleasing) {
    spdlog::info("controlled stop ({} s at most), then release ({} s)", run.stop_time_s,
                 run.stop_ramp_s);
    core_->command(Command::kStopRelease);
  }
  const auto limit =
      begin +
      std::chrono::milliseconds(static_cast<int>((run.stop_time_s + run.stop_ramp_s) * 1e3) + 1000);
  while (std::chrono::steady_clock::now() < limit) {
    const LoopState now = core_->state();
    if (now == LoopState::kReady || now == LoopState::kFault) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (driven(s)) {
    spdlog::info("stopped and released in {:.3f} s (state {})", elapsed_s(begin),
                 to_string(core_->state()));
  }
  loop_->request_exit();
  loop_thread_.join();
  drain_events();
  writer_->stop();
  stream_->stop("the daemon is stopping");
  finish_black_box();  // one the last drain wrote
}

int Daemon::run() {
  if (const int rc = set_up(); rc != 0) return rc;
  if (const int rc = start_loop(); rc != 0) return rc;
  return finish(supervise());
}

int Daemon::set_up() {
  // Signals go to the signalfd only: blocked before any thread starts (the logger's thread
  // pool is the first).
  signal_fd_ = block_daemon_signals();

  // Before any other thread starts, so that each inherits it: this (the supervisor) and every
  // thread but the loop run off the loop's CPU.
  const Config& cfg = config_.active();
  cpus_ = plan_cpus(cfg.loop.cpu, allowed_cpus());
  const int housekeeping_err = set_thread_cpus(cpus_.housekeeping);
  intrusions_ = find_cpu_intrusions(cpus_.shared ? -1 : cpus_.loop_cpu);
  log_ = start_daemon_logging();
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
  prt.steps.push_back(housekeeping_step(cpus_, housekeeping_err));
  dma_latency_fd_.reset(prt.dma_latency_fd);
  rt_ok_ = log_rt_steps(prt.steps, enforce);
  log_cpu_intrusions(cpus_, intrusions_);
  if (!rt_ok_ && enforce) {
    spdlog::error("loop.realtime is enforce: refusing to run without real-time set-up");
    spdlog::shutdown();
    return 2;
  }
  return set_up_io();
}

int Daemon::set_up_io() {
  const Config& cfg = config_.active();
  telemetry_path_ = opts_.telemetry_path.empty() ? cfg.telemetry.path : opts_.telemetry_path;
  telemetry_ring_ = std::make_unique<SpscRing<TickRecord>>(kTelemetryCapacity);
  events_ = std::make_unique<SpscRing<LoopEvent>>(kEventCapacity);
  try {
    const TelemetryFiles files{static_cast<std::uint64_t>(cfg.telemetry.max_mb) << 20,
                               cfg.telemetry.keep};
    writer_ = std::make_unique<TelemetryWriter>(*telemetry_ring_, telemetry_path_,
                                                cfg.telemetry.decimation, kDefaultSettleS, files);
  } catch (const std::exception& e) {
    spdlog::error("telemetry.path: {}", e.what());
    spdlog::shutdown();
    return 2;
  }
  if (cfg.blackbox.seconds > 0.0) {
    const std::string dir = black_box_dir(cfg.blackbox.dir, std::getenv("STATE_DIRECTORY"));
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
  core_ = std::make_unique<ControlCore>(cfg, *hal_, injected_faults(*hal_));
  core_->prime();
  const auto period_ns = static_cast<std::int64_t>(std::llround(cfg.loop.period_s * 1e9));
  // From here to the orderly end, a crash or an abort on any thread writes 0 V first.
  last_resort_alt_stack();
  arm_last_resort(hal_.get(), core_.get(), cfg.socket.path.c_str(), period_ns);
  loop_ = std::make_unique<PeriodicLoop>(
      *core_, clock_, period_ns, cfg.loop.overrun_limit, *telemetry_ring_, *events_,
      static_cast<std::int64_t>(std::llround(cfg.loop.stall_limit_ms * 1e6)));
  // The live stream's feed holds 8 s of ticks at 1 kHz: the stream thread drains it every
  // StreamLimits::poll_interval.
  stream_feed_ = std::make_unique<SpscRing<TickRecord>>(kStreamFeedCapacity);
  stream_ = std::make_unique<StreamServer>(*stream_feed_, cfg.loop.period_s);
  writer_->set_tap(stream_feed_.get(), &stream_->wanted());
  writer_->start();
  stream_->start();
  return 0;
}

int Daemon::start_loop() {
  const Config& cfg = config_.active();
  const std::vector<RtStep> thread_steps = loop_thread_.start(
      [this] { loop_->run(); }, cfg.loop.priority, cpus_.loop_cpu, kStackPrefault);
  const bool enforce = cfg.loop.realtime == RealtimePolicy::kEnforce;
  rt_ok_ = log_rt_steps(thread_steps, enforce) && rt_ok_;
  if (!rt_ok_ && enforce) {
    spdlog::error("loop.realtime is enforce: refusing to run without real-time set-up");
    loop_->request_exit();
    loop_thread_.release();
    loop_thread_.join();
    disarm_last_resort();
    writer_->stop();
    stream_->stop("the daemon is stopping");
    server_.close();
    spdlog::shutdown();
    return 2;
  }
  loop_thread_.release();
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
  Watchdog watchdog(Watchdog::systemd_interval_us(), std::chrono::steady_clock::now());
  auto last_live = std::chrono::steady_clock::now();
  int exit_code = 0;
  std::vector<pollfd> fds;

  while (!exiting_) {
    fds.clear();
    fds.push_back({signal_fd_.get(), POLLIN, 0});
    fds.push_back({watch_.fd(), POLLIN, 0});  // poll ignores a negative fd
    server_.add_pollfds(fds);
    // Requests left over from the last wake-up's budget: look at the signals and go on.
    (void)poll(fds.data(), fds.size(), server_.has_queued_work() ? 0 : 50);
    if (fds[0].revents & POLLIN) handle_signals();
    if (fds[1].revents & POLLIN) watch_.on_readable(std::chrono::steady_clock::now());
    if (watch_.take_due(std::chrono::steady_clock::now())) {
      spdlog::info("{} changed: reloading", config_.active().source_path);
      spdlog::info("reload: {}", reload(""));
    }
    if (!exiting_) {
      server_.service(
          fds, 2, [this](const Request& r, const PeerCredentials& peer) { return handle(r, peer); },
          [this](int fd, const PeerCredentials& peer, const Request& r, std::string& pending) {
            return hand_over(fd, peer, r, pending);
          });
    }
    config_.finish(*core_);
    drain_events();
    finish_black_box();
    if (!telemetry_error_logged_) {
      if (const std::string e = writer_->error(); !e.empty()) {
        spdlog::error("{}", e);  // the loop goes on; status and the exit status tell it too
        telemetry_error_logged_ = true;
      }
    }
    if (const Config* stray = core_->take_retired()) (void)stray;  // none expected

    if (watchdog.ping_due(loop_->counters().ticks.load(), std::chrono::steady_clock::now())) {
      notify("WATCHDOG=1");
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
  if (!opts_.summary_path.empty()) {
    if (const auto e = write_file(opts_.summary_path, summary + "\n")) {
      spdlog::error("--summary {}", *e);
      exit_code = 1;
    }
  }
  ExitFigures f = exit_figures(*core_, *loop_, *writer_);
  f.uptime_s = elapsed_s(started_);
  f.settle_s = kDefaultSettleS;
  f.loop_allocations = loop_thread_.allocations();
  f.loop_page_faults = loop_thread_.final_page_faults();
  std::fputs(exit_summary_text(f).c_str(), stdout);
  std::fflush(stdout);
  if (const std::string e = writer_->error(); !e.empty()) {
    // The run's record is incomplete: say so at the end too, and fail the run.
    spdlog::error("{}", e);
    exit_code = 1;
  }
  server_.close();
  watch_.stop();
  disarm_last_resort();  // hal_ goes with this object
  dma_latency_fd_.reset();
  spdlog::info("armctld: exit {}", exit_code);
  spdlog::shutdown();
  return exit_code;
}

}  // namespace daemon_detail

int run_daemon(const DaemonOptions& options) {
  // Absolute once, here: status's config_file is read by clients in other directories.
  DaemonOptions opts = options;
  opts.config_path = absolute_path(options.config_path);
  if (opts.config_path.empty()) {
    std::fprintf(stderr, "--config %s: cannot resolve it (no working directory: %s)\n",
                 options.config_path.c_str(), std::strerror(errno));
    return 2;
  }
  ConfigResult res = load_config(opts.config_path);
  if (!res.config) {
    for (const auto& e : res.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  if (const std::vector<std::string> host = check_on_this_host(*res.config); !host.empty()) {
    for (const auto& e : host) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  daemon_detail::Daemon d(opts, res.config);
  return d.run();
}

}  // namespace armctl
