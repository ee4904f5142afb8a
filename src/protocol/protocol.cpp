#include "protocol/protocol.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "base/json.h"
#include "base/utf8.h"
#include "runtime/telemetry_columns.h"

namespace armctl {

namespace {

// A value nested deeper than this is refused (the top-level object is level 1), so that no
// request can make a reader recurse without end or a reply quote a huge structure.
constexpr std::size_t kMaxLevels = 34;

// The column (1-based) of the first value more than kMaxLevels deep in text that is valid JSON
// up to that value: the SAX events below carry no position, so it is found again here.
std::size_t column_of_deep_value(std::string_view s) {
  std::vector<char> open;  // '{' or '[' of each container around the byte read
  bool key_next = false;   // a '"' here starts a field name, not a value
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == ':') continue;
    if (c == ',') {
      key_next = !open.empty() && open.back() == '{';
      continue;
    }
    if (c == '}' || c == ']') {
      if (!open.empty()) open.pop_back();
      continue;
    }
    const bool is_key = key_next && c == '"';
    key_next = false;
    if (!is_key && open.size() >= kMaxLevels) return i + 1;
    if (c == '{' || c == '[') {
      open.push_back(c);
      key_next = c == '{';
    } else if (c == '"') {
      for (++i; i < s.size() && s[i] != '"'; ++i) {
        if (s[i] == '\\') ++i;
      }
    } else {
      while (i + 1 < s.size() && std::string_view(" \t\r\n,:]}").find(s[i + 1]) == s.npos) ++i;
    }
  }
  return s.size() + 1;
}

// nlohmann's parse error without its "[json.exception...] parse error at line 1, column N: "
// prefix: what was wrong and what was expected there. Its "last read: '...'" quotes the bytes
// it stopped in, which can end inside a UTF-8 character: any byte that does not begin a whole
// one becomes '?', so that the reply carries the message back unchanged (a fuzz finding).
std::string library_reason(const nlohmann::detail::exception& ex) {
  const std::string_view what = ex.what();
  const std::size_t column = what.find("column ");
  std::size_t from = what.find(": ", column == what.npos ? 0 : column);
  if (column == what.npos) from = what.find("] ");  // e.g. a number too large for a double
  const std::string_view reason = from == what.npos ? what : what.substr(from + 2);
  std::string out;
  out.reserve(reason.size());
  for (std::size_t i = 0; i < reason.size();) {
    const std::size_t n = utf8_length(reason, i);
    if (n == 0) {
      out += '?';
      ++i;
    } else {
      out.append(reason.substr(i, n));
      i += n;
    }
  }
  return out;
}

// Reads one request object (RFC 8259, strictly: nlohmann's SAX parser) and hands each
// top-level member to `member(key, RequestValue)` once its value is complete, so that a
// malformed value is reported before its field name is judged. A string, a number, a boolean or
// an array of strings is passed on; anything else is checked by the parser and passed as kOther.
template <typename Member>
class RequestSax final : public nlohmann::json_sax<nlohmann::json> {
 public:
  RequestSax(std::string_view text, Member& member, std::string& error)
      : text_(text), member_(member), error_(error) {}

  bool null() override { return scalar(); }
  bool boolean(bool value) override {
    if (!room_for_a_value()) return false;
    if (level_ != 1) return not_a_string();
    value_ = {RequestValue::Kind::kBool, {}, 0.0, {}, value};
    return pass();
  }
  bool number_integer(number_integer_t value) override {
    return number(static_cast<double>(value));
  }
  bool number_unsigned(number_unsigned_t value) override {
    return number(static_cast<double>(value));
  }
  bool number_float(number_float_t value, const string_t& /*text*/) override {
    return number(value);
  }
  bool string(string_t& value) override {
    if (!room_for_a_value()) return false;
    if (level_ == 2 && in_array_) {
      value_.strings.push_back(std::move(value));
      return true;
    }
    if (level_ != 1) return true;
    value_ = {RequestValue::Kind::kString, std::move(value), 0.0, {}};
    return pass();
  }
  bool binary(binary_t& /*value*/) override { return scalar(); }  // never from JSON text
  bool key(string_t& value) override {
    if (level_ == 1) key_ = std::move(value);
    return true;
  }
  bool start_object(std::size_t /*elements*/) override { return open(false); }
  bool start_array(std::size_t /*elements*/) override { return open(true); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t position, const std::string& /*last_token*/,
                   const nlohmann::detail::exception& ex) override {
    error_ = "malformed JSON at column " + std::to_string(position) + ": " + library_reason(ex);
    return false;
  }

