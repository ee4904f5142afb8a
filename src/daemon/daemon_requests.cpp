// The requests the daemon answers on its control socket, and the reloads SIGHUP and inotify
// make: the Daemon's members that are not its lifecycle (daemon_process.h).
#include <malloc.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <thread>

#include "base/json.h"
#include "config/input_file.h"
#include "daemon/commands.h"
#include "daemon/daemon_process.h"
#include "daemon/peer_access.h"
#include "daemon/status.h"

namespace armctl::daemon_detail {

std::string Daemon::status_json() {
  StatusView v;
  read_loop_status(*core_, *loop_, *writer_, v);
  v.uptime_s = elapsed_s(started_);
  v.telemetry_file = telemetry_path_;
  v.blackbox_file = black_box_file_;
  v.blackboxes = black_boxes_seen_;
  v.loop_allocations = loop_thread_.allocations();
  v.loop_page_faults = loop_thread_.page_faults();
  v.heap_in_use_bytes = mallinfo2().uordblks;  // glibc's, on this thread
  v.cpus = cpus_;
  v.loop_cpu_intrusions = intrusions_;
  v.hal = hal_->name();
  v.config = &config_.active();
  v.started_config_file = opts_.config_path;
  v.settle_s = kDefaultSettleS;
  v.stream = stream_->stats();
  v.stream_feed_dropped = writer_->tap_dropped();
  return armctl::status_json(v);
}

ReloadHooks Daemon::reload_hooks() {
  return {[this] {
            TickRecord at_validation;
            return loop_->last_record(at_validation) ? at_validation.tick : std::uint64_t{0};
          },
          [this](const std::function<bool()>& taken) { return wait_for_loop(taken); },
          [this](const std::string& old_path) { follow_config_file(old_path); },
          {}};
}

std::string Daemon::reload(const std::string& file, bool force) {
  return config_.reload(file, *core_, reload_hooks(), force);
}

std::optional<std::string> Daemon::set_trajectory(const std::string& file) {
  if (file.empty()) return config_.set_trajectory(nullptr, *core_, reload_hooks());
  std::string error;
  const std::optional<TrajectoryOverride> t = read_trajectory_override(file, error);
  if (!t) return error_response(error);
  return config_.set_trajectory(&*t, *core_, reload_hooks());
}

void Daemon::follow_config_file(const std::string& old_path) {
  // Defined: SIGHUP, `armctl reload` without a file and run.reload_on_change all follow it.
  const Config& cfg = config_.active();
  spdlog::info("config file is now {} (was {}); SIGHUP and run.reload_on_change follow it",
               printable(cfg.source_path), printable(old_path));
  watch_.stop();
  if (cfg.run.reload_on_change) watch_config();
}

bool Daemon::wait_for_loop(const std::function<bool()>& taken) const {
  // A tick normally comes within a period; a loaded machine or a sanitizer build may take far
  // longer. A stalled loop is a fault of its own (loop.stall_limit_ms), so the wait is bounded.
  const double limit_s = std::max(1.0, 100.0 * config_.active().loop.period_s);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<std::int64_t>(limit_s * 1e6));
  while (!taken()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  return true;
}

std::string Daemon::handle(const Request& r, const PeerCredentials& peer) {
  if (r.command == RequestCommand::kStatus) return status_json();
  if (r.command == RequestCommand::kSubscribe) {
    return error_response("subscribe is served by the stream, not here");  // hand_over's
  }
  // The daemon may read what the client cannot, and a reload's errors quote the file: what a
  // reload or a start reads for the client (FILE, the trajectory CSV it names) is read as the
  // client could read it (peer_access.h); a reload without FILE re-reads the daemon's own
  // config file as SIGHUP does.
  const bool reload_request = r.command == RequestCommand::kReload;
  std::optional<ReadOnBehalfOf> as_client;
  if (reload_request || r.trajectory) {
    const std::string own = reload_request && r.file.empty() ? config_.active().source_path : "";
    if (std::optional<ReaderIdentity> reader = peer_reader(peer, own)) {
      as_client.emplace(std::move(*reader));
    }
  }
  if (reload_request) return reload(r.file, r.force);
  const CommandCheck c = check_command(r.command, core_->state());
  if (c.refusal) return error_response(*c.refusal);
  if (r.trajectory) {
    // The new trajectory is in force before the start that runs it (the loop takes both in
    // order; a refused start leaves it in force, at 0 V or holding).
    if (std::optional<std::string> refused = set_trajectory(*r.trajectory)) return *refused;
  }
  const std::uint32_t refusals = core_->last_start_refusal().count;
  if (c.command != Command::kNone) core_->command(c.command);
  // The loop takes a command at its next tick. Wait for that, so that the next request,
  // pipelined or not, sees the state this one left: `start` then `stop` in one write stops the
  // arm it started.
  (void)wait_for_loop([&] { return !core_->command_pending(); });
  if (c.command == Command::kStart) {
    // The loop checks the approach from the measured posture before it moves; a refusal left
    // the arm where it was (0 V in Ready).
    if (const StartRefusal refusal = core_->last_start_refusal(); refusal.count != refusals) {
      spdlog::warn("{}", describe(refusal));
      return error_response(describe(refusal));
    }
  }
  spdlog::info("command {} accepted", to_string(r.command));
  Json reply{{"ok", true}, {"command", to_string(r.command)}};
  if (c.command == Command::kStart) {
    const Config& cfg = config_.active();
    reply["trajectory"] = to_string(cfg.trajectory.kind);
    reply["trajectory_file"] = cfg.trajectory_source;
    reply["config_hash"] = cfg.hash;
  }
  return json_text(reply);
}

std::optional<std::string> Daemon::hand_over(int fd, const PeerCredentials& peer, const Request& r,
                                             std::string& pending_output) {
  std::optional<std::string> refusal = stream_->add(fd, peer, r, pending_output);
  if (!refusal) pending_output.clear();
  return refusal;
}

}  // namespace armctl::daemon_detail
