#include "daemon/reload.h"

#include <spdlog/spdlog.h>

#include <cstdio>

#include "base/json.h"
#include "config/gain_stability.h"
#include "config/schema.h"
#include "daemon/daemon_files.h"
#include "protocol/protocol.h"

namespace armctl {

namespace {

// {"ok": false, "error": the first, "errors": [all]}: a file's errors, each "file:line:col: ...".
std::string errors_reply(const std::vector<std::string>& errors) {
  return json_text(Json{{"ok", false}, {"error", errors.front()}, {"errors", errors}});
}

// The reply to an applied reload; ticks_after_validation: how soon the swap followed it.
std::string applied_reply(const Config& active, const std::string& path, const ControlCore& core,
                          std::uint64_t validated_tick) {
  const auto tick = static_cast<unsigned long long>(core.applied_tick());
  spdlog::info("applied config {} ({}) at tick {}", active.hash, path, tick);
  char msg[128];
  std::snprintf(msg, sizeof msg, "applied config %s at tick %llu", active.hash.c_str(), tick);
  return json_text(Json{{"ok", true},
                        {"message", msg},
                        {"config_hash", active.hash},
                        {"config_version", core.config_version()},
                        {"applied_tick", tick},
                        {"ticks_after_validation", tick - validated_tick}});
}

}  // namespace

ArmMotion arm_motion(LoopState s) noexcept {
  if (s == LoopState::kReady || s == LoopState::kFault) return ArmMotion::kStill;
  return s == LoopState::kHolding ? ArmMotion::kHeld : ArmMotion::kMoving;
}

namespace {

// Why next may not replace running now, or nullopt: the keys' reload classes, then, while the arm
// is driven (Approaching, Running, Stopping, Holding, Releasing) and not forced, the step of
// each running gain (limits.max_gain_step_factor). Stability is the file's own check.
std::optional<std::string> refusal_now(const Config& running, const Config& next, ArmMotion motion,
                                       bool force) {
  if (auto why = reload_refusal(running, next, motion)) return why;
  if (motion == ArmMotion::kStill || force) return std::nullopt;
  return gain_step_refusal(running, next);
}

// A new configuration read from `what` (what: "reload" or "trajectory"): the one to install,
// or the refusal to reply with, logged, when it does not read or may not replace the running
// one now.
ReloadCandidate judge_candidate(const char* what, const std::string& path, ConfigResult res,
                                const Config& running, const ControlCore& core,
                                bool force = false) {
  if (!res.config) {
    spdlog::warn("{} of {} rejected, {} error(s); running configuration kept", what, path,
                 res.errors.size());
    for (const auto& e : res.errors) spdlog::warn("  {}", e);
    return {nullptr, errors_reply(res.errors)};
  }
  if (const auto why = refusal_now(running, *res.config, arm_motion(core.state()), force)) {
    spdlog::warn("{} of {} rejected: {}; running configuration kept", what, path, *why);
    return {nullptr, error_response(path + ": " + *why)};
  }
  return {std::move(res.config), ""};
}

}  // namespace

ReloadCandidate validate_reload(const std::string& path, const Config& running,
                                const ControlCore& core, const ConfigReadOptions& options,
                                bool force) {
  const TrajectoryOverride kept{running.trajectory_source, running.trajectory_text};
  return judge_candidate(
      "reload", path,
      load_config(path, options, running.trajectory_source.empty() ? nullptr : &kept), running,
      core, force);
}

std::string ConfigSlot::reload(const std::string& file, ControlCore& core, const ReloadHooks& hooks,
                               bool force) {
  // Absolute, as the configuration's source_path is kept (daemon_files.h, absolute_path).
  const std::string path = absolute_path(file.empty() ? active_->source_path : file);
  const std::string old_path = active_->source_path;
  if (pending_) return error_response("a reload is still being applied; try again");
  ReloadCandidate next = validate_reload(path, *active_, core, hooks.read_options, force);
  if (!next.config) return next.refusal;
  std::string reply;
  if (install(std::move(next.config), path, core, hooks, reply) &&
      active_->source_path != old_path) {
    hooks.file_changed(old_path);
  }
  return reply;
}

std::optional<std::string> ConfigSlot::set_trajectory(const TrajectoryOverride* trajectory,
                                                      ControlCore& core, const ReloadHooks& hooks) {
  if (pending_) return error_response("a reload is still being applied; try again");
  const std::string what = trajectory != nullptr ? trajectory->path : active_->source_path;
  ReloadCandidate next = judge_candidate(
      "trajectory", what,
      parse_config(active_->text, active_->source_path, hooks.read_options, trajectory), *active_,
      core);
  if (!next.config) return next.refusal;
  std::string reply;
  if (!install(std::move(next.config), what, core, hooks, reply)) return reply;
  return std::nullopt;
}

bool ConfigSlot::install(std::shared_ptr<const Config> next, const std::string& path,
                         ControlCore& core, const ReloadHooks& hooks, std::string& reply) {
  pending_ = std::move(next);
  const std::uint64_t validated_tick = hooks.last_tick();
  const std::uint32_t before = core.config_version();
  if (!core.offer_config(pending_.get())) {
    pending_.reset();
    reply = error_response("the loop has not taken the previous configuration yet");
    return false;
  }
  // The loop takes it at the start of its next tick.
  if (!hooks.wait_for_loop([&] { return core.config_version() != before; })) {
    reply = error_response(
        "the loop did not take the new configuration in time; it will when "
        "it next ticks");
    return false;
  }
  finish(core);
  reply = applied_reply(*active_, path, core, validated_tick);
  return true;
}

void ConfigSlot::finish(ControlCore& core) {
  if (!pending_) return;
  if (const Config* old = core.take_retired()) {
    (void)old;  // == active_.get(): freed below, off the loop thread
    active_ = std::move(pending_);
    pending_.reset();
  }
}

}  // namespace armctl
