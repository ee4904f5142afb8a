// A small JSON text builder for the CLI's and the daemon's output (no dependency beyond the
// standard library). Not for the loop thread: it allocates.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

namespace armctl {

[[nodiscard]] std::string json_escape(std::string_view s);

struct TimingSummary;
// {min, mean, p50, p99, p999, max, samples} [us], as status, summaries and reports print them.
[[nodiscard]] std::string timing_json(const TimingSummary& s);

class JsonObject {
 public:
  JsonObject& add(std::string_view key, double v) {
    char buf[40];
    if (std::isfinite(v)) {
      std::snprintf(buf, sizeof buf, "%.9g", v);
    } else {
      std::snprintf(buf, sizeof buf, "null");
    }
    return raw(key, buf);
  }
  JsonObject& add(std::string_view key, long long v) { return raw(key, std::to_string(v)); }
  JsonObject& add(std::string_view key, unsigned long long v) {
    return raw(key, std::to_string(v));
  }
  JsonObject& add(std::string_view key, int v) { return add(key, static_cast<long long>(v)); }
  JsonObject& add(std::string_view key, unsigned v) {
    return add(key, static_cast<unsigned long long>(v));
  }
  JsonObject& add(std::string_view key, bool v) { return raw(key, v ? "true" : "false"); }
  JsonObject& add(std::string_view key, std::string_view v) {
    return raw(key, "\"" + json_escape(v) + "\"");
  }
  JsonObject& add(std::string_view key, const char* v) { return add(key, std::string_view(v)); }
  JsonObject& add(std::string_view key, const JsonObject& o) { return raw(key, o.str()); }
  JsonObject& add_pair(std::string_view key, double a, double b);
  // Inserts already-formatted JSON text.
  JsonObject& raw(std::string_view key, std::string_view json);
  [[nodiscard]] std::string str() const { return "{" + body_ + "}"; }

 private:
  std::string body_;
};

}  // namespace armctl
