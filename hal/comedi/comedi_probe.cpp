#include "hal/comedi/comedi_probe.h"

#include <algorithm>
#include <cstdarg>
#include <cstdio>

#include "hal/comedi/comedi_codec.h"
#include "hal/hal.h"

namespace armctl::comedi {

namespace {

// printf into out.
[[gnu::format(printf, 2, 3)]] void append_printf(std::string& out, const char* format, ...) {
  char line[512];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(line, sizeof line, format, args);
  va_end(args);
  if (n > 0) out.append(line, std::min(static_cast<std::size_t>(n), sizeof line - 1));
}

}  // namespace

std::unique_ptr<ComediDevice> open_any_board(const std::string& path) {
  std::string reason;
  auto dev = open_libcomedi(path, reason);
  if (!dev) throw HalError(open_error_message(path, reason, Board::kGeneric));
  return dev;
}

bool single_insn(ComediDevice& dev, bool write, unsigned subdev, unsigned chan, unsigned range,
                 Sample& data) {
  Insn insn{write ? kInsnWrite : kInsnRead, 1, &data, subdev, chanspec(chan, range), {}};
  return dev.do_insnlist(&insn, 1) == 1;
}

std::string describe_device(const ComediDevice& dev, const std::string& path) {
  std::string out;
  append_printf(out, "%s: driver %s, board %s, %d subdevices\n", path.c_str(),
                dev.driver_name().c_str(), dev.board_name().c_str(), dev.n_subdevices());
  for (int s = 0; s < dev.n_subdevices(); ++s) {
    const auto u = static_cast<unsigned>(s);
    const auto type = dev.subdevice_type(u);
    append_printf(out, "  %d: %s", s, describe(type).c_str());
    if (type == SubdeviceType::kUnused) {
      out += "\n";
      continue;
    }
    append_printf(out, ", %d channels, maxdata 0x%x, ranges", dev.n_channels(u), dev.maxdata(u, 0));
    for (int r = 0; r < dev.n_ranges(u, 0); ++r) {
      if (const auto ri = dev.range(u, 0, static_cast<unsigned>(r))) {
        append_printf(out, " %d: [%g, %g]%s", r, ri->min, ri->max,
                      ri->unit == RangeUnit::kVolt       ? " V"
                      : ri->unit == RangeUnit::kMilliamp ? " mA"
                                                         : "");
      }
    }
    out += "\n";
  }
  return out;
}

}  // namespace armctl::comedi