 private:
  bool room_for_a_value() {
    if (level_ < kMaxLevels) return true;
    error_ = "malformed JSON at column " + std::to_string(column_of_deep_value(text_)) +
             ": nested too deeply";
    return false;
  }
  // A value that is no string inside a member's array makes the member kOther.
  bool not_a_string() {
    if (level_ == 2) in_array_ = false;
    return true;
  }
  bool scalar() {
    if (!room_for_a_value()) return false;
    if (level_ != 1) return not_a_string();
    value_ = {};
    return pass();
  }
  bool number(double v) {
    if (!room_for_a_value()) return false;
    if (level_ != 1) return not_a_string();
    value_ = {RequestValue::Kind::kNumber, {}, v, {}};
    return pass();
  }
  bool open(bool array) {
    if (level_ > 0 && !room_for_a_value()) return false;
    if (level_ == 1) {
      value_ = {};
      in_array_ = array;
    } else if (level_ == 2) {
      in_array_ = false;
    }
    ++level_;
    return true;
  }
  bool close() {
    --level_;
    if (level_ != 1) return true;
    // A member's object or array ended.
    if (in_array_) value_.kind = RequestValue::Kind::kStringArray;
    in_array_ = false;
    return pass();
  }
  bool pass() { return member_(key_, std::move(value_)); }

  std::string_view text_;
  Member& member_;
  std::string& error_;
  std::size_t level_ = 0;  // containers open around the event
  std::string key_;        // the top-level member being read
  RequestValue value_;     // its value, as far as read
  bool in_array_ = false;  // the member is an array holding only strings so far
};

constexpr RequestCommand kRequestCommands[] = {
    RequestCommand::kStatus,    RequestCommand::kStart,      RequestCommand::kStop,
    RequestCommand::kRelease,   RequestCommand::kClearFault, RequestCommand::kReload,
    RequestCommand::kSubscribe,
};

std::string known_commands() {
  std::string out;
  for (const RequestCommand c : kRequestCommands)
    out += (out.empty() ? "" : ", ") + std::string(to_string(c));
  return out;
}

// The request's fields, a bit each (RequestBuilder::seen_).
constexpr const char* kFields[] = {"cmd", "file", "trajectory", "columns", "rate_hz", "force"};

std::string known_fields() {
  std::string out;
  for (const char* f : kFields) out += (out.empty() ? "" : ", ") + std::string(f);
  return out;
}

// "" or why the column names cannot be a subscription's.
std::string read_columns(const std::vector<std::string>& names, std::vector<std::size_t>& out) {
  if (names.empty()) return "field 'columns' is empty (leave it out for every column)";
  for (const std::string& name : names) {
    std::size_t found = kTelemetryColumnCount;
    for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) {
      if (kTelemetryColumns[i].name == name) found = i;
    }
    if (found == kTelemetryColumnCount) {
      return "field 'columns': no telemetry column '" + name + "' (README, \"Telemetry columns\")";
    }
    if (std::find(out.begin(), out.end(), found) != out.end()) {
      return "field 'columns' names '" + name + "' twice";
    }
    out.push_back(found);
  }
  return "";
}

}  // namespace

const char* to_string(RequestCommand c) noexcept {
  switch (c) {
    case RequestCommand::kStatus:
      return "status";
    case RequestCommand::kStart:
      return "start";
    case RequestCommand::kStop:
      return "stop";
    case RequestCommand::kRelease:
      return "release";
    case RequestCommand::kClearFault:
      return "clear-fault";
    case RequestCommand::kReload:
      return "reload";
    case RequestCommand::kSubscribe:
      return "subscribe";
  }
  return "?";
}

bool RequestBuilder::take(const std::string& key, RequestValue value, std::string& error) {
  std::size_t field = std::size(kFields);
  for (std::size_t i = 0; i < std::size(kFields); ++i) {
    if (key == kFields[i]) field = i;
  }
  if (field == std::size(kFields)) {
    error = "unknown field '" + key + "' (known: " + known_fields() + ")";
    return false;
  }
  const bool is_columns = key == "columns", is_rate = key == "rate_hz", is_force = key == "force";
  const RequestValue::Kind want = is_columns ? RequestValue::Kind::kStringArray
                                  : is_rate  ? RequestValue::Kind::kNumber
                                  : is_force ? RequestValue::Kind::kBool
                                             : RequestValue::Kind::kString;
  if (value.kind != want) {
    error = "field '" + key + "' must be " +
            (is_columns ? "an array of column names"
             : is_rate  ? "a number"
             : is_force ? "true or false"
                        : "a string");
    return false;
  }
  if (seen_ & (1u << field)) {
    error = "field '" + key + "' given twice";
    return false;
  }
  seen_ |= 1u << field;
  if (key == "cmd") {
    cmd_ = std::move(value.text);
  } else if (key == "file") {
    req_.file = std::move(value.text);
  } else if (key == "trajectory") {
    req_.trajectory = std::move(value.text);
  } else if (is_columns) {
    error = read_columns(value.strings, req_.columns);
    return error.empty();
  } else if (is_force) {
    req_.force = value.flag;
  } else {
    req_.rate_hz = value.number;
  }
  return true;
}

