// The simulated arm (SimPlant, (43)-(48)) on the far side of a Comedi device, for closing the
// loop through a real kernel driver without hardware (armctl-plant-emulator). Made for the
// comedi_test driver, whose AI channel k reads back the code last written to AO channel k:
//   - the daemon writes its commands to the D/As of hal.comedi.dacs (AO 0/1);
//   - the emulator reads those codes back (AO readback), turns them into volts as the board
//     would, applies them to the plant for each elapsed period, and writes the plant's encoder
//     counts, offset and wrapped modulo maxdata + 1, to AO channel k of each encoder's AI
//     channel k (AO 2/3), where the daemon reads them as its "encoders".
// It paces itself on CLOCK_MONOTONIC at the loop period and steps the plant once per elapsed
// period (several after a late wake-up), so the plant keeps wall-clock time like the real arm.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "hal/comedi/comedi_device.h"
#include "hal/comedi/comedi_hal.h"
#include "hal/comedi_config.h"
#include "hal/sim/sim_plant.h"

namespace armctl::comedi {

struct PlantEmulatorOptions {
  std::optional<unsigned> encoder_subdevice;  // the AO subdevice of the encoder codes
                                              // (default: the D/As')
  std::optional<std::string> base_codes;      // "A,B": the encoders' codes at count 0
};

class PlantEmulator {
 public:
  // Plans the device as the daemon sees it (a generic board without enable line). Throws
  // HalError if hal.comedi does not fit the device, std::invalid_argument with the flag's
  // message if the base codes are not two codes within 0..maxdata.
  PlantEmulator(const ComediConfig& comedi, const SimPlantParams& plant, double period_s,
                std::unique_ptr<ComediDevice> device, const PlantEmulatorOptions& options);
  // The instruction lists point into the emulator's own codes: it stays where it was built.
  PlantEmulator(const PlantEmulator&) = delete;
  PlantEmulator& operator=(const PlantEmulator&) = delete;

  // Writes the plant's encoder codes; false on an I/O error.
  bool encode_counts();
  // One wake-up at `target` periods since the start: reads the D/A codes back and steps the
  // plant up to that period (at most max_catch_up periods at once: beyond that the plant's time
  // lags, so that a stalled VM shows the daemon a slower arm rather than a jump), then writes
  // the encoder codes. False if the D/A codes could not be read (nothing stepped).
  bool catch_up_to(std::int64_t target, std::int64_t max_catch_up);
  // Steps the plant in wall-clock time until stop_requested() or duration_s (0: no end).
  void run(double duration_s, std::int64_t max_catch_up,
           const std::function<bool()>& stop_requested);
  void print_start(const std::string& device) const;
  void print_end() const;

  [[nodiscard]] const char* error_text() const { return device_->error_text(); }
  [[nodiscard]] const SimPlant& plant() const { return plant_; }
  [[nodiscard]] std::int64_t io_errors() const { return io_errors_; }
  [[nodiscard]] std::int64_t stepped() const { return stepped_; }
  [[nodiscard]] std::int64_t late_steps() const { return late_steps_; }
  [[nodiscard]] std::int64_t dropped() const { return dropped_; }
  [[nodiscard]] const std::array<std::int64_t, 2>& counts() const { return counts_; }
  [[nodiscard]] const std::array<long, 2>& wraps_up() const { return wraps_up_; }
  [[nodiscard]] const std::array<long, 2>& wraps_down() const { return wraps_down_; }

 private:
  void build_insns();
  // The command the amplifier sees: the board's output voltage through the wiring's sign [V].
  [[nodiscard]] Eigen::Vector2d command() const;

  ComediConfig comedi_;
  double period_s_;
  std::unique_ptr<ComediDevice> device_;
  ChannelPlan plan_;
  SimPlant plant_;
  unsigned enc_subdev_ = 0;
  std::array<Sample, 2> base_{65530, 3};  // near the wrap: both directions get crossed
  std::uint64_t modulus_ = 0;
  std::array<Sample, 2> u_codes_{}, enc_codes_{};
  std::array<Insn, 2> read_u_{}, write_enc_{};
  std::array<std::int64_t, 2> counts_{0, 0};
  std::array<long, 2> wraps_up_{0, 0}, wraps_down_{0, 0};
  std::array<std::int64_t, 2> last_raw_{0, 0};
  std::int64_t plant_k_ = 0;  // periods the plant has been stepped through (or dropped)
  std::int64_t late_steps_ = 0, dropped_ = 0, stepped_ = 0, io_errors_ = 0;
  double max_abs_u_ = 0.0;
};

}  // namespace armctl::comedi
