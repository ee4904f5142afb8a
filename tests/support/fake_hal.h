// The unit tests' one scriptable HAL. Alone it holds the arm at rest at `q`; given an inner
// backend (a SimHal) it forwards to it. Either way a test can script it to fail the Nth read or
// write, hold the readings still, push the plant with an external torque, let each write cost a
// FakeClock time, and observe what reached the D/A. Nothing here allocates on the loop path.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <functional>

#include "hal/hal.h"
#include "support/fake_clock.h"

namespace armctl::test {

class FakeHal final : public Hal {
 public:
  FakeHal() = default;
  explicit FakeHal(Hal& inner) : inner_(&inner) {}

  const char* name() const noexcept override { return inner_ ? inner_->name() : "fake"; }
  void on_tick(std::uint64_t k) noexcept override {
    tick = k;
    if (inner_ == nullptr) return;
    // A changed push reaches the plant held over this step, as an external torque would.
    if (push_V != latched_push_) (void)inner_->write(held_u_ + push_V);
    latched_push_ = push_V;
    inner_->on_tick(k);
  }
  HalStatus read(HalReading& out) noexcept override {
    ++reads;
    HalStatus s = HalStatus::kOk;
    if (inner_) {
      s = inner_->read(out);
    } else {
      out.q = q;
    }
    if (hold_readings && have_reading_) out.q = last_reading.q;
    last_reading = out;
    have_reading_ = true;
    return reads == fail_read_at ? HalStatus::kReadFailed : s;
  }
  HalStatus write(const Eigen::Vector2d& u) noexcept override {
    ++writes;
    if (on_output) on_output(u);
    charge_clock(writes == slow_write_at ? slow_write_ns : 0);
    held_u_ = u;
    const HalStatus s = inner_ ? inner_->write(u + push_V) : HalStatus::kOk;
    if (s == HalStatus::kOk) record(u);
    return writes == fail_write_at ? HalStatus::kWriteFailed : s;
  }
  HalStatus write_zero() noexcept override {
    ++zero_writes;
    writes_before_last_zero = writes;
    if (on_output) on_output(Eigen::Vector2d::Zero());
    charge_clock(0);
    held_u_.setZero();
    HalStatus s = HalStatus::kOk;
    if (inner_) s = push_V.isZero() ? inner_->write_zero() : inner_->write(push_V);
    if (s == HalStatus::kOk) record(Eigen::Vector2d::Zero());
    return s;
  }
  HalStatus set_enable(bool on) noexcept override {
    enabled = on;
    if (on_enable) on_enable(on);
    return inner_ ? inner_->set_enable(on) : HalStatus::kOk;
  }
  const char* last_error() const noexcept override { return inner_ ? inner_->last_error() : ""; }
  Eigen::Vector2d reference_posture() const noexcept override {
    return inner_ ? inner_->reference_posture() : q;
  }

  // The script.
  Eigen::Vector2d q{M_PI / 4, M_PI / 2};             // alone: every reading [rad]
  int fail_read_at = -1, fail_write_at = -1;         // 1-based; -1: never
  bool hold_readings = false;                        // every reading's q stays at the last one's
  Eigen::Vector2d push_V = Eigen::Vector2d::Zero();  // forwarding: added to the plant's drive [V]
  FakeClock* clock = nullptr;  // charged exec_ns for every write, slow_write_ns more once
  std::int64_t exec_ns = 0;
  int slow_write_at = -1;
  std::int64_t slow_write_ns = 0;
  // Called with every output (0 V for write_zero) and every enable, before it is forwarded.
  std::function<void(const Eigen::Vector2d&)> on_output;
  std::function<void(bool)> on_enable;

  // What it saw.
  int reads = 0, writes = 0, zero_writes = 0;
  int writes_before_last_zero = -1;
  std::uint64_t tick = 0;          // the last on_tick's period
  std::uint64_t written_tick = 0;  // the tick of the last output that reached the D/A
  Eigen::Vector2d last_u = Eigen::Vector2d::Constant(99.0);  // that output [V]
  bool enabled = false;
  HalReading last_reading{};

 private:
  void charge_clock(std::int64_t extra_ns) noexcept {
    if (clock) clock->work(exec_ns + extra_ns);
  }
  void record(const Eigen::Vector2d& u) noexcept {
    last_u = u;
    written_tick = tick;
  }

  Hal* inner_ = nullptr;
  bool have_reading_ = false;
  Eigen::Vector2d held_u_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d latched_push_ = Eigen::Vector2d::Zero();
};

}  // namespace armctl::test
