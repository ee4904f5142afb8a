#include "runtime/control_core.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armctl {

namespace {
constexpr double kDeg = M_PI / 180.0;

void put(Pair& dst, const Vec2& v) noexcept { dst = {v(0), v(1)}; }

// One encoder count [rad] of the coarsest configured encoder, the measurement's resolution.
double encoder_resolution(const Config& c) noexcept {
  int counts = c.plant.counts_per_rev;
  if (c.hal.backend == HalBackend::kComedi) {
    counts =
        std::min(c.hal.comedi.encoder_counts_per_rev[0], c.hal.comedi.encoder_counts_per_rev[1]);
  }
  return counts > 0 ? 2.0 * M_PI / counts : 0.0;
}

// Each joint's count [rad] (0: exact positions).
Vec2 encoder_resolutions(const Config& c) noexcept {
  Vec2 counts = Vec2::Constant(c.plant.counts_per_rev);
  if (c.hal.backend == HalBackend::kComedi) {
    counts = {c.hal.comedi.encoder_counts_per_rev[0], c.hal.comedi.encoder_counts_per_rev[1]};
  }
  return counts.unaryExpr([](double n) { return n > 0.0 ? 2.0 * M_PI / n : 0.0; });
}
}  // namespace

ControlCore::ControlCore(const Config& cfg, Hal& hal, FaultInjector* faults)
    : cfg_(&cfg),
      hal_(hal),
      faults_(faults),
      traj_(std::make_unique<Trajectory>(cfg.trajectory, cfg.model)) {
  build_controllers();
}

ControlCore::~ControlCore() {
  delete pending_traj_.load(std::memory_order_acquire);
  delete retired_traj_.load(std::memory_order_acquire);
}

const Config* ControlCore::take_retired() noexcept {
  delete retired_traj_.exchange(nullptr, std::memory_order_acq_rel);
  return retired_.exchange(nullptr, std::memory_order_acq_rel);
}

void ControlCore::corrupt_running_controller(int joint) noexcept {
  // A copy of the gains in force with one value NaN, handed over exactly as a reload's are: the
  // controller's own arithmetic must then produce the non-finite command the safety layer sees.
  if (cfg_->controller.type == ControllerKind::kSyntheticVelocity) {
    SyntheticVelocityGains g = sv_->gains();
    g.kp(joint) = std::numeric_limits<double>::quiet_NaN();
    sv_->set_gains(g);
  } else {
    InverseDynamicsGains g = id_->gains();
    g.kp(joint) = std::numeric_limits<double>::quiet_NaN();
    id_->set_gains(g);
  }
}

void ControlCore::build_controllers() noexcept {
  const Config& c = *cfg_;
  sv_.emplace(c.model, c.controller.synthetic_velocity, c.loop.period_s);
  id_.emplace(c.model, c.controller.inverse_dynamics, c.loop.period_s);
}

bool ControlCore::offer_config(const Config* next) noexcept {
  if (pending_config_.load(std::memory_order_acquire) != nullptr) return false;
  // A trajectory the last swap let go of and nobody took: freed here, off the loop, before the
  // next swap can retire another.
  delete retired_traj_.exchange(nullptr, std::memory_order_acq_rel);
  const Trajectory* traj = nullptr;
  try {
    traj = new Trajectory(next->trajectory, next->model);
  } catch (...) {
    return false;  // a validated configuration builds; this is the last line of defence
  }
  // The trajectory is published before the configuration that the loop takes first.
  delete pending_traj_.exchange(traj, std::memory_order_acq_rel);
  const Config* expected = nullptr;
  if (pending_config_.compare_exchange_strong(expected, next, std::memory_order_acq_rel)) {
    return true;
  }
  delete pending_traj_.exchange(nullptr, std::memory_order_acq_rel);
  return false;
}