std::optional<Request> RequestBuilder::finish(std::string& error) {
  if (!(seen_ & 1u)) {
    error = "missing field 'cmd'";
    return std::nullopt;
  }
  bool known = false;
  for (const RequestCommand c : kRequestCommands) {
    if (cmd_ == to_string(c)) {
      req_.command = c;
      known = true;
    }
  }
  if (!known) {
    error = "unknown command '" + cmd_ + "' (known: " + known_commands() + ")";
    return std::nullopt;
  }
  if (req_.file.find('\0') != std::string::npos) {
    error = "field 'file' holds a NUL character";  // "\u0000": no path can
    return std::nullopt;
  }
  if (!req_.file.empty() && req_.command != RequestCommand::kReload) {
    error = "field 'file' is only for reload";
    return std::nullopt;
  }
  if ((seen_ & (1u << 5)) && req_.command != RequestCommand::kReload) {
    error = "field 'force' is only for reload";
    return std::nullopt;
  }
  if (req_.trajectory) {
    if (req_.command != RequestCommand::kStart) {
      error = "field 'trajectory' is only for start";
      return std::nullopt;
    }
    if (req_.trajectory->find('\0') != std::string::npos) {
      error = "field 'trajectory' holds a NUL character";
      return std::nullopt;
    }
  }
  const bool stream_fields = (seen_ & (3u << 3)) != 0;
  if (stream_fields && req_.command != RequestCommand::kSubscribe) {
    error = std::string("field '") + ((seen_ & (1u << 3)) ? "columns" : "rate_hz") +
            "' is only for subscribe";
    return std::nullopt;
  }
  if (!(req_.rate_hz > 0.0) || !std::isfinite(req_.rate_hz)) {
    error = "field 'rate_hz' must be a positive number of Hz";
    return std::nullopt;
  }
  return std::move(req_);
}

std::optional<std::string> request_text_refusal(std::string_view line) {
  if (line.size() > kMaxRequestBytes) return "request longer than 4096 bytes";
  const std::size_t first = line.find_first_not_of(" \t\r");
  if (first == std::string_view::npos || line[first] != '{') {
    return "expected a JSON object like {\"cmd\":\"status\"}";
  }
  for (const char c : line) {
    if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\r') {
      return "control characters in request";
    }
  }
  if (!is_utf8(line)) return "request is not valid UTF-8";
  return std::nullopt;
}

std::optional<Request> parse_request(std::string_view line, std::string& error) {
  if (auto refusal = request_text_refusal(line)) {
    error = std::move(*refusal);
    return std::nullopt;
  }
  RequestBuilder builder;
  auto member = [&](const std::string& key, RequestValue value) {
    return builder.take(key, std::move(value), error);
  };
  RequestSax<decltype(member)> sax(line, member, error);
  if (!nlohmann::json::sax_parse(line, &sax)) return std::nullopt;
  return builder.finish(error);
}

std::string error_response(std::string_view message) {
  return json_text(Json{{"ok", false}, {"error", std::string(message)}});
}

void RequestFramer::feed(std::string_view bytes, std::vector<Item>& out) {
  while (!bytes.empty()) {
    const std::size_t nl = bytes.find('\n');
    const std::string_view piece = bytes.substr(0, nl);
    if (!discarding_) {
      if (partial_.size() + piece.size() > max_line_bytes_) {
        out.push_back({true, {}});
        partial_.clear();
        discarding_ = true;
      } else {
        partial_.append(piece);
      }
    }
    if (nl == std::string_view::npos) return;
    if (!discarding_) out.push_back({false, std::move(partial_)});
    partial_.clear();
    discarding_ = false;
    bytes.remove_prefix(nl + 1);
  }
}

}  // namespace armctl
