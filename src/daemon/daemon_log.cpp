#include "daemon/daemon_log.h"

#include <pthread.h>
#include <spdlog/async.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string_view>

#ifdef ARMCTL_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

#include "config/input_file.h"

namespace armctl {

void PrintableSink::log(const spdlog::details::log_msg& msg) {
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

std::shared_ptr<spdlog::logger> start_daemon_logging() {
  // The logger's thread inherits the supervisor's housekeeping CPUs; named for ps -L / top -H.
  spdlog::init_thread_pool(8192, 1, [] { pthread_setname_np(pthread_self(), "armctl-log"); });
  auto sink =
      std::make_shared<PrintableSink>(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  auto log = std::make_shared<spdlog::async_logger>("armctld", sink, spdlog::thread_pool(),
                                                    spdlog::async_overflow_policy::overrun_oldest);
  // Under systemd the journal stamps the time; keep the level.
  log->set_pattern(getenv("JOURNAL_STREAM") ? "<%l> %v" : "%H:%M:%S.%e %^%l%$ %v");
  spdlog::set_default_logger(log);
  return log;
}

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

RtStep housekeeping_step(const CpuPlan& cpus, int error) {
  if (error != 0) {
    return {"housekeeping affinity", false,
            "CPUs " + cpu_list_text(cpus.housekeeping) + ": " + std::strerror(error)};
  }
  return {"housekeeping affinity", true,
          "supervisor, telemetry, stream, logger on CPUs " + cpu_list_text(cpus.housekeeping) +
              (cpus.shared ? " (the loop's CPU is the only one: shared)" : "")};
}

std::optional<std::string> cpu_intrusions_warning(const CpuPlan& cpus, const CpuIntrusions& found) {
  if (cpus.loop_cpu < 0 || cpus.shared) return std::nullopt;
  std::string what;
  if (!found.interrupts.empty()) {
    what = "interrupt" + std::string(found.interrupts.size() > 1 ? "s " : " ");
    // A machine can have hundreds: the first few name the kind, the count the extent.
    constexpr std::size_t kNamed = 6;
    for (std::size_t i = 0; i < found.interrupts.size() && i < kNamed; ++i) {
      what += (i ? ", " : "") + found.interrupts[i];
    }
    if (found.interrupts.size() > kNamed) {
      what += " and " + std::to_string(found.interrupts.size() - kNamed) + " more";
    }
  }
  if (found.unbound_workqueues) {
    what += std::string(what.empty() ? "" : "; ") + "the kernel's unbound work queues";
  }
  if (what.empty()) return std::nullopt;
  return "CPU " + std::to_string(cpus.loop_cpu) + " (the loop's) also runs " + what +
         ": their handlers delay the loop's wake-ups; docs/service.md (CPU isolation) moves them "
         "to CPUs " +
         cpu_list_text(cpus.housekeeping);
}

void log_cpu_intrusions(const CpuPlan& cpus, const CpuIntrusions& found) {
  if (cpus.loop_cpu < 0 || cpus.shared) return;
  if (const auto w = cpu_intrusions_warning(cpus, found)) {
    spdlog::warn("real-time: {}", *w);
  } else if (found.readable) {
    spdlog::info("real-time: loop CPU {}: no interrupt, no unbound work queue{}", cpus.loop_cpu,
                 found.isolated ? ", isolated (isolcpus)" : "");
  }
}

std::uint64_t Watchdog::systemd_interval_us() {
  std::uint64_t usec = 0;
#ifdef ARMCTL_HAVE_SYSTEMD
  if (sd_watchdog_enabled(0, &usec) <= 0) usec = 0;
#endif
  return usec;
}

bool Watchdog::ping_due(std::uint64_t ticks, Clock::time_point now) {
  const double since_us = std::chrono::duration<double>(now - last_ping_).count() * 1e6;
  if (interval_us_ == 0 || ticks == last_ticks_ ||
      since_us < static_cast<double>(interval_us_) / 2.0) {
    return false;
  }
  last_ticks_ = ticks;
  last_ping_ = now;
  return true;
}

void notify(const std::string& msg) {
#ifdef ARMCTL_HAVE_SYSTEMD
  sd_notify(0, msg.c_str());
#else
  (void)msg;
#endif
}

}  // namespace armctl
