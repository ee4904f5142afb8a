#include "hal/comedi/comedi_codec.h"

#include <algorithm>
#include <cmath>

namespace armctl::comedi {

std::string describe(SubdeviceType t) {
  switch (t) {
    case SubdeviceType::kUnused:
      return "unused";
    case SubdeviceType::kAi:
      return "an analog input (ai)";
    case SubdeviceType::kAo:
      return "an analog output (ao)";
    case SubdeviceType::kDi:
      return "a digital input (di)";
    case SubdeviceType::kDo:
      return "a digital output (do)";
    case SubdeviceType::kDio:
      return "a digital I/O (dio)";
    case SubdeviceType::kCounter:
      return "a counter";
    case SubdeviceType::kTimer:
      return "a timer";
    case SubdeviceType::kMemory:
      return "a memory";
    case SubdeviceType::kCalib:
      return "a calibration D/A";
    case SubdeviceType::kProc:
      return "a processor";
    case SubdeviceType::kSerial:
      return "a serial port";
    case SubdeviceType::kPwm:
      return "a PWM output";
  }
  return "of unknown type " + std::to_string(static_cast<int>(t));
}

Sample linear_from_phys(double v, const RangeInfo& r, Sample maxdata) noexcept {
  if (maxdata == 0 || !(r.max > r.min)) return 0;
  const double s = (v - r.min) / (r.max - r.min) * static_cast<double>(maxdata);
  if (!(s >= 0.0)) return 0;  // also NaN
  if (s > static_cast<double>(maxdata)) return maxdata;
  return static_cast<Sample>(std::floor(s + 0.5));
}

double linear_to_phys(Sample code, const RangeInfo& r, Sample maxdata) noexcept {
  if (maxdata == 0) return 0.0;
  return r.min + (r.max - r.min) * static_cast<double>(code) / static_cast<double>(maxdata);
}

DacCodec::DacCodec(Board board, const RangeInfo& range, Sample maxdata, double sign,
                   double limit_V) noexcept
    : board_(board), range_(range), maxdata_(maxdata), sign_(sign), limit_V_(limit_V) {
  zero_code_ = board_ == Board::kS626 ? kS626ZeroCode : linear_from_phys(0.0, range_, maxdata_);
}

Sample DacCodec::encode(double u_V) const noexcept {
  if (!std::isfinite(u_V)) return zero_code_;
  const double v = std::clamp(sign_ * u_V, -limit_V_, limit_V_);
  if (board_ == Board::kS626) {
    // Symmetric about 0x1fff: +-range.max maps onto +-0x1fff steps (see kS626ZeroCode).
    const double steps = std::round(v / range_.max * kS626HalfScale);
    const double c = std::clamp(static_cast<double>(kS626ZeroCode) + steps, 0.0,
                                static_cast<double>(kS626ZeroCode + kS626HalfScale));
    return static_cast<Sample>(c);
  }
  return linear_from_phys(v, range_, maxdata_);
}

double DacCodec::decode(Sample code) const noexcept {
  if (board_ == Board::kS626) {
    const double steps =
        std::min(static_cast<double>(code) - kS626ZeroCode, static_cast<double>(kS626HalfScale));
    return steps / kS626HalfScale * range_.max;
  }
  return linear_to_phys(code, range_, maxdata_);
}

std::string open_error_message(const std::string& path, const std::string& reason, Board board) {
  const char* module =
      board == Board::kS626 ? "is the s626 module loaded?" : "is the board's Comedi driver loaded?";
  return "cannot open " + path + ": " + reason + " (" + module + " is this user in group iocard?)";
}

}  // namespace armctl::comedi
