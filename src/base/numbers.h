// Numbers as text, one rule for every reader and writer of the project's files: the shortest text
// that reads back as the same double, and one strict parse of a whole decimal number (no locale,
// no hex, no blanks, no partial matches) with one rule for signs: a single optional leading '+'
// or '-' (so "+-5", "--5" and "-+5" are not numbers).
#pragma once

#include <charconv>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>

namespace armctl {

// Shortest text that reads back as the same double (std::to_chars), so that a value written and
// read again is exactly the one written.
[[nodiscard]] std::string shortest_text(double v);

// What the strict parse made of a text.
enum class NumberText : std::uint8_t {
  kOk,          // a finite number (for an integer type: one that fits)
  kNotNumber,   // empty, a second sign, a blank, trailing text, hex, ...
  kOutOfRange,  // a number, but too large (or, for a floating type, too small) for the type
  kNotFinite,   // inf, infinity or nan (floating types only); the value is set
};

// The whole of text as one number of type T.
template <typename T>
requires std::integral<T> || std::floating_point<T>
[[nodiscard]] NumberText read_number(std::string_view text, T& v) {
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
    if (!text.empty() && (text.front() == '+' || text.front() == '-')) {
      return NumberText::kNotNumber;
    }
  }
  const char* end = text.data() + text.size();
  T parsed{};
  const auto [ptr, ec] = std::from_chars(text.data(), end, parsed);
  if (text.empty() || ptr != end || ec == std::errc::invalid_argument) {
    return NumberText::kNotNumber;
  }
  if (ec == std::errc::result_out_of_range) return NumberText::kOutOfRange;
  v = parsed;
  if constexpr (std::floating_point<T>) {
    if (!std::isfinite(parsed)) return NumberText::kNotFinite;
  }
  return NumberText::kOk;
}

// True if text is a finite number of type T (read_number's kOk); v is then that number.
template <typename T>
[[nodiscard]] bool parse_number(std::string_view text, T& v) {
  T parsed{};
  if (read_number(text, parsed) != NumberText::kOk) return false;
  v = parsed;
  return true;
}

}  // namespace armctl
