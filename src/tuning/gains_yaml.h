// Gains as YAML: the fragment `armctl tune` writes, reading one back, and merging gains into a
// configuration's text with its comments and layout kept. Errors are TuneError.
#pragma once

#include <string>
#include <vector>

#include "config/config.h"

namespace armctl {

// `controller:\n  synthetic_velocity:\n    Kp: [..]\n ...` (all gains of that controller).
[[nodiscard]] std::string gains_fragment(ControllerKind kind, const ControllerConfig& c,
                                         const std::string& comment);

// The gains of a fragment (controller.synthetic_velocity.* and/or controller.inverse_dynamics.*).
struct GainEntry {
  std::string section;  // synthetic_velocity | inverse_dynamics
  std::string key;      // Kp, Ki, A, Ko, Kv
  Vec2 value = Vec2::Zero();
};
// Throws TuneError if the text is not such a fragment.
[[nodiscard]] std::vector<GainEntry> parse_fragment(const std::string& text,
                                                    const std::string& name);
// The configuration text with those gains replaced (comments and layout kept); the result is
// checked with parse_config() and must carry exactly those gains. Throws TuneError otherwise.
[[nodiscard]] std::string merge_gains(const std::string& config_text,
                                      const std::vector<GainEntry>& gains, const std::string& name);

}  // namespace armctl
