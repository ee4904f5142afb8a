// The rig's HAL backend: two incremental encoders and two D/A channels (and an optional
// amplifier-enable line) on a Comedi device, normally the Sensoray 626 under the stock s626
// driver.
//
// Board profiles (hal.comedi.board):
//  - s626: encoders on the counter subdevice (24-bit, x1 counting under the stock driver), set
//    up as that driver needs: INSN_CONFIG with n = 1 and data[0] = 0, then INSN_WRITE of the
//    preload 0 (comedilib's generic counter helpers are misread by this driver). D/A codes are
//    symmetric about the exact 0 V code 0x1fff.
//  - generic: any board whose encoder subdevice (a counter or an analog input) already counts
//    or reads; the code read at set-up is taken as the preload count; D/A codes follow
//    comedi_from_phys on the configured range, and 0 V is the code that mapping gives.
// Either way the counts are unwrapped modulo maxdata + 1 into 64-bit totals and
//   q_i = q0_i + sign_i * 2 pi * counts_i / counts_per_rev_i                   [rad]
// with q0_i = hal.comedi.encoders[i].q0_deg (default plant.q0_deg, the paper's q(0)): the arm
// must stand in that posture when the daemon starts. HalReading::counts carries counts_i as the
// counter counts them (before sign), for wiring and counts-per-revolution checks.
//
// Real-time half: read() is one comedi_do_insnlist of two INSN_READs, write() one of two
// INSN_WRITEs, set_enable() one of one INSN_WRITE, all built at set-up on member buffers: no
// allocation, printing or other system calls. A failure returns a HalStatus and keeps the
// Comedi error text for last_error().
//
// 0 V on every way out: set-up writes 0 V before anything else; close() and the destructor
// write 0 V and drop the enable (the s626 has no watchdog and comedi_close leaves the last
// value on the amplifiers).
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "hal/comedi/comedi_codec.h"
#include "hal/comedi/comedi_device.h"
#include "hal/comedi_config.h"
#include "hal/hal.h"

namespace armctl::comedi {

struct EncoderPlan {
  unsigned subdevice = 0;
  unsigned channel = 0;
  SubdeviceType type = SubdeviceType::kCounter;
  Sample maxdata = kS626CounterMaxdata;
  EncoderScale scale;
};

struct DacPlan {
  unsigned subdevice = 0;
  unsigned channel = 0;
  unsigned range = 0;
  RangeInfo range_info;
  Sample maxdata = kS626AoMaxdata;
  DacCodec codec;
};

struct EnablePlan {
  bool present = false;
  unsigned subdevice = 0;
  unsigned channel = 0;
};

// What the configuration asks of the device, checked against what the device reports.
struct ChannelPlan {
  Board board = Board::kS626;
  std::array<EncoderPlan, 2> encoders;
  std::array<DacPlan, 2> dacs;
  EnablePlan enable;
  EnablePlan heartbeat;  // the same kind of line: a digital output
};

// Checks hal.comedi against the device: subdevice types, channel counts, ranges and maxdata
// (the s626 profile's exact ones), distinct channels, voltage limits within the range. Throws
// HalError with one line naming the key, e.g.
//   "hal.comedi.encoders[1]: subdevice 5 has 6 channels, channel 7 requested".
[[nodiscard]] ChannelPlan plan_channels(const ComediConfig& cfg, const ComediDevice& dev);

// kOutputsOnly (armctld --zero-outputs): validate, write 0 V, drive the enable low and touch
// nothing else: the counters keep counting (a running daemon would see a preload as a jump)
// and read() fails.
enum class SetupMode : std::uint8_t { kFull, kOutputsOnly };

class ComediHal final : public Hal {
 public:
  // Set-up: validates (plan_channels), writes 0 V, drives the enable line low, sets up the
  // counters (s626), reads the encoders once. Throws HalError with one clear line.
  ComediHal(const ComediConfig& cfg, std::unique_ptr<ComediDevice> device,
            SetupMode mode = SetupMode::kFull);
  ~ComediHal() override;

  [[nodiscard]] const char* name() const noexcept override { return "comedi"; }
  [[nodiscard]] HalStatus read(HalReading& out) noexcept override;
  [[nodiscard]] HalStatus write(const Eigen::Vector2d& u_V) noexcept override;
  [[nodiscard]] HalStatus write_zero() noexcept override;
  [[nodiscard]] HalStatus set_enable(bool on) noexcept override;
  [[nodiscard]] const char* last_error() const noexcept override { return error_.data(); }
  [[nodiscard]] Eigen::Vector2d reference_posture() const noexcept override;

  // 0 V on both D/As and the enable low (best effort, idempotent). The device stays open.
  void close() noexcept;

  [[nodiscard]] const ChannelPlan& plan() const noexcept { return plan_; }
  // The D/A codes of the last write (for tools and tests).
  [[nodiscard]] const std::array<Sample, 2>& dac_codes() const noexcept { return write_data_; }
  [[nodiscard]] const std::array<Sample, 2>& raw_counts() const noexcept { return read_data_; }
  // The heartbeat line's last level (0 or 1).
  [[nodiscard]] Sample heartbeat_level() const noexcept { return heartbeat_data_; }
  [[nodiscard]] ComediDevice& device() noexcept { return *device_; }

 private:
  void set_error(const char* what, const char* detail) noexcept;
  [[nodiscard]] HalStatus write_codes(const char* what, bool with_heartbeat) noexcept;
  void configure_output_line(const EnablePlan& line, const std::string& key);
  void setup(SetupMode mode);

  std::unique_ptr<ComediDevice> device_;
  ChannelPlan plan_;
  // The instruction lists and the buffers they point at, built once in the constructor.
  std::array<Insn, 2> read_list_{};
  std::array<Sample, 2> read_data_{};
  // The D/As, then the heartbeat line where there is one: write() sends all (one list, the
  // heartbeat toggled), write_zero() only the D/As (the heartbeat holds still).
  std::array<Insn, 3> write_list_{};
  std::array<Sample, 2> write_data_{};
  Sample heartbeat_data_ = 0;
  Insn enable_insn_{};
  Sample enable_data_ = 0;
  std::array<CountUnwrapper, 2> unwrap_;
  std::array<char, 256> error_{};
  bool outputs_only_ = false;
};

// Opens cfg.hal.comedi.device through libcomedi and builds the backend (set-up half; throws
// HalError, e.g. "cannot open /dev/comedi0: No such file or directory (is the s626 module
// loaded? is this user in group iocard?)").
[[nodiscard]] std::unique_ptr<ComediHal> make_comedi_hal(const ComediConfig& cfg,
                                                         SetupMode mode = SetupMode::kFull);

}  // namespace armctl::comedi
