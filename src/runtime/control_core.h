// One tick of the rig, shared by the real-time daemon and the offline simulation:
//   HAL read -> state machine -> controller step -> safety -> HAL write -> record.
// No allocation, locks, logging or exceptions here; commands and new configurations arrive
// through atomics that the tick reads at its start.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "config/config.h"
#include "config/feasibility.h"
#include "control/inverse_dynamics.h"
#include "control/synthetic_velocity.h"
#include "hal/hal.h"
#include "hal/sim/fault_injector.h"
#include "model/trajectory.h"
#include "runtime/frozen_encoder.h"
#include "runtime/hold_window.h"
#include "runtime/motion.h"
#include "runtime/seqlock.h"
#include "runtime/start_refusal.h"
#include "runtime/tick_record.h"

namespace armctl {

// kStop: the controlled stop, then Holding. kRelease: from Holding the ramp to 0 V and Ready;
// while moving, the controlled stop first (kStopRelease is the same from any driven state).
enum class Command : std::uint8_t { kNone, kStart, kStop, kClearFault, kRelease, kStopRelease };

class ControlCore {
 public:
  // cfg must outlive the core or be replaced through offer_config(); hal and faults likewise.
  // faults: the sim backend's injected corrupt_parameter, null on the rig. Builds the
  // configuration's trajectory (may throw std::invalid_argument: a kind's impossibility).
  ControlCore(const Config& cfg, Hal& hal, FaultInjector* faults = nullptr);
  ~ControlCore();
  ControlCore(const ControlCore&) = delete;
  ControlCore& operator=(const ControlCore&) = delete;

  // Runs tick k (the period index: trajectory time follows it, so skipped periods keep the
  // reference on the wall clock). noexcept: every failure becomes a fault with 0 V written.
  // now_k >= k: the period the tick woke in; later than k after a late wake-up (a stop of the
  // process), when the HAL (the sim's plant: the arm moved on under the held output) and the
  // checks on the reading go by it, while the tick keeps its index.
  void tick(std::uint64_t k, TickRecord& rec, std::uint64_t now_k) noexcept;
  void tick(std::uint64_t k, TickRecord& rec) noexcept { tick(k, rec, k); }

  // Thread-safe requests, taken at the start of the next tick.
  void command(Command c) noexcept { pending_command_.store(c, std::memory_order_release); }
  // A command given but not yet taken by a tick.
  [[nodiscard]] bool command_pending() const noexcept {
    return pending_command_.load(std::memory_order_acquire) != Command::kNone;
  }
  // Raised by the timing layer (overrun limit); latched at the next tick.
  void raise_fault(FaultCode f) noexcept { external_fault_.store(f, std::memory_order_release); }

  // Hands a new configuration to the loop; taken at the start of a tick (see take_retired()).
  // Builds its trajectory here, off the loop. One caller (the supervisor) at a time. Returns
  // false if an earlier one is still pending, or if the trajectory cannot be built.
  bool offer_config(const Config* next) noexcept;
  // The configuration the loop let go of after a swap, for the caller to free (off the loop);
  // the trajectory it had is freed here.
  const Config* take_retired() noexcept;
  [[nodiscard]] std::uint64_t applied_tick() const noexcept {
    return applied_tick_.load(std::memory_order_acquire);
  }
  [[nodiscard]] std::uint32_t config_version() const noexcept {
    return version_.load(std::memory_order_acquire);
  }

  [[nodiscard]] LoopState state() const noexcept { return state_.load(std::memory_order_acquire); }
  [[nodiscard]] FaultCode fault() const noexcept { return fault_.load(std::memory_order_acquire); }
  [[nodiscard]] const Config& config() const noexcept { return *cfg_; }
  // The trajectory in force (the loop's; read it off the loop only while no reload swaps it).
  [[nodiscard]] const Trajectory& trajectory() const noexcept { return *traj_; }
  // The last refusal of a start (count 0: none yet). Any thread.
  [[nodiscard]] StartRefusal last_start_refusal() const noexcept {
    StartRefusal r;
    (void)refusal_.load(r);
    return r;
  }
  // Reads the encoders once (outside the loop, before it starts), so that the first tick's
  // encoder-jump check has a previous reading; the controllers are reset by every start.
  void prime() noexcept;
  // 0 V on every output and the amplifier disabled (the last act before the loop returns).
  void zero_outputs() noexcept {
    (void)hal_.write_zero();
    (void)hal_.set_enable(false);
  }
  // Studies in simulation only: feed the backend's exact joint velocity to the inverse-dynamics
  // controller instead of the Euler difference (56). The rig's HAL has none to give.
  void use_exact_velocity(bool on) noexcept { exact_velocity_ = on; }

