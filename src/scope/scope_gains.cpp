#include "scope/scope_gains.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>
#include <set>

#include "config/config.h"
#include "config/input_file.h"
#include "tuning/errors.h"
#include "tuning/gain_space.h"

namespace armctl::scope {

namespace {

// The stem of a configuration file's name, without the suffix an earlier apply added.
std::string config_stem(const std::string& config_file) {
  std::string name = config_file.substr(config_file.rfind('/') + 1);
  for (const char* ext : {".yaml", ".yml"}) {
    const std::string e = ext;
    if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) {
      name.resize(name.size() - e.size());
      break;
    }
  }
  if (const auto earlier = name.find(".gains-"); earlier != std::string::npos && earlier > 0) {
    name.resize(earlier);
  }
  return name;
}

// Creates path with text; false with errno set if it exists or cannot be written.
bool create_new_file(const std::string& path, const std::string& text) {
  // 0644 less the umask: the daemon, another user, reads it only if this user's files allow.
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  const bool written = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  const int error = errno;
  if (close(fd) != 0 || !written) {
    unlink(path.c_str());
    errno = error;
    return false;
  }
  return true;
}

}  // namespace

std::vector<GainEntry> gains_from_json(const Json& gains, const std::string& controller) {
  ControllerKind kind{};
  if (!parse_controller_kind(controller.c_str(), kind)) {
    throw GainsError("unknown controller '" + controller + "' in the daemon's status");
  }
  if (!gains.is_object() || gains.empty()) {
    throw GainsError("expected the gains as an object {\"Kp\": [a, b], ...}");
  }
  const std::vector<std::string> keys = gain_keys(kind);
  std::vector<GainEntry> out;
  for (const auto& [key, value] : gains.items()) {
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      std::string why = "'" + key;
      why += "' is not a gain of the " + controller + " controller";
      throw GainsError(why);
    }
    if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number()) {
      throw GainsError(key + ": expected two numbers, one per joint");
    }
    const Vec2 v(value[0].get<double>(), value[1].get<double>());
    if (!std::isfinite(v(0)) || !std::isfinite(v(1))) {
      throw GainsError(key + ": expected two finite numbers");
    }
    out.push_back(GainEntry{gain_section_name(kind), key, v});
  }
  return out;
}

std::string gains_file_name(const std::string& config_file, const std::string& dir,
                            std::time_t now) {
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &utc);
  return dir + "/" + config_stem(config_file) + ".gains-" + stamp + ".yaml";
}

ApplyOutcome outcome_without_reply(const std::string& written, const std::string& why,
                                   const Json* status) {
  if (status == nullptr || !status->is_object()) {
    return {Json{{"ok", false},
                 {"error", "no reply from the daemon (" + why +
                               ") and no status after it: whether it applied " + written +
                               " is not known; armctl status tells"}},
            true};
  }
  const std::string in_force = status->value("config_file", "");
  if (in_force == written) {
    const std::string hash = status->value("config_hash", "");
    return {Json{{"ok", true},
                 {"message", "applied config " + hash + " (the daemon's reply was lost: " + why +
                                 "; its status shows this file in force)"},
                 {"config_hash", hash},
                 {"config_version", status->value("config_version", Json())}},
            true};
  }
  return {Json{{"ok", false},
               {"error", "not applied: the daemon's reply was lost (" + why +
                             ") and its status shows " + in_force + " in force"}},
          false};
}

std::optional<Json> request_object(const std::string& body, std::string& why) {
  // The keys seen in each object being read, innermost last.
  std::vector<std::set<std::string>> open;
  std::string repeated;
  const Json::parser_callback_t watch = [&](int, Json::parse_event_t event, Json& parsed) {
    if (event == Json::parse_event_t::object_start) open.emplace_back();
    if (event == Json::parse_event_t::object_end && !open.empty()) open.pop_back();
    if (event == Json::parse_event_t::key && !open.empty()) {
      std::string key = parsed.get<std::string>();
      if (!open.back().insert(key).second && repeated.empty()) repeated = std::move(key);
    }
    return true;
  };
  Json parsed = Json::parse(body, watch, false);
  if (parsed.is_discarded() || !parsed.is_object()) {
    why = "expected a JSON object";
    return std::nullopt;
  }
  if (!repeated.empty()) {
    why = "the key '" + repeated + "' is given twice in one object";
    return std::nullopt;
  }
  return parsed;
}

bool parse_sequence(std::string_view text, std::uint64_t& out) {
  if (text.empty() || !std::all_of(text.begin(), text.end(),
                                   [](unsigned char c) { return std::isdigit(c) != 0; })) {
    return false;
  }
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
  return error == std::errc() && end == text.data() + text.size();
}

std::string directory_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string write_merged_config(const std::string& config_file, const std::vector<GainEntry>& gains,
                                const std::string& dir, std::time_t now) {
  // A relative name means the daemon's working directory, which is not this one: the file
  // read here would be another than the one in force.
  if (config_file.empty() || config_file.front() != '/') {
    throw GainsError("the daemon's config_file '" + config_file +
                     "' is not an absolute path: which file it is cannot be told from here "
                     "(an armctld older than this armctl?); nothing was written");
  }
  std::string error;
  const std::optional<std::string> text =
      read_input_file(config_file, kMaxConfigBytes, "config file", error);
  if (!text) throw GainsError(error);
  const std::string base = gains_file_name(config_file, dir, now);
  std::string merged;
  try {
    // Named for the file it becomes: the validator's errors name that file's lines.
    merged = merge_gains(*text, gains, base);
  } catch (const TuneError& e) {
    // merge_gains speaks for `armctl tune`; the flag it names means nothing on the page.
    std::string why = e.what();
    constexpr std::string_view kTunePrefix = "--merge-into: ";
    if (why.rfind(kTunePrefix, 0) == 0) why.erase(0, kTunePrefix.size());
    throw GainsError(why);
  }
  for (int attempt = 1; attempt < 100; ++attempt) {
    std::string path =
        attempt == 1 ? base
                     : base.substr(0, base.size() - 5) + "-" + std::to_string(attempt) + ".yaml";
    if (create_new_file(path, merged)) return path;
    if (errno != EEXIST) {
      throw GainsError("cannot write the new configuration in " + dir + ": " +
                       std::strerror(errno) + " (armctl scope --gains-dir DIR names another)");
    }
  }
  throw GainsError("cannot write the new configuration in " + dir + ": 99 files of this second");
}

}  // namespace armctl::scope
