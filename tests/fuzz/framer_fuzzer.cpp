// libFuzzer entry point for the control socket's line framer: the body and its contract are
// fuzz_framer() in fuzz_targets.h, shared with the unit suite. Built and run by scripts/fuzz.
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armctl::fuzz::trap_on_violation(armctl::fuzz::fuzz_framer(data, size));
  return 0;
}
