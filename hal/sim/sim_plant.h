// The simulated rig: model (43)-(48) integrated between samples with a zero-order hold on u,
// fixed-step classical Runge-Kutta (RK4) with a configurable number of sub-steps per sample,
// D/A saturation, incremental-encoder quantisation, optional noise and model mismatch.
#pragma once

#include <array>
#include <cstddef>
#include <random>

#include "hal/hal.h"
#include "hal/sim/fault_injector.h"
#include "hal/sim/unmodeled.h"
#include "model/dynamics.h"

namespace armctl {

// Faults the simulated rig injects into its own I/O (configured as plant.faults). Each is armed
// when the amplifier is enabled (the loop enters Running) and fires `at_periods` periods later.
enum class SimFaultKind : std::uint8_t {
  kEncoderGlitch,  // one read: `joint`'s count jumps by `counts` (noise on the encoder lines)
  kEncoderFreeze,  // every read from then on, until the amplifier is disabled: the count stays
  kDacWriteFail,   // one write() of a command fails; write_zero() still works
  kCorruptGain,    // once: the running controller's Kp'[joint] becomes NaN (FaultInjector)
  // The loads on the arm itself, applied to the plant period by period (SimHal::on_tick):
  kExternalTorque,  // torque_V added to joint's drive for duration_periods, after the D/A
  kPayload,         // from then on the plant's theta is `theta` (a mass picked up)
  kAmplifierLoss,   // from then on joint's amplifier delivers gain x the D/A output
};
struct SimFault {
  SimFaultKind kind = SimFaultKind::kEncoderGlitch;
  std::uint64_t at_periods = 0;        // periods after the amplifier was enabled
  int joint = 0;                       // 0 or 1
  std::int64_t counts = 0;             // glitch size [counts], signed
  double torque_V = 0.0;               // external torque in the model's volt units, signed
  std::uint64_t duration_periods = 0;  // external torque: how long it acts
  double gain = 1.0;                   // amplifier loss: the fraction delivered, [0, 1]
  ThetaVector theta = kPaperTheta;     // payload: the plant's theta with the mass on
};
inline constexpr std::size_t kMaxSimFaults = 8;

struct SimPlantParams {
  ThetaVector theta = kPaperTheta;  // the plant's own theta: differs from the controller's for
                                    // model-mismatch studies
  Eigen::Vector2d q0_rad{M_PI / 4.0, M_PI / 2.0};  // q(0) = [45, 90] deg (Section 4.2)
  Eigen::Vector2d qdot0_rad_s = Eigen::Vector2d::Zero();
  double period_s = 1e-3;  // T [s]
  int substeps = 10;       // RK4 steps per sample
  // Encoder: counts = floor((q - q0) / delta + phase), delta = 2 pi / counts_per_rev. The
  // counter is preloaded at q0; phase in [0, 1) is where the first edge lies (0.5 = rounding).
  // counts_per_rev <= 0 means exact (unquantised) positions.
  int counts_per_rev = 2000;
  Eigen::Vector2d encoder_phase{0.5, 0.5};
  double noise_std_rad = 0.0;  // white Gaussian noise on q before quantisation [rad]
  std::uint64_t noise_seed = 1;
  double u_limit_V = 10.0;                       // D/A range +-10 V
  std::array<SimFault, kMaxSimFaults> faults{};  // the first fault_count are active
  std::size_t fault_count = 0;
  // The rig's effects the model lacks (plant.unmodeled, hal/sim/unmodeled.h); all off: the step
  // is the model's alone.
  UnmodeledParams unmodeled{};
};

class SimPlant {
 public:
  SimPlant(const SimPlantParams& p) noexcept;

  // Advances the state from t_k to t_k + T with u held (ZOH), saturated at the D/A range (and,
  // with plant.unmodeled on, quantised, delayed and lagged on its way to the motors).
  void step(const Eigen::Vector2d& u_V) noexcept;
  // Encoder view of the current state.
  void measure(HalReading& out) noexcept;

