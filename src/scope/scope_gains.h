// The scope's "apply" of edited gains, the documented workflow `armctl tune --merge-into FILE
// --out NEW.yaml; armctl reload NEW.yaml` done for the page: the gains merged into the text of
// the configuration file in force (comments kept), written as a new file beside it; the reload
// is the caller's.
#pragma once

#include <cstdint>
#include <ctime>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "base/json.h"
#include "scope/errors.h"
#include "tuning/gains_yaml.h"

namespace armctl::scope {

// The page's gains, {"Kp": [a, b], ...}, as merge entries for the controller in force
// (`controller` as status names it: synthetic-velocity | inverse-dynamics). Every member must
// be a gain of that controller with two finite numbers. Throws GainsError naming the member.
[[nodiscard]] std::vector<GainEntry> gains_from_json(const Json& gains,
                                                     const std::string& controller);

// "DIR/STEM.gains-YYYYMMDD-HHMMSS.yaml" for config_file (STEM: its name without .yaml/.yml and
// without an earlier .gains-... suffix, so that applies in a row do not pile suffixes), at
// `now` (UTC).
[[nodiscard]] std::string gains_file_name(const std::string& config_file, const std::string& dir,
                                          std::time_t now);

// config_file's text with the gains merged (merge_gains: comments kept, the result validated),
// written to a new file in dir (gains_file_name; "-2", "-3", ... if taken; never overwrites).
// Returns its path. Throws GainsError: config_file not absolute (the daemon's relative name
// would be read against this process's directory) or unreadable, the merge refused (the
// validator's errors, naming key, line and column), or dir not writable.
[[nodiscard]] std::string write_merged_config(const std::string& config_file,
                                              const std::vector<GainEntry>& gains,
                                              const std::string& dir, std::time_t now);

// An apply whose reload reply was lost (why: the timeout or the broken connection): the
// daemon answers a client's requests in order and one at a time, so a status asked for after
// the reload was sent is answered after the reload is done and settles what it did. status:
// that status (null: none came). The reply for the page (ok when the status shows `written`
// in force), and whether the file stays (it does unless the daemon shows it did not take it).
struct ApplyOutcome {
  Json reply;
  bool keep_file = true;
};
[[nodiscard]] ApplyOutcome outcome_without_reply(const std::string& written, const std::string& why,
                                                 const Json* status);

// A request's body as a JSON object; nullopt and why if it is not one, or if any object in it
// has a key twice (which one counts would be the parser's choice, not the sender's).
[[nodiscard]] std::optional<Json> request_object(const std::string& body, std::string& why);

// A sequence number (since=): decimal digits only, in range; false for "-1", "+1", " 1", "".
[[nodiscard]] bool parse_sequence(std::string_view text, std::uint64_t& out);

// The directory of a path ("." for a bare name).
[[nodiscard]] std::string directory_of(const std::string& path);

}  // namespace armctl::scope
