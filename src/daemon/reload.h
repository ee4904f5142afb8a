// A live reload (`armctl reload`, SIGHUP, run.reload_on_change): validate the file, refuse what
// cannot change now, hand the new configuration to the loop and wait until it takes it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "config/config.h"
#include "config/schema.h"
#include "runtime/control_core.h"

namespace armctl {

// What a reload needs of the rest of the daemon.
struct ReloadHooks {
  // The tick of the loop's latest record (0 before any), read when validation is done.
  std::function<std::uint64_t()> last_tick;
  // Waits until taken() holds (the loop ticks meanwhile); false after a bounded time.
  std::function<bool(const std::function<bool()>& taken)> wait_for_loop;
  // After the swap, when the configuration in force came from another file than old_path.
  std::function<void(const std::string& old_path)> file_changed;
  // How files the configuration names are read (a client's reload: only what it could read).
  ConfigReadOptions read_options;
};

// The configuration in force, and the one handed to the loop and not yet taken back as
// retired (the supervisor frees the old one, never the loop).
class ConfigSlot {
 public:
  explicit ConfigSlot(std::shared_ptr<const Config> cfg) : active_(std::move(cfg)) {}

  [[nodiscard]] const Config& active() const noexcept { return *active_; }
  [[nodiscard]] bool pending() const noexcept { return pending_ != nullptr; }

  // Reloads file ("" : the file in force) into core. The reply's JSON: {"ok": true, "message":
  // "applied config HASH at tick N", ...}, or an error, the running configuration kept.
  // force: a gain may step by more than limits.max_gain_step_factor while the arm is driven
  // (never to an unstable or out-of-range value: those are the file's own errors).
  [[nodiscard]] std::string reload(const std::string& file, ControlCore& core,
                                   const ReloadHooks& hooks, bool force = false);
  // `start --trajectory`: the configuration in force (its bytes, not its file anew) with
  // trajectory's section in place of its own (null: its own again), validated and handed to
  // the loop like a reload. nullopt once the loop runs it; else the error reply, the
  // configuration in force kept.
  [[nodiscard]] std::optional<std::string> set_trajectory(const TrajectoryOverride* trajectory,
                                                          ControlCore& core,
                                                          const ReloadHooks& hooks);
  // Once the loop has taken a pending configuration: it is the one in force, the old one freed.
  void finish(ControlCore& core);

 private:
  // Hands next to the loop and waits until it takes it: true and the applied reply, or false
  // and the error reply.
  bool install(std::shared_ptr<const Config> next, const std::string& path, ControlCore& core,
               const ReloadHooks& hooks, std::string& reply);

  std::shared_ptr<const Config> active_;
  std::shared_ptr<const Config> pending_;
};

// The file at path, validated and checked against running: the new configuration, or null and
// the error reply (the errors logged). What may change depends on the core's state then
// (arm_motion: still in Ready, held in Holding, else moving); while the arm is driven a gain of
// the running controller may step by at most limits.max_gain_step_factor, unless forced. A
// trajectory that `start --trajectory` put in force stays: the file's own trajectory section is
// then not run.
struct ReloadCandidate {
  std::shared_ptr<const Config> config;
  std::string refusal;
};
[[nodiscard]] ReloadCandidate validate_reload(const std::string& path, const Config& running,
                                              const ControlCore& core,
                                              const ConfigReadOptions& options = {},
                                              bool force = false);
[[nodiscard]] ArmMotion arm_motion(LoopState s) noexcept;

}  // namespace armctl
