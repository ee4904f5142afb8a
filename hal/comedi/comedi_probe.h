// What armctl-comedi's info and read/write commands need of a device: opening it by path as
// any Comedi board, and its description (subdevices, types, channels, maxdata, ranges).
#pragma once

#include <memory>
#include <string>

#include "hal/comedi/comedi_device.h"

namespace armctl::comedi {

// The device at path through libcomedi; throws HalError with the generic board's message.
[[nodiscard]] std::unique_ptr<ComediDevice> open_any_board(const std::string& path);

// One INSN_WRITE of data (write) or INSN_READ into data on channel chan of subdevice subdev at
// range; false if the device refused it (its error_text() says why).
bool single_insn(ComediDevice& dev, bool write, unsigned subdev, unsigned chan, unsigned range,
                 Sample& data);

// "PATH: driver D, board B, N subdevices\n" and one line a subdevice: its type and, unless
// unused, channel 0's channel count, maxdata and ranges.
[[nodiscard]] std::string describe_device(const ComediDevice& dev, const std::string& path);

}  // namespace armctl::comedi