void ControlCore::apply_config(const Config& next, const Trajectory* traj) noexcept {
  const LoopState s = state();
  cfg_ = &next;
  // The new trajectory; the old one goes to the supervisor to free (no free on the loop).
  if (traj != nullptr) {
    const Trajectory* old = traj_.release();
    traj_.reset(traj);
    // Empty: offer_config freed any earlier one before it offered this configuration.
    retired_traj_.store(old, std::memory_order_release);
  }
  if (driven(s)) {
    // Bumpless: the controller states survive, the gains change (set_gains rescales xi and x).
    // The supervisor only offers configurations whose model and controller type equal the
    // running ones while the arm is driven, and a new trajectory only while it holds (the
    // sequencer's hold point is unchanged; the next start approaches from it).
    sv_->set_gains(next.controller.synthetic_velocity);
    id_->set_gains(next.controller.inverse_dynamics);
  } else {
    build_controllers();
  }
}

void ControlCore::prime() noexcept {
  if (hal_.read(reading_) == HalStatus::kOk) {
    last_q_ = reading_.q;
    have_last_q_ = true;
  }
}

void ControlCore::enter_fault(FaultCode f, TickRecord& rec) noexcept {
  (void)hal_.write_zero();  // best effort: the fault may be the HAL itself
  (void)hal_.set_enable(false);
  last_u_.setZero();
  fault_.store(f, std::memory_order_release);
  state_.store(LoopState::kFault, std::memory_order_release);
  rec.state = LoopState::kFault;
  rec.fault = f;
  rec.u = {0.0, 0.0};
}

FaultCode ControlCore::check_measurement(const HalReading& m, const Vec2& y,
                                         std::uint64_t k) const noexcept {
  const LimitsConfig& l = cfg_->limits;
  if (!m.q.allFinite()) return FaultCode::kHalRead;
  if (have_last_q_) {
    // A step larger than the fastest motion the limits allow, plus two counts of quantisation,
    // cannot come from the arm: it is a glitch (noise on the encoder lines, a lost counter).
    // The time since the last reading counts whole skipped periods too.
    const auto periods = static_cast<double>(k - last_q_tick_);
    const double allowed = l.max_joint_speed_rad_s * cfg_->loop.period_s * periods +
                           2.0 * encoder_resolution(*cfg_) + 1e-9;
    if ((m.q - last_q_).cwiseAbs().maxCoeff() > allowed) return FaultCode::kEncoderJump;
  }
  for (int i = 0; i < 2; ++i) {
    const double q_deg = m.q(i) / kDeg;
    if (q_deg < l.q_min_deg(i) || q_deg > l.q_max_deg(i)) return FaultCode::kJointLimit;
  }
  const double r = y.norm();
  if (r < l.workspace_r_min_m || r > l.workspace_r_max_m) return FaultCode::kWorkspace;
  if (std::abs(Kinematics(cfg_->model).jacobian_det(m.q)) < l.det_j_min_m2) {
    return FaultCode::kSingular;
  }
  return FaultCode::kNone;
}

void ControlCore::tick(std::uint64_t k, TickRecord& rec, std::uint64_t now_k) noexcept {
  rec = TickRecord{};
  rec.tick = k;
  hal_.on_tick(now_k);
  const Requests req = take_requests(k, rec);
  if (state() == LoopState::kFault) return tick_in_fault(req.command, rec);

  Vec2 y;
  if (const FaultCode f = read_and_check(now_k, req.external_fault, y, rec);
      f != FaultCode::kNone) {
    return enter_fault(f, rec);
  }
  LoopState s = transition(state(), req.command, k, y);
  record_geometry(y, rec);

  Vec2 u = Vec2::Zero();
  if (s == LoopState::kReleasing) {
    s = ramp_down(k, u);
  } else if (driven(s)) {
    if (const FaultCode f = control(k, rec, u, s); f != FaultCode::kNone) {
      return enter_fault(f, rec);
    }
  }
  write_and_record(s, u, rec);
}

ControlCore::Requests ControlCore::take_requests(std::uint64_t k, TickRecord& rec) noexcept {
  if (const Config* next = pending_config_.load(std::memory_order_acquire)) {
    const Config* old = cfg_;
    // The trajectory first, then the slot freed: offer_config touches pending_traj_ only while
    // pending_config_ is empty.
    apply_config(*next, pending_traj_.exchange(nullptr, std::memory_order_acq_rel));
    pending_config_.store(nullptr, std::memory_order_release);
    retired_.store(old, std::memory_order_release);
    applied_tick_.store(k, std::memory_order_release);
    version_.fetch_add(1, std::memory_order_acq_rel);
    rec.config_applied = true;
    // A new run.stop_ramp_s mid-ramp ramps from where the output is now over the new time: a
    // longer ramp never steps the output back up.
    if (state() == LoopState::kReleasing) {
      ramp_from_u_ = last_u_;
      release_tick_ = k;
    }
  }
  rec.config_version = version_.load(std::memory_order_relaxed);
  Requests req;
  req.command = pending_command_.exchange(Command::kNone, std::memory_order_acq_rel);
  req.external_fault = external_fault_.exchange(FaultCode::kNone, std::memory_order_acq_rel);
  return req;
}

