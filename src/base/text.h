// Splitting and trimming text, for the readers of lists, CSV rows and YAML lines.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace armctl {

// The blanks a line's edges may carry: spaces, tabs and a CRLF file's '\r'.
inline constexpr std::string_view kBlanks = " \t\r";

// s without the leading (trim_front), trailing (trim_back) or both runs of characters in blanks.
[[nodiscard]] std::string_view trim_front(std::string_view s, std::string_view blanks = kBlanks);
[[nodiscard]] std::string_view trim_back(std::string_view s, std::string_view blanks = kBlanks);
[[nodiscard]] std::string_view trim(std::string_view s, std::string_view blanks = kBlanks);

// The pieces of s between the separators: n separators give n + 1 pieces ("" gives one empty
// piece, "a," gives "a" and ""). The views point into s. The out form reuses out's storage.
void split(std::string_view s, char sep, std::vector<std::string_view>& out);
[[nodiscard]] std::vector<std::string> split(std::string_view s, char sep);

}  // namespace armctl
