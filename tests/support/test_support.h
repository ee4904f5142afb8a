// Small helpers shared by the unit tests (one definition: the tests build as a unity build).
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "config/config.h"

namespace armctl::test {

inline constexpr double kEps = std::numeric_limits<double>::epsilon();

// A path in the source tree.
inline std::string source_path(const std::string& rel) {
  return std::string(ARMCTL_SOURCE_DIR) + "/" + rel;
}

// A file's whole text; "" if it cannot be read (the assertion on the text then says so).
inline std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The bench twin's configuration as shipped; a test fails if it does not validate.
inline std::shared_ptr<const Config> shipped_sim_config() {
  const ConfigResult r = load_config(source_path("config/sim.yaml"));
  EXPECT_TRUE(r.errors.empty()) << (r.errors.empty() ? "" : r.errors.front());
  return r.config;
}

// Error lists one per line, for failure messages.
inline std::string joined(const std::vector<std::string>& lines) {
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  return all;
}

}  // namespace armctl::test
