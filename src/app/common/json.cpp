#include "app/common/json.h"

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
