// armctld's logging: one asynchronous logger on its own thread, every line made printable; the
// real-time set-up's steps as log lines; systemd's notifications.
#pragma once

#include <spdlog/logger.h>
#include <spdlog/sinks/sink.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "runtime/cpu_sets.h"
#include "runtime/rt_setup.h"

namespace armctl {

// Every logged line passes through here: control characters in what came from outside (a
// path, a request, a config value) are escaped, so that nothing logged can forge a line or
// send a terminal escape.
class PrintableSink final : public spdlog::sinks::sink {
 public:
  explicit PrintableSink(std::shared_ptr<spdlog::sinks::sink> inner) : inner_(std::move(inner)) {}
  void log(const spdlog::details::log_msg& msg) override;
  void flush() override { inner_->flush(); }
  void set_pattern(const std::string& pattern) override { inner_->set_pattern(pattern); }
  void set_formatter(std::unique_ptr<spdlog::formatter> f) override {
    inner_->set_formatter(std::move(f));
  }

 private:
  std::shared_ptr<spdlog::sinks::sink> inner_;
};

// The default logger from now on: asynchronous (thread armctl-log), to stderr through a
// PrintableSink; under systemd without the time (the journal stamps it). The caller keeps the
// logger until after spdlog::shutdown(), so that its last reference, and with it the sink, goes
// in our code, after the logging thread has been joined: released inside libspdlog instead,
// ThreadSanitizer sees the sink freed while the logging thread last read it (the TSan gate).
[[nodiscard]] std::shared_ptr<spdlog::logger> start_daemon_logging();

// Logs each real-time set-up step; false if any failed (an error under enforce, else a warning).
bool log_rt_steps(const std::vector<RtStep>& steps, bool enforce);

// The step "housekeeping affinity": the supervisor, telemetry and logger threads moved to the
// housekeeping CPUs, or why not (error: set_thread_cpus()'s errno, 0 if it succeeded).
[[nodiscard]] RtStep housekeeping_step(const CpuPlan& cpus, int error);
// What of the kernel's own may still run on the loop's CPU (the interrupts, the unbound work
// queues): one info line when nothing, else a warning naming them and where the fix is. Never
// fatal, whatever loop.realtime says: the daemon cannot (and should not) rewire the machine.
void log_cpu_intrusions(const CpuPlan& cpus, const CpuIntrusions& found);
// The warning's text, nullopt when there is nothing to warn of (for the tests).
[[nodiscard]] std::optional<std::string> cpu_intrusions_warning(const CpuPlan& cpus,
                                                                const CpuIntrusions& found);

// systemd's watchdog (WatchdogSec=): a ping due at half its interval, and only while the loop
// makes progress, so that a stalled loop gets the service restarted.
class Watchdog {
 public:
  using Clock = std::chrono::steady_clock;
  // interval_us: systemd's (0: no watchdog); the interval counts from start.
  Watchdog(std::uint64_t interval_us, Clock::time_point start)
      : interval_us_(interval_us), last_ping_(start) {}
  // The interval systemd asks for (sd_watchdog_enabled), 0 if none.
  [[nodiscard]] static std::uint64_t systemd_interval_us();
  // ticks: the loop's tick counter now. true when a ping is due (it counts as sent).
  [[nodiscard]] bool ping_due(std::uint64_t ticks, Clock::time_point now);

 private:
  std::uint64_t interval_us_;
  std::uint64_t last_ticks_ = 0;
  Clock::time_point last_ping_;
};

// sd_notify(msg) under systemd; nothing in a build without libsystemd.
void notify(const std::string& msg);

}  // namespace armctl
