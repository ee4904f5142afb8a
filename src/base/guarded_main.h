// A program's main() around its body: CLI11 reports bad usage through cli::run; what is left (a
// failed allocation while the flags are defined) ends here, as "PROGRAM: what" on stderr and
// exit status 2, instead of in std::terminate.
#pragma once

#include <cstdio>
#include <exception>

namespace armctl {

template <typename Body>
int guarded_main(const char* program, Body&& body) noexcept {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
  } catch (...) {
    std::fprintf(stderr, "%s: unknown error\n", program);
  }
  return 2;
}

}  // namespace armctl