void ControlCore::tick_in_fault(Command cmd, TickRecord& rec) noexcept {
  // Keep reading (best effort) so that status shows where the arm is; outputs stay at 0 V.
  if (hal_.read(reading_) == HalStatus::kOk) {
    put(rec.q, reading_.q);
    put(rec.y, Kinematics(cfg_->model).forward(reading_.q));
  }
  (void)hal_.write_zero();
  if (cmd == Command::kClearFault) {
    fault_.store(FaultCode::kNone, std::memory_order_release);
    state_.store(LoopState::kReady, std::memory_order_release);
    have_last_q_ = false;  // the arm may have been moved by hand while faulted
    frozen_watch_.restart();
    // The controllers come back from the configuration, which also undoes an injected
    // corrupt_parameter (the next start resets their states in any case).
    build_controllers();
  }
  rec.state = state();
  rec.fault = fault();
}

FaultCode ControlCore::read_and_check(std::uint64_t now_k, FaultCode external, Vec2& y,
                                      TickRecord& rec) noexcept {
  if (hal_.read(reading_) != HalStatus::kOk) return FaultCode::kHalRead;
  put(rec.q, reading_.q);
  y = Kinematics(cfg_->model).forward(reading_.q);  // once per tick: limits, record, contour
  put(rec.y, y);
  if (external != FaultCode::kNone) return external;
  ready_warning_ = FaultCode::kNone;
  if (const FaultCode f = check_measurement(reading_, y, now_k); f != FaultCode::kNone) {
    const bool posture =
        f == FaultCode::kJointLimit || f == FaultCode::kWorkspace || f == FaultCode::kSingular;
    // In Ready nothing is driven: a posture beyond a limit is reported, not latched (a fault
    // would re-latch at once after clear-fault, and only a restart would recover the bench).
    if (!posture || state() != LoopState::kReady) return f;
    ready_warning_ = f;
    rec.warning = f;
  }
  FrozenEncoderWatch::Reading watched;
  watched.q = reading_.q;
  watched.k = now_k;
  watched.prev_q = last_q_;
  watched.prev_k = last_q_tick_;
  watched.have_prev = have_last_q_;
  watched.held_u = last_u_;
  watched.settling = state() == LoopState::kStopping || state() == LoopState::kHolding;
  if (frozen_watch_.frozen(watched, cfg_->limits, cfg_->loop.period_s)) {
    return FaultCode::kEncoderFrozen;
  }
  last_q_ = reading_.q;
  last_q_tick_ = now_k;
  have_last_q_ = true;
  return FaultCode::kNone;
}

LoopState ControlCore::transition(LoopState s, Command cmd, std::uint64_t k,
                                  const Vec2& y) noexcept {
  const bool moving = s == LoopState::kApproaching || s == LoopState::kRunning;
  switch (cmd) {
    case Command::kStart:
      if (s == LoopState::kReady) return begin_run(s, k, y, true);
      if (s == LoopState::kHolding) return begin_run(s, k, motion_.hold_point(), false);
      return s;
    case Command::kStop:
    case Command::kStopRelease:
    case Command::kRelease:
      if (cmd != Command::kStop) release_after_stop_ = true;
      if (moving) {
        motion_.stop(k, cfg_->run.stop_time_s, cfg_->loop.period_s);
        state_.store(LoopState::kStopping, std::memory_order_release);
        return LoopState::kStopping;
      }
      if (s == LoopState::kHolding && release_after_stop_) return begin_release(k);
      return s;
    case Command::kNone:
    case Command::kClearFault:
      return s;
  }
  return s;
}