  [[nodiscard]] const Eigen::Vector2d& q() const noexcept { return q_; }
  [[nodiscard]] const Eigen::Vector2d& qdot() const noexcept { return qdot_; }
  [[nodiscard]] const Eigen::Vector2d& applied_u() const noexcept { return u_; }  // D/A [V]
  [[nodiscard]] const UnmodeledPlant& unmodeled() const noexcept { return unmodeled_; }
  [[nodiscard]] const SimPlantParams& params() const noexcept { return p_; }
  [[nodiscard]] const Dynamics& dynamics() const noexcept { return dyn_; }
  void set_state(const Eigen::Vector2d& q, const Eigen::Vector2d& qdot) noexcept {
    q_ = q;
    qdot_ = qdot;
    unmodeled_.release();
  }
  // Loads on the arm (injected faults). The drive the arm gets in (43) is
  //   gain .* sat(u) + external  [V]
  // so a push is not limited by the D/A. All copy fixed-size values: no allocation.
  void set_theta(const ThetaVector& theta) noexcept { dyn_ = Dynamics(theta); }
  void set_drive_gain(const Eigen::Vector2d& gain) noexcept;
  void set_external_torque(const Eigen::Vector2d& torque_V) noexcept;
  [[nodiscard]] const Eigen::Vector2d& drive_gain() const noexcept { return drive_gain_; }
  [[nodiscard]] const Eigen::Vector2d& external_torque() const noexcept { return external_V_; }

 private:
  void refresh_drive_altered() noexcept;

  SimPlantParams p_;
  Dynamics dyn_;
  Eigen::Vector2d q_, qdot_, u_ = Eigen::Vector2d::Zero();
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  // Injected loads; drive_altered_ is false while they are 1 and 0, so that step() then
  // integrates exactly sat(u).
  Eigen::Vector2d drive_gain_ = Eigen::Vector2d::Ones();
  Eigen::Vector2d external_V_ = Eigen::Vector2d::Zero();
  bool drive_altered_ = false;
  // plant.unmodeled: decided once at construction, so that with every effect off step() is the
  // plain RK4 of the model and costs one predictable branch more.
  bool unmodeled_on_ = false;
  UnmodeledPlant unmodeled_;
};

// The simulator as a HAL backend, on the loop's clock: write() latches u (the D/A holds it),
// on_tick(k) integrates the plant with that u up to time k T (several periods if the loop
// skipped some or woke late, as the real arm would move on), read() samples the encoders. The
// daemon drives it exactly as it drives the Comedi card.
//
// Injected faults (SimPlantParams::faults) act inside read() and write(), the loads on the arm
// (external torque, payload, amplifier loss) in on_tick() before each period's step, on state
// sized here at construction: nothing is allocated on the loop thread. A corrupted gain is the
// core's to apply: the core given this backend as its FaultInjector asks take_gain_corruption().
class SimHal final : public Hal, public FaultInjector {
 public:
  explicit SimHal(const SimPlantParams& p) : plant_(p) {}
  [[nodiscard]] const char* name() const noexcept override { return "sim"; }
  void on_tick(std::uint64_t k) noexcept override;
  [[nodiscard]] HalStatus read(HalReading& out) noexcept override;
  [[nodiscard]] HalStatus write(const Eigen::Vector2d& u_V) noexcept override;
  [[nodiscard]] HalStatus write_zero() noexcept override;
  // The rising edge arms the injected faults (Running begins) and puts the arm back as configured
  // (no payload, full amplifiers); the falling edge ends a freeze and an amplifier loss. A
  // payload stays on the arm and a push runs its duration whatever the amplifier does.
  [[nodiscard]] HalStatus set_enable(bool on) noexcept override;
  [[nodiscard]] const char* last_error() const noexcept override { return last_error_; }
  [[nodiscard]] Eigen::Vector2d reference_posture() const noexcept override {
    return plant_.params().q0_rad;
  }
  [[nodiscard]] SimPlant& plant() noexcept { return plant_; }
  [[nodiscard]] bool take_gain_corruption(int& joint) noexcept override;

 private:
  // The loads of the faults due at plant_k_, for the period from plant_k_ to plant_k_ + 1.
  void apply_loads() noexcept;

  SimPlant plant_;
  Eigen::Vector2d held_u_ = Eigen::Vector2d::Zero();
  std::uint64_t plant_k_ = 0;
  bool started_ = false;
  // Fault injection: armed at the enable's rising edge, at period enable_k_.
  bool armed_ = false;
  std::uint64_t enable_k_ = 0;
  bool scheduled_ = false;  // enable_k_ set once: the pushes' windows count from it
  std::array<bool, kMaxSimFaults> fired_{};
  std::array<bool, 2> frozen_{};
  std::array<std::int64_t, 2> frozen_counts_{};
  Eigen::Vector2d frozen_q_ = Eigen::Vector2d::Zero();
  const char* last_error_ = "";
};

}  // namespace armctl