 private:
  // What the supervisor and the timing layer asked for since the last tick.
  struct Requests {
    Command command = Command::kNone;
    FaultCode external_fault = FaultCode::kNone;
  };
  // The steps of tick(), in order.
  // A pending configuration swapped in (bumpless while the arm moves), the command and the
  // timing layer's fault taken.
  [[nodiscard]] Requests take_requests(std::uint64_t k, TickRecord& rec) noexcept;
  // In Fault: read (best effort) for status, hold 0 V, and leave it on clear-fault.
  void tick_in_fault(Command cmd, TickRecord& rec) noexcept;
  // The HAL read and every check on the measurement; y = h(q) into y and the record. now_k:
  // the period of the reading.
  [[nodiscard]] FaultCode read_and_check(std::uint64_t now_k, FaultCode external, Vec2& y,
                                         TickRecord& rec) noexcept;
  // The commands' state changes (start, stop, release); the state this tick runs in.
  // y: h(q) of this tick's reading (where an approach from Ready begins).
  [[nodiscard]] LoopState transition(LoopState s, Command cmd, std::uint64_t k,
                                     const Vec2& y) noexcept;
  // start from Ready (reset: the controllers start afresh) or Holding (they carry on from the
  // hold point): the approach planned and checked from `from` [m], then the run begun.
  // Approaching or Running, or s itself if refused.
  [[nodiscard]] LoopState begin_run(LoopState s, std::uint64_t k, const Vec2& from,
                                    bool reset) noexcept;
  // offset_m: kStartOffset's distance [m].
  void refuse_start(StartRefusal::Why why, FaultCode posture, const Violation& v,
                    double offset_m = 0.0) noexcept;
  // The ramp to 0 V from the output as it is, from tick k.
  [[nodiscard]] LoopState begin_release(std::uint64_t k) noexcept;
  // The contouring error (true one too, where the backend knows it) and det J.
  void record_geometry(const Vec2& y, TickRecord& rec) const noexcept;
  // Driven states: the reference of the sequencer, the controller's step and the voltage
  // limit; u is what to write, s follows the sequencer's phase (Approaching -> Running ->
  // Stopping -> Holding).
  [[nodiscard]] FaultCode control(std::uint64_t k, TickRecord& rec, Vec2& u, LoopState& s) noexcept;
  // Holding: whether the feedback rests this tick (the in-position window, hold_window.h).
  [[nodiscard]] bool in_position(std::uint64_t k, const MotionSample& m) noexcept;
  // Releasing: the ramp of the last command to 0 V; Ready when it ends.
  [[nodiscard]] LoopState ramp_down(std::uint64_t k, Vec2& u) noexcept;
  // The D/A write (0 V in Ready) and the record's outputs and state.
  void write_and_record(LoopState s, const Vec2& u, TickRecord& rec) noexcept;

  void enter_fault(FaultCode f, TickRecord& rec) noexcept;
  void apply_config(const Config& next, const Trajectory* traj) noexcept;
  // y = h(m.q), computed once per tick by the caller.
  [[nodiscard]] FaultCode check_measurement(const HalReading& m, const Vec2& y,
                                            std::uint64_t k) const noexcept;
  void build_controllers() noexcept;
  // Kp'[joint] of the running controller set to NaN, through the same set_gains() a reload
  // uses: the sim backend's injected corrupt_parameter (FaultInjector).
  void corrupt_running_controller(int joint) noexcept;

  const Config* cfg_;
  Hal& hal_;
  FaultInjector* faults_;
  // The trajectory of cfg_, and of the pending configuration (built by offer_config), and the
  // one a swap let go of (freed by take_retired, off the loop).
  std::unique_ptr<const Trajectory> traj_;
  std::atomic<const Trajectory*> pending_traj_{nullptr};
  std::atomic<const Trajectory*> retired_traj_{nullptr};
  MotionSequencer motion_;
  HoldWindow hold_;
  bool release_after_stop_ = false;
  FaultCode ready_warning_ = FaultCode::kNone;  // Ready: the limit the posture breaks
  SeqLock<StartRefusal> refusal_;
  std::uint32_t refusal_count_ = 0;
  std::optional<SyntheticVelocityController> sv_;
  std::optional<InverseDynamicsController> id_;
  std::atomic<LoopState> state_{LoopState::kReady};
  std::atomic<FaultCode> fault_{FaultCode::kNone};
  std::atomic<Command> pending_command_{Command::kNone};
  std::atomic<FaultCode> external_fault_{FaultCode::kNone};
  std::atomic<const Config*> pending_config_{nullptr};
  std::atomic<const Config*> retired_{nullptr};
  std::atomic<std::uint64_t> applied_tick_{0};
  std::atomic<std::uint32_t> version_{1};

  HalReading reading_{};
  Vec2 last_q_ = Vec2::Zero();
  bool have_last_q_ = false;
  std::uint64_t last_q_tick_ = 0;
  Vec2 last_u_ = Vec2::Zero();
  Vec2 ramp_from_u_ = Vec2::Zero();
  std::uint64_t release_tick_ = 0;
  bool exact_velocity_ = false;
  FrozenEncoderWatch frozen_watch_;
};

}  // namespace armctl
