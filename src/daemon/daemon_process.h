// The daemon's process, as the parts behind the other headers of this room make it up: the
// lifecycle (daemon.cpp: set-up, the loop's start, the supervisor's event loop, the orderly end)
// and the requests it answers (daemon_requests.cpp). Private to those two files.
#pragma once

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "base/unique_fd.h"
#include "config/config.h"
#include "daemon/config_watch.h"
#include "daemon/control_server.h"
#include "daemon/daemon.h"
#include "daemon/loop_thread.h"
#include "daemon/reload.h"
#include "daemon/stream_server.h"
#include "hal/hal.h"
#include "protocol/protocol.h"
#include "runtime/control_core.h"
#include "runtime/cpu_sets.h"
#include "runtime/loop_clock.h"
#include "runtime/periodic_loop.h"
#include "runtime/spsc_ring.h"
#include "runtime/telemetry_writer.h"

namespace armctl::daemon_detail {

inline constexpr std::size_t kTelemetryCapacity = 1u << 15;  // 32 s of ticks at 1 kHz
inline constexpr std::size_t kEventCapacity = 256;
inline constexpr std::size_t kStreamFeedCapacity = 1u << 13;
inline constexpr std::size_t kHeapPrefault = 64u << 20;
inline constexpr std::size_t kStackPrefault = 256u << 10;

inline double elapsed_s(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

class Daemon {
 public:
  Daemon(const DaemonOptions& opts, std::shared_ptr<const Config> cfg)
      : opts_(opts), config_(std::move(cfg)) {}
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
  std::string handle(const Request& r, const PeerCredentials& peer);
  // A subscribe request's connection goes to the stream (control_server.h, HandOver).
  std::optional<std::string> hand_over(int fd, const PeerCredentials& peer, const Request& r,
                                       std::string& pending_output);
  std::string status_json();
  // A client's reload reads as the client (handle's ReadOnBehalfOf scope, peer_access.h);
  // force: a gain step over limits.max_gain_step_factor while moving (never past a bound).
  std::string reload(const std::string& file, bool force = false);
  // start --trajectory: the error reply, or nullopt once the loop runs the new trajectory.
  std::optional<std::string> set_trajectory(const std::string& file);
  ReloadHooks reload_hooks();
  // The file a reload applied is the daemon's configuration file from now on.
  void follow_config_file(const std::string& old_path);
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

  DaemonOptions opts_;
  std::shared_ptr<spdlog::logger> log_;  // see start_daemon_logging
  ConfigSlot config_;                    // in force, and a reload's until the loop takes it
  std::unique_ptr<Hal> hal_;
  std::unique_ptr<ControlCore> core_;
  MonotonicClock clock_;
  std::unique_ptr<SpscRing<TickRecord>> telemetry_ring_;
  std::unique_ptr<SpscRing<LoopEvent>> events_;
  std::unique_ptr<PeriodicLoop> loop_;
  // Before writer_, which feeds them: destroyed after it.
  std::unique_ptr<SpscRing<TickRecord>> stream_feed_;  // writer -> stream
  std::unique_ptr<StreamServer> stream_;
  std::unique_ptr<TelemetryWriter> writer_;
  LoopThread loop_thread_;    // after loop_: joined before loop_ goes
  CpuPlan cpus_;              // the loop's CPU and everyone else's
  CpuIntrusions intrusions_;  // the kernel's work that may still run on the loop's CPU
  ControlServer server_;
  UniqueFd signal_fd_;
  ConfigWatch watch_;        // run.reload_on_change: the config file's directory
  UniqueFd dma_latency_fd_;  // /dev/cpu_dma_latency, held open while the daemon runs
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::string telemetry_path_;
  bool exiting_ = false;
  bool telemetry_error_logged_ = false;
  bool rt_ok_ = true;  // every real-time step so far succeeded
  std::uint64_t black_boxes_seen_ = 0;
  std::string black_box_file_;
  LoopState last_logged_state_ = LoopState::kReady;
};

}  // namespace armctl::daemon_detail
