#include "base/text.h"

namespace armctl {

std::string_view trim_front(std::string_view s, std::string_view blanks) {
  const std::size_t a = s.find_first_not_of(blanks);
  return a == std::string_view::npos ? std::string_view() : s.substr(a);
}

std::string_view trim_back(std::string_view s, std::string_view blanks) {
  const std::size_t b = s.find_last_not_of(blanks);
  return b == std::string_view::npos ? std::string_view() : s.substr(0, b + 1);
}

std::string_view trim(std::string_view s, std::string_view blanks) {
  return trim_back(trim_front(s, blanks), blanks);
}

void split(std::string_view s, char sep, std::vector<std::string_view>& out) {
  out.clear();
  while (true) {
    const std::size_t p = s.find(sep);
    out.push_back(s.substr(0, p));
    if (p == std::string_view::npos) return;
    s.remove_prefix(p + 1);
  }
}

std::vector<std::string> split(std::string_view s, char sep) {
  std::vector<std::string_view> views;
  split(s, sep, views);
  return {views.begin(), views.end()};
}

}  // namespace armctl