void ControlCore::refuse_start(StartRefusal::Why why, FaultCode posture, const Violation& v,
                               double offset_m) noexcept {
  StartRefusal r;
  r.why = why;
  r.posture = posture;
  r.approach = v;
  r.offset_m = offset_m;
  r.max_offset_m = cfg_->run.max_start_offset_m;
  r.count = ++refusal_count_;
  refusal_.store(r);
}

LoopState ControlCore::begin_run(LoopState s, std::uint64_t k, const Vec2& from,
                                 bool reset) noexcept {
  if (ready_warning_ != FaultCode::kNone) {
    refuse_start(StartRefusal::Why::kPosture, ready_warning_, Violation{});
    return s;
  }
  const double period = cfg_->loop.period_s;
  const CartesianReference target = traj_->at(0.0);
  MinJerkMove approach;
  std::uint64_t n_approach = 0;
  if (cfg_->run.approach == ApproachMode::kNone) {
    // The reference starts where the trajectory does: a tip far from there is a step.
    const double offset = (target.y - from).norm();
    if (!(offset <= cfg_->run.max_start_offset_m)) {
      refuse_start(StartRefusal::Why::kStartOffset, FaultCode::kNone, Violation{}, offset);
      return s;
    }
  } else {
    CartesianReference rest;
    rest.y = from;
    const ApproachConfig& a = cfg_->approach;
    MinJerkMove planned;
    if (!MinJerkMove::plan(rest, target, a.max_speed_mps, a.max_accel_mps2, a.max_duration_s,
                           planned)) {
      refuse_start(StartRefusal::Why::kApproachPlan, FaultCode::kNone, Violation{});
      return s;
    }
    // A whole number of ticks, so that the trajectory's clock is the paper's k T arithmetic.
    n_approach = static_cast<std::uint64_t>(std::ceil(planned.duration_s() / period - 1e-9));
    approach = MinJerkMove(rest, target, static_cast<double>(n_approach) * period);
    // Before anything moves: the whole approach through the limits, 129 samples of it.
    const ReferenceCheck check(*cfg_);
    for (int i = 0; i <= 128; ++i) {
      const double t = approach.duration_s() * i / 128.0;
      if (const Violation v = check.check(t, approach.at(t))) {
        refuse_start(StartRefusal::Why::kApproachLimit, FaultCode::kNone, v);
        return s;
      }
    }
  }
  // A run begins a new stillness stretch: a hold may have rested on one count for seconds at a
  // low voltage, and the start drives harder before the first count can change.
  frozen_watch_.restart();
  if (reset) {
    ControlInput in;
    in.ref = n_approach > 0 ? approach.at(0.0) : target;
    in.q = reading_.q;
    sv_->reset(in);
    id_->reset(in);
    (void)hal_.set_enable(true);
  }
  release_after_stop_ = false;
  motion_.begin(k, approach, n_approach, cfg_->run.stop_time_s);
  const LoopState next = n_approach > 0 ? LoopState::kApproaching : LoopState::kRunning;
  state_.store(next, std::memory_order_release);
  return next;
}

LoopState ControlCore::begin_release(std::uint64_t k) noexcept {
  release_tick_ = k;
  ramp_from_u_ = last_u_;
  release_after_stop_ = false;
  state_.store(LoopState::kReleasing, std::memory_order_release);
  return LoopState::kReleasing;
}

void ControlCore::record_geometry(const Vec2& y, TickRecord& rec) const noexcept {
  const Kinematics kin(cfg_->model);
  rec.ec_m = traj_->contouring_error(y);
  if (reading_.has_exact_qdot)
    rec.ec_true_m = traj_->contouring_error(kin.forward(reading_.exact_q));
  rec.det_j = kin.jacobian_det(reading_.q);
  rec.warning = ready_warning_;
}

