// The device seam under the Comedi backend: the few comedilib calls the backend makes, behind an
// abstract interface, so that the backend's logic runs against a fake in unit tests (libfranka's
// lesson) and against libcomedi on the rig (comedi_device.cpp, the only file that includes
// comedilib.h).
//
// Two halves, as in hal/hal.h:
//  - set-up: the queries libcomedi answers from what it cached at open (subdevice types, channel
//    counts, maxdata, ranges); may allocate;
//  - both halves: do_insnlist(), one ioctl(COMEDI_INSNLIST) for a whole list of instructions
//    built once at start on preallocated buffers; noexcept, no allocation.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace armctl::comedi {

// A sample as the kernel carries it (comedilib's lsampl_t).
using Sample = std::uint32_t;

// comedi.h's instruction codes and subdevice types, restated so that this header (and the
// backend's logic) compiles without comedilib; comedi_device.cpp checks them with static_assert.
inline constexpr std::uint32_t kInsnRead = 0x04000000u;    // INSN_READ
inline constexpr std::uint32_t kInsnWrite = 0x08000001u;   // INSN_WRITE
inline constexpr std::uint32_t kInsnBits = 0x0c000002u;    // INSN_BITS
inline constexpr std::uint32_t kInsnConfig = 0x0c000003u;  // INSN_CONFIG
inline constexpr Sample kConfigDioOutput = 1;              // INSN_CONFIG_DIO_OUTPUT

// In the order of comedi.h's COMEDI_SUBD_* from 0 (comedi_device.cpp checks the values).
enum class SubdeviceType : int {
  kUnused,
  kAi,
  kAo,
  kDi,
  kDo,
  kDio,
  kCounter,
  kTimer,
  kMemory,
  kCalib,
  kProc,
  kSerial,
  kPwm
};
// "an analog output (ao)", for messages.
[[nodiscard]] std::string describe(SubdeviceType t);

// One instruction, laid out exactly as comedilib's comedi_insn so that a list of these is
// handed to the kernel as it is (checked in comedi_device.cpp).
struct Insn {
  std::uint32_t insn = 0;  // kInsnRead, kInsnWrite, ...
  std::uint32_t n = 0;     // number of samples in data[]
  Sample* data = nullptr;  // preallocated by the owner of the list
  std::uint32_t subdev = 0;
  std::uint32_t chanspec = 0;  // chanspec(channel, range, aref)
  std::uint32_t unused[3] = {0, 0, 0};
};

// comedi.h's CR_PACK.
[[nodiscard]] constexpr std::uint32_t chanspec(unsigned channel, unsigned range = 0,
                                               unsigned aref = 0) noexcept {
  return ((aref & 0x3u) << 24) | ((range & 0xffu) << 16) | (channel & 0xffffu);
}

enum class RangeUnit : std::uint8_t { kVolt = 0, kMilliamp = 1, kNone = 2 };

struct RangeInfo {
  double min = 0.0;  // physical value at code 0 [unit]
  double max = 0.0;  // physical value at code maxdata [unit]
  RangeUnit unit = RangeUnit::kVolt;
};

class ComediDevice {
 public:
  virtual ~ComediDevice() = default;
  ComediDevice() = default;
  ComediDevice(const ComediDevice&) = delete;
  ComediDevice& operator=(const ComediDevice&) = delete;

  // Set-up half.
  [[nodiscard]] virtual std::string driver_name() const = 0;  // "s626", "comedi_test"
  [[nodiscard]] virtual std::string board_name() const = 0;
  [[nodiscard]] virtual int n_subdevices() const = 0;
  [[nodiscard]] virtual SubdeviceType subdevice_type(unsigned subdev) const = 0;
  [[nodiscard]] virtual int n_channels(unsigned subdev) const = 0;
  [[nodiscard]] virtual Sample maxdata(unsigned subdev, unsigned channel) const = 0;
  [[nodiscard]] virtual int n_ranges(unsigned subdev, unsigned channel) const = 0;
  [[nodiscard]] virtual std::optional<RangeInfo> range(unsigned subdev, unsigned channel,
                                                       unsigned range) const = 0;

  // Both halves. Runs the n instructions in one system call; returns how many ran, or -1 (the
  // instructions before the failing one have run). No allocation, no printing.
  [[nodiscard]] virtual int do_insnlist(Insn* insns, unsigned n) noexcept = 0;
  // Text of the last failure (comedi_strerror(comedi_errno())): a static string.
  [[nodiscard]] virtual const char* error_text() const noexcept = 0;
};

// Opens a Comedi device file through libcomedi (comedi_device.cpp). Returns null and sets
// `error` to the reason (comedi_strerror(comedi_errno()), e.g. "No such file or directory") if
// it cannot be opened.
[[nodiscard]] std::unique_ptr<ComediDevice> open_libcomedi(const std::string& path,
                                                           std::string& error);

}  // namespace armctl::comedi
