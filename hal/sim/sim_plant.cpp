#include "hal/sim/sim_plant.h"

#include <cmath>

namespace armctl {

SimPlant::SimPlant(const SimPlantParams& p) noexcept
    : p_(p),
      dyn_(p.theta),
      q_(p.q0_rad),
      qdot_(p.qdot0_rad_s),
      rng_(p.noise_seed),
      unmodeled_on_(p.unmodeled.any()),
      unmodeled_(p.unmodeled) {}

void SimPlant::step(const Eigen::Vector2d& u_V) noexcept {
  u_ = u_V.cwiseMax(-p_.u_limit_V).cwiseMin(p_.u_limit_V);
  if (!u_.allFinite()) u_.setZero();  // a D/A cannot output NaN
  const double h = p_.period_s / p_.substeps;
  if (unmodeled_on_) {
    u_ = unmodeled_.quantise(u_, p_.u_limit_V);  // what the D/A outputs
    unmodeled_.step(dyn_, u_, drive_gain_, external_V_, h, p_.substeps, q_, qdot_);
    return;
  }
  // What reaches the joints: the amplifiers' share of the D/A output plus any push [V].
  const Eigen::Vector2d drive =
      drive_altered_ ? Eigen::Vector2d(drive_gain_.cwiseProduct(u_) + external_V_) : u_;
  // State s = (q, qdot); sdot = (qdot, M^-1 (u - C qdot - Fv qdot - f_cl)). Classical RK4.
  for (int i = 0; i < p_.substeps; ++i) {
    const Eigen::Vector2d k1q = qdot_;
    const Eigen::Vector2d k1v = dyn_.acceleration(q_, qdot_, drive);
    const Eigen::Vector2d k2q = qdot_ + 0.5 * h * k1v;
    const Eigen::Vector2d k2v = dyn_.acceleration(q_ + 0.5 * h * k1q, k2q, drive);
    const Eigen::Vector2d k3q = qdot_ + 0.5 * h * k2v;
    const Eigen::Vector2d k3v = dyn_.acceleration(q_ + 0.5 * h * k2q, k3q, drive);
    const Eigen::Vector2d k4q = qdot_ + h * k3v;
    const Eigen::Vector2d k4v = dyn_.acceleration(q_ + h * k3q, k4q, drive);
    q_ += (h / 6.0) * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    qdot_ += (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
}

void SimPlant::set_drive_gain(const Eigen::Vector2d& gain) noexcept {
  drive_gain_ = gain;
  refresh_drive_altered();
}

void SimPlant::set_external_torque(const Eigen::Vector2d& torque_V) noexcept {
  external_V_ = torque_V;
  refresh_drive_altered();
}

void SimPlant::refresh_drive_altered() noexcept {
  drive_altered_ = drive_gain_ != Eigen::Vector2d::Ones() || external_V_ != Eigen::Vector2d::Zero();
}

void SimPlant::measure(HalReading& out) noexcept {
  Eigen::Vector2d q = q_;
  if (p_.noise_std_rad > 0.0) {
    q(0) += p_.noise_std_rad * noise_(rng_);
    q(1) += p_.noise_std_rad * noise_(rng_);
  }
  if (p_.counts_per_rev > 0) {
    const double delta = 2.0 * M_PI / p_.counts_per_rev;  // [rad/count]
    for (int i = 0; i < 2; ++i) {
      const double c = std::floor((q(i) - p_.q0_rad(i)) / delta + p_.encoder_phase(i));
      out.counts[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(c);
      out.q(i) = p_.q0_rad(i) + c * delta;
    }
  } else {
    out.q = q;
    out.counts = {0, 0};
  }
  out.has_exact_qdot = true;
  out.exact_q = q_;
  out.exact_qdot = qdot_;
}

HalStatus SimHal::read(HalReading& out) noexcept {
  plant_.measure(out);
  if (!armed_) return HalStatus::kOk;
  const SimPlantParams& p = plant_.params();
  const double delta = p.counts_per_rev > 0 ? 2.0 * M_PI / p.counts_per_rev : 0.0;  // [rad]
  for (std::size_t i = 0; i < p.fault_count; ++i) {
    const SimFault& f = p.faults[i];
    if (fired_[i] || plant_k_ < enable_k_ + f.at_periods) continue;
    const auto j = static_cast<std::size_t>(f.joint);
    if (f.kind == SimFaultKind::kEncoderGlitch) {
      // One reading off by `counts`: the counter itself is intact, so the next read is right.
      out.counts[j] += f.counts;
      out.q(f.joint) += static_cast<double>(f.counts) * delta;
      fired_[i] = true;
    } else if (f.kind == SimFaultKind::kEncoderFreeze) {
      frozen_[j] = true;
      frozen_counts_[j] = out.counts[j];
      frozen_q_(f.joint) = out.q(f.joint);
      fired_[i] = true;
    }
  }
  // The true state (exact_q, exact_qdot) moves on: only the encoder is stuck.
  for (int j = 0; j < 2; ++j) {
    if (!frozen_[static_cast<std::size_t>(j)]) continue;
    out.counts[static_cast<std::size_t>(j)] = frozen_counts_[static_cast<std::size_t>(j)];
    out.q(j) = frozen_q_(j);
  }
  return HalStatus::kOk;
}

namespace {
constexpr std::uint64_t kMaxCatchUpPeriods = 1000;
}  // namespace

void SimHal::on_tick(std::uint64_t k) noexcept {
  if (!started_) {
    started_ = true;
    plant_k_ = k;
    return;
  }
  // Catch up at most 1 s of skipped periods in one tick, so that a long stall (a debugger,
  // SIGSTOP) cannot turn into a tick of unbounded length; beyond that the plant's time lags.
  if (k > plant_k_ + kMaxCatchUpPeriods) plant_k_ = k - kMaxCatchUpPeriods;
  const bool loads = scheduled_ && plant_.params().fault_count > 0;
  for (; plant_k_ < k; ++plant_k_) {
    if (loads) apply_loads();
    plant_.step(held_u_);
  }
}

void SimHal::apply_loads() noexcept {
  const SimPlantParams& p = plant_.params();
  Eigen::Vector2d push = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < p.fault_count; ++i) {
    const SimFault& f = p.faults[i];
    const std::uint64_t due = enable_k_ + f.at_periods;
    if (plant_k_ < due) continue;
    if (f.kind == SimFaultKind::kExternalTorque) {
      // The world does not know the amplifier's state: a push lasts its duration regardless.
      if (plant_k_ < due + f.duration_periods) push(f.joint) += f.torque_V;
    } else if (!armed_ || fired_[i]) {
      continue;
    } else if (f.kind == SimFaultKind::kPayload) {
      plant_.set_theta(f.theta);
      fired_[i] = true;
    } else if (f.kind == SimFaultKind::kAmplifierLoss) {
      Eigen::Vector2d gain = plant_.drive_gain();
      gain(f.joint) = f.gain;
      plant_.set_drive_gain(gain);
      fired_[i] = true;
    }
  }
  plant_.set_external_torque(push);
}

HalStatus SimHal::write(const Eigen::Vector2d& u_V) noexcept {
  if (armed_) {
    const SimPlantParams& p = plant_.params();
    for (std::size_t i = 0; i < p.fault_count; ++i) {
      const SimFault& f = p.faults[i];
      if (f.kind != SimFaultKind::kDacWriteFail || fired_[i] || plant_k_ < enable_k_ + f.at_periods)
        continue;
      // The D/A keeps its previous value, as a card does when a write does not reach it.
      fired_[i] = true;
      last_error_ = "injected fault: D/A write failed (plant.faults dac_write_fail)";
      return HalStatus::kWriteFailed;
    }
  }
  held_u_ = u_V;
  return HalStatus::kOk;
}

bool SimHal::take_gain_corruption(int& joint) noexcept {
  if (!armed_) return false;
  const SimPlantParams& p = plant_.params();
  for (std::size_t i = 0; i < p.fault_count; ++i) {
    const SimFault& f = p.faults[i];
    if (f.kind != SimFaultKind::kCorruptGain || fired_[i] || plant_k_ < enable_k_ + f.at_periods)
      continue;
    fired_[i] = true;
    joint = f.joint;
    return true;
  }
  return false;
}

// Never fails, not even under an injected D/A fault: the fault path's 0 V must reach the plant.
HalStatus SimHal::write_zero() noexcept {
  held_u_.setZero();
  return HalStatus::kOk;
}

HalStatus SimHal::set_enable(bool on) noexcept {
  if (on && !armed_) {
    armed_ = true;
    enable_k_ = plant_k_;
    scheduled_ = true;
    fired_.fill(false);
    // Every start begins with the arm as configured; its payload comes again at its at_s.
    plant_.set_theta(plant_.params().theta);
    plant_.set_drive_gain(Eigen::Vector2d::Ones());
  } else if (!on) {
    armed_ = false;
    frozen_.fill(false);
    plant_.set_drive_gain(Eigen::Vector2d::Ones());  // a restarted amplifier delivers again
  }
  return HalStatus::kOk;
}

}  // namespace armctl