FaultCode ControlCore::control(std::uint64_t k, TickRecord& rec, Vec2& u, LoopState& s) noexcept {
  const MotionSample m = motion_.at(k, *traj_, cfg_->loop.period_s);
  ControlInput in;
  in.ref = m.ref;
  in.q = reading_.q;
  in.has_exact_qdot = exact_velocity_ && reading_.has_exact_qdot;
  in.exact_qdot = reading_.exact_qdot;
  in.in_position = in_position(k, m);
  in.holding = m.phase == MotionPhase::kHold;
  if (int joint = 0; faults_ != nullptr && faults_->take_gain_corruption(joint))
    corrupt_running_controller(joint);
  ControlOutput out;
  if (cfg_->controller.type == ControllerKind::kSyntheticVelocity) {
    sv_->step(in, out);
  } else {
    id_->step(in, out);
  }
  if (!out.ok) return out.u.allFinite() ? FaultCode::kUnreachable : FaultCode::kNonFinite;
  rec.t_s = m.trajectory_t_s;
  put(rec.yd, out.yd);
  rec.etrack_m = (out.yd - out.y).norm();
  put(rec.omega_d, out.omega_d);
  put(rec.theta, out.theta);
  put(rec.xi, out.xi);
  put(rec.qd, out.qd);
  put(rec.qdot_est, out.qdot_est);
  u = out.u;
  const Vec2& lim = cfg_->limits.u_max_V;
  if ((u.cwiseAbs() - lim).maxCoeff() > 0.0) {
    if (cfg_->limits.u_policy == VoltagePolicy::kFault) return FaultCode::kVoltageLimit;
    u = u.cwiseMax(-lim).cwiseMin(lim);
  }
  // The state follows the sequencer: the approach's end, a finite run's end, the stop's end.
  LoopState next = s;
  switch (m.phase) {
    case MotionPhase::kApproach:
      next = LoopState::kApproaching;
      break;
    case MotionPhase::kTrajectory:
      next = LoopState::kRunning;
      break;
    case MotionPhase::kStop:
      next = LoopState::kStopping;
      break;
    case MotionPhase::kHold:
    case MotionPhase::kIdle:
      next = LoopState::kHolding;
      break;
  }
  if (next != s) {
    s = next;
    state_.store(s, std::memory_order_release);
  }
  // stop --release (or SIGTERM): once at rest, the ramp to 0 V from this tick's output.
  if (s == LoopState::kHolding && release_after_stop_) {
    last_u_ = u;
    s = begin_release(k);
  }
  return FaultCode::kNone;
}

bool ControlCore::in_position(std::uint64_t k, const MotionSample& m) noexcept {
  if (m.phase != MotionPhase::kHold) {
    hold_.end();
    return false;
  }
  if (!hold_.active()) {
    // The hold point in joint angles (50), on the rig's elbow branch; unreachable: no window.
    JointReference jr;
    if (!joint_reference(Kinematics(cfg_->model), m.ref.y, Vec2::Zero(), Vec2::Zero(), jr)) {
      return false;
    }
    hold_.begin(jr.q, encoder_resolutions(*cfg_));
  }
  const RunConfig& run = cfg_->run;
  const auto settle =
      static_cast<std::uint64_t>(std::llround(run.hold_settle_s / cfg_->loop.period_s));
  return hold_.rest(k, reading_.q, run.hold_window_counts, settle);
}

LoopState ControlCore::ramp_down(std::uint64_t k, Vec2& u) noexcept {
  // Linear ramp of the last command to 0 V over run.stop_ramp_s, then 0 V and Ready.
  const double ramp_ticks = cfg_->run.stop_ramp_s / cfg_->loop.period_s;
  const double done = ramp_ticks > 0.0 ? static_cast<double>(k - release_tick_) / ramp_ticks : 1.0;
  if (done >= 1.0) {
    (void)hal_.set_enable(false);
    state_.store(LoopState::kReady, std::memory_order_release);
    return LoopState::kReady;
  }
  // limits.u_max_V holds in every state, from the tick a reload lowers it.
  const Vec2& lim = cfg_->limits.u_max_V;
  u = ((1.0 - done) * ramp_from_u_).cwiseMax(-lim).cwiseMin(lim);
  return LoopState::kReleasing;
}

void ControlCore::write_and_record(LoopState s, const Vec2& u, TickRecord& rec) noexcept {
  const HalStatus ws = (s == LoopState::kReady) ? hal_.write_zero() : hal_.write(u);
  if (ws != HalStatus::kOk) return enter_fault(FaultCode::kHalWrite, rec);
  last_u_ = u;
  put(rec.u, u);
  rec.state = s;
  rec.fault = FaultCode::kNone;
}

}  // namespace armctl
