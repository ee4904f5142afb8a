// The Comedi backend's arithmetic, free of I/O: counter unwrapping, D/A coding per board
// profile, the joint angle of a count. Pure and noexcept, so the real-time half can use it and
// unit tests can pin every number.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "hal/comedi/comedi_device.h"
#include "hal/comedi_config.h"

namespace armctl::comedi {

// The stock s626 driver (drivers/comedi/drivers/s626.c).
inline constexpr Sample kS626CounterMaxdata = 0xffffff;  // 24-bit counter latch
inline constexpr Sample kS626AoMaxdata = 0x3fff;         // 14-bit D/A codes
// s626_ao_insn_write subtracts 0x1fff and s626_set_dac clamps the magnitude to 0x1fff: code c
// gives (c - 0x1fff) * 10 V / 0x1fff, so 0 V is exactly 0x1fff and +-10 V are 0x3ffe and 0.
// comedi_from_phys(0.0) gives 0x2000, one step (+1.22 mV) high.
inline constexpr Sample kS626ZeroCode = 0x1fff;
inline constexpr Sample kS626HalfScale = 0x1fff;
// The counter value loaded at set-up. The driver's INSN_CONFIG takes data[0] as the preload
// but the core checks data[0] as a configuration ID: only 0 passes cleanly. INSN_WRITE then
// loads the same value into the counter.
inline constexpr Sample kS626Preload = 0;

using Board = ComediBoard;  // hal.comedi.board, parsed once by the config reader

// Turns a free-running modulo-(maxdata + 1) counter into a 64-bit total: each new reading is
// taken as the nearest step from the previous one, so a wrap (0xffffff -> 0 going up, 0 ->
// 0xffffff going down) is a step of one count, never a jump. Valid while the counter moves
// less than half its modulus between two reads (2^23 counts on the s626: ~4000 revolutions per
// millisecond at 2000 counts/rev).
class CountUnwrapper {
 public:
  explicit CountUnwrapper(Sample maxdata = kS626CounterMaxdata) noexcept
      : modulus_(static_cast<std::uint64_t>(maxdata) + 1u) {}
  // The counter read `raw` when the total was `total`.
  void reset(Sample raw, std::int64_t total = 0) noexcept {
    last_ = raw % modulus_;
    total_ = total;
  }
  std::int64_t update(Sample raw) noexcept {
    const std::uint64_t r = raw % modulus_;
    const std::uint64_t up = (r + modulus_ - last_) % modulus_;  // steps forward, 0..modulus-1
    last_ = r;
    // Forward steps beyond half the modulus are a shorter way backwards.
    const auto delta = static_cast<std::int64_t>(up);
    total_ += up * 2u >= modulus_ ? delta - static_cast<std::int64_t>(modulus_) : delta;
    return total_;
  }
  [[nodiscard]] std::int64_t total() const noexcept { return total_; }
  [[nodiscard]] std::uint64_t modulus() const noexcept { return modulus_; }

 private:
  std::uint64_t modulus_;
  std::uint64_t last_ = 0;
  std::int64_t total_ = 0;
};

// The joint angle [rad] of an unwrapped count: q = q0 + sign * 2 pi * counts / counts_per_rev.
struct EncoderScale {
  double q0_rad = 0.0;  // joint angle at the preload count [rad]
  double sign = 1.0;    // +1 or -1: counter direction relative to the joint's positive sense
  int counts_per_rev = 2000;
  [[nodiscard]] double angle(std::int64_t counts) const noexcept {
    return q0_rad + sign * (2.0 * M_PI / counts_per_rev) * static_cast<double>(counts);
  }
};

// comedilib's comedi_from_phys: the nearest code of a linear map of [min, max] onto
// [0, maxdata], clamped.
[[nodiscard]] Sample linear_from_phys(double v, const RangeInfo& r, Sample maxdata) noexcept;
// comedilib's comedi_to_phys without the NaN at the end codes.
[[nodiscard]] double linear_to_phys(Sample code, const RangeInfo& r, Sample maxdata) noexcept;

// Volts to D/A codes for one channel under a board profile, after sign and the channel's
// voltage limit.
class DacCodec {
 public:
  DacCodec() = default;
  DacCodec(Board board, const RangeInfo& range, Sample maxdata, double sign,
           double limit_V) noexcept;
  // The code for command u [V]: sign applied, clamped to +-limit_V, then coded. Non-finite u
  // gives the zero code (the caller reports it).
  [[nodiscard]] Sample encode(double u_V) const noexcept;
  // The output voltage a code gives [V] (before sign), as the board produces it.
  [[nodiscard]] double decode(Sample code) const noexcept;
  [[nodiscard]] Sample zero_code() const noexcept { return zero_code_; }
  [[nodiscard]] double limit_V() const noexcept { return limit_V_; }

 private:
  Board board_ = Board::kS626;
  RangeInfo range_{-10.0, 10.0, RangeUnit::kVolt};
  Sample maxdata_ = kS626AoMaxdata;
  double sign_ = 1.0;
  double limit_V_ = 10.0;
  Sample zero_code_ = kS626ZeroCode;
};

// The one line shown when the device cannot be opened, with the likely causes.
[[nodiscard]] std::string open_error_message(const std::string& path, const std::string& reason,
                                             Board board);

}  // namespace armctl::comedi
