#include "base/numbers.h"

#include <array>

namespace armctl {

std::string shortest_text(double v) {
  std::array<char, 32> buf{};  // the longest shortest form, -2.2250738585072014e-308, is 24
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

}  // namespace armctl
