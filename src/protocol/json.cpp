#include "protocol/json.h"

#include "runtime/histogram.h"

namespace armctl {

std::string json_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string timing_json(const TimingSummary& s) {
  return JsonObject()
      .add("min", s.min_us)
      .add("mean", s.mean_us)
      .add("p50", s.p50_us)
      .add("p99", s.p99_us)
      .add("p999", s.p999_us)
      .add("max", s.max_us)
      .add("samples", static_cast<unsigned long long>(s.samples))
      .str();
}

JsonObject& JsonObject::raw(std::string_view key, std::string_view json) {
  if (!body_.empty()) body_ += ",";
  body_ += "\"";
  body_ += json_escape(key);
  body_ += "\":";
  body_ += json;
  return *this;
}

JsonObject& JsonObject::add_pair(std::string_view key, double a, double b) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "[%.9g,%.9g]", a, b);
  return raw(key, buf);
}

}  // namespace armctl
