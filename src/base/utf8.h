// UTF-8 as RFC 3629 defines it: no overlong forms, no surrogates, nothing beyond U+10FFFF.
// JSON text is UTF-8, and a reply echoes parts of its request: a byte that is not UTF-8 would
// make the daemon's reply invalid JSON for the client.
#pragma once

#include <cstddef>
#include <string_view>

namespace armctl {

// The length in bytes of the UTF-8 character at s[i] (i < s.size()), or 0 if the bytes there
// are not one.
[[nodiscard]] std::size_t utf8_length(std::string_view s, std::size_t i);

// Whether all of s is UTF-8.
[[nodiscard]] bool is_utf8(std::string_view s);

}  // namespace armctl
