// libFuzzer target for the configuration loader: any byte string must give either a valid
// Config or a list of errors, never a crash, hang, leak or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <string>

#include "config/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const armctl::ConfigResult r = armctl::parse_config(text, "fuzz.yaml");
  // The contract: exactly one of the two.
  if ((r.config == nullptr) == r.errors.empty()) __builtin_trap();
  for (const std::string& e : r.errors) {
    if (e.rfind("fuzz.yaml:", 0) != 0) __builtin_trap();  // every error names the file
  }
  return 0;
}
