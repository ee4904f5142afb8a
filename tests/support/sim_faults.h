// config/sim.yaml with plant.faults, for the fault-injection tests of the sim backend, the loop
// and the configuration.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "config/config.h"
#include "support/test_support.h"

namespace armctl::test {

// config/sim.yaml with `faults: []` replaced by `faults` and, optionally, the controller and
// the encoder resolution changed; a test fails if it does not validate.
inline std::shared_ptr<const Config> fi_config(const std::string& faults,
                                               const std::string& controller = "synthetic-velocity",
                                               int counts_per_rev = 2000) {
  std::string text = file_text(source_path("config/sim.yaml"));
  const auto replace = [&text](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  };
  replace("  faults: []", "  faults: " + faults);
  replace("  type: synthetic-velocity", "  type: " + controller);
  replace("  counts_per_rev: 2000", "  counts_per_rev: " + std::to_string(counts_per_rev));
  const ConfigResult r = parse_config(text, "sim.yaml");
  EXPECT_TRUE(r.config) << joined(r.errors);
  return r.config;
}

}  // namespace armctl::test
