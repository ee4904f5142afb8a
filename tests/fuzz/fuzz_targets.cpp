#include "fuzz/fuzz_targets.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "analysis/run_metrics.h"
#include "analysis/telemetry_read.h"
#include "base/json.h"
#include "config/config.h"
#include "fuzz/request_oracle.h"
#include "identification/theta_fragment.h"
#include "protocol/protocol.h"
#include "runtime/telemetry_columns.h"

// The unit suite builds this file beside its own (a unity build): helpers in the anonymous
// namespace carry an fz_ prefix so that they cannot collide with a test file's.
namespace armctl::fuzz {

bool fz_is_utf8(std::string_view s) { return oracle::is_utf8(s); }

namespace {

// The daemon writes error_response(message) + "\n" to the client, which reads one line and
// parses it as JSON: it must be exactly {"ok":false,"error":"..."} on one line, valid UTF-8,
// and carry the message unchanged.
std::string fz_check_error_response(const std::string& message) {
  const std::string r = error_response(message);
  const std::string_view head = R"({"ok":false,"error":")";
  if (r.rfind(head, 0) != 0) return "error_response does not start with " + std::string(head);
  if (r.find('\n') != std::string::npos) return "error_response is not one line: " + r;
  if (!fz_is_utf8(r)) return "error_response is not valid UTF-8 JSON: " + r;
  // Read back by the oracle's strict reader: exactly the two members, ok false and the text.
  std::string decoded, error;
  int members = 0;
  bool ok_false = false;
  const bool read = oracle::JsonObjectReader(r).read(
      [&](const std::string& key, const RequestValue& value) {
        ++members;
        if (key == "ok") ok_false = value.kind == RequestValue::Kind::kBool && !value.flag;
        if (key == "error" && value.kind == RequestValue::Kind::kString) decoded = value.text;
        return true;
      },
      error);
  if (!read) return "error_response: bad JSON (" + error + "): " + r;
  if (members != 2 || !ok_false) return "error_response: not {\"ok\":false,\"error\":...}: " + r;
  if (decoded != message) return "error_response does not carry the message back: " + r;
  return "";
}

bool fz_known_command(const std::string& cmd) {
  for (const char* c :
       {"status", "start", "stop", "release", "clear-fault", "reload", "subscribe"}) {
    if (cmd == c) return true;
  }
  return false;
}

// Lines as std::getline sees them: a last line without '\n' still counts.
std::size_t fz_count_lines(const std::string& text) {
  const auto n = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  return n + (!text.empty() && text.back() != '\n' ? 1 : 0);
}

}  // namespace

// "fuzz.csv: ..." (the file as a whole) or "fuzz.csv:N: ..." with a line N that exists and is
// not the header (rows are the only thing judged line by line).
std::string fz_check_telemetry_error(const std::string& what, const std::string& text) {
  const std::string_view file = "fuzz.csv:";
  if (what.rfind(file, 0) != 0) return "telemetry error does not name the file: " + what;
  if (what.size() > file.size() && what[file.size()] == ' ') return "";
  std::size_t pos = file.size();
  std::size_t line = 0;
  bool digits = false;
  while (pos < what.size() && what[pos] >= '0' && what[pos] <= '9') {
    line = line * 10 + static_cast<std::size_t>(what[pos++] - '0');
    digits = true;
    if (line > text.size() + 1) break;
  }
  if (!digits || pos + 1 >= what.size() || what[pos] != ':' || what[pos + 1] != ' ') {
    return "telemetry error is neither 'file: ...' nor 'file:line: ...': " + what;
  }
  if (line < 2 || line > fz_count_lines(text)) {
    return "telemetry error names line " + std::to_string(line) + " of " +
           std::to_string(fz_count_lines(text)) + ": " + what;
  }
  return "";
}

namespace {

// The same text as an identified-theta fragment (`armctl identify merge` reads one a user may
// have edited) and as the configuration a theta is merged into: IdentifyError or a result, and
// a merge's result is a configuration carrying exactly the merged theta.
std::string fuzz_theta_text(const std::string& text) {
  try {
    const IdentifiedTheta id = parse_theta_fragment(text, "fuzz.yaml");
    for (std::size_t k = 0; k < id.theta.size(); ++k) {
      if (!(std::isfinite(id.theta[k]) && id.theta[k] > 0.0)) {
        return "parse_theta_fragment took theta_" + std::to_string(k + 1) + " not positive";
      }
    }
  } catch (const IdentifyError& e) {
    if (std::string(e.what()).find("fuzz.yaml") == std::string::npos) {
      return std::string("a fragment error does not name the file: ") + e.what();
    }
  } catch (const std::exception& e) {
    return std::string("parse_theta_fragment threw other than IdentifyError: ") + e.what();
  }
  try {
    const std::string merged = merge_theta(text, kPaperTheta, false, "fuzz.yaml");
    const ConfigResult m = parse_config(merged, "merged.yaml");
    if (!m.config) return "merge_theta returned a configuration that does not load";
    if (m.config->model.theta != kPaperTheta) return "merge_theta returned another theta";
  } catch (const IdentifyError&) {
  } catch (const std::exception& e) {
    return std::string("merge_theta threw other than IdentifyError: ") + e.what();
  }
  return "";
}

}  // namespace

std::string fuzz_config(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ConfigResult r;
  try {
    r = parse_config(text, "fuzz.yaml");
  } catch (const std::exception& e) {
    // A bad file must come back as errors: the daemon's reload would otherwise end it.
    return std::string("parse_config threw: ") + e.what();
  }
  if ((r.config == nullptr) == r.errors.empty()) {
    return r.config ? "parse_config returned a config and errors"
                    : "parse_config returned neither a config nor an error";
  }
  for (const std::string& e : r.errors) {
    if (e.rfind("fuzz.yaml:", 0) != 0) return "config error does not name the file: " + e;
  }
  return fuzz_theta_text(text);
}

std::string fuzz_request(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  std::string error;
  std::optional<Request> req;
  try {
    req = parse_request(line, error);
  } catch (const std::exception& e) {
    // The daemon calls it without a try: an exception would end the supervisor.
    return std::string("parse_request threw: ") + e.what();
  }
  // The oracle: the hand-written strict reader the daemon used before nlohmann. Both must take
  // exactly the same lines, read the same request from them, and refuse a well-formed line
  // with the same words (malformed JSON is worded by each reader its own way).
  std::string oracle_error;
  const std::optional<Request> want = oracle::parse_request(line, oracle_error);
  if (req.has_value() != want.has_value()) {
    return req ? "parse_request accepted what the oracle refuses: " + oracle_error
               : "parse_request refused what the oracle accepts: " + error;
  }
  const std::string_view malformed = "malformed JSON";
  if (!req && error != oracle_error && error.rfind(malformed, 0) != 0 &&
      oracle_error.rfind(malformed, 0) != 0) {
    return "parse_request says '" + error + "' where the oracle says '" + oracle_error + "'";
  }
  if (req && *req != *want) return "parse_request and the oracle read different requests";
  if (!req) {
    if (error.empty()) return "parse_request refused the request without an error";
    return fz_check_error_response(error);
  }
  if (!error.empty()) return "parse_request accepted the request and set an error: " + error;
  if (size > kMaxRequestBytes) return "accepted a request longer than kMaxRequestBytes";
  const std::string cmd = to_string(req->command);
  if (!fz_known_command(cmd)) return "accepted an unknown command '" + cmd + "'";
  if (!req->file.empty() && req->command != RequestCommand::kReload) {
    return "accepted a file for " + cmd;
  }
  if (req->file.find('\0') != std::string::npos) return "accepted a file name with a NUL";
  if (req->trajectory && req->command != RequestCommand::kStart) {
    return "accepted a trajectory for " + cmd;
  }
  if (req->command != RequestCommand::kSubscribe &&
      (!req->columns.empty() || req->rate_hz != kDefaultStreamRateHz)) {
    return "accepted stream fields for " + cmd;
  }
  if (!(req->rate_hz > 0.0) || !std::isfinite(req->rate_hz))
    return "accepted a rate that is no rate";
  for (std::size_t i = 0; i < req->columns.size(); ++i) {
    if (req->columns[i] >= kTelemetryColumnCount) return "accepted a column out of the table";
    for (std::size_t j = 0; j < i; ++j) {
      if (req->columns[j] == req->columns[i]) return "accepted a column twice";
    }
  }
  if (req->trajectory && req->trajectory->find('\0') != std::string::npos) {
    return "accepted a trajectory file name with a NUL";
  }
  // The client encodes a request with nlohmann (client_cmd.cpp): that text must mean the same
  // request to the daemon, or a file name would be reloaded as another one.
  Json o{{"cmd", cmd}};
  if (!req->file.empty()) o["file"] = req->file;
  if (req->trajectory) o["trajectory"] = *req->trajectory;
  if (req->command == RequestCommand::kSubscribe) {
    Json names = Json::array();
    for (const std::size_t c : req->columns) names.push_back(kTelemetryColumns[c].name);
    if (!names.empty()) o["columns"] = names;
    o["rate_hz"] = req->rate_hz;
  }
  const std::string encoded = json_text(o);
  if (encoded.size() <= kMaxRequestBytes) {
    std::string error2;
    const std::optional<Request> again = parse_request(encoded, error2);
    if (!again) return "the client's encoding " + encoded + " of an accepted request: " + error2;
    if (*again != *req) return "the client's encoding " + encoded + " parses to another request";
  }
  return "";
}

std::string fuzz_framer(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return "";
  const std::size_t limit = 1 + data[0] % 32;
  std::uint32_t chunk_seed = data[1];
  const std::string_view stream(reinterpret_cast<const char*>(data + 2), size - 2);

  // The reference: split the whole stream at once.
  std::vector<RequestFramer::Item> want;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t nl = stream.find('\n', begin);
    const std::size_t len = (nl == std::string_view::npos ? stream.size() : nl) - begin;
    if (len > limit) {
      want.push_back({true, {}});
    } else if (nl != std::string_view::npos) {
      want.push_back({false, std::string(stream.substr(begin, len))});
    }
    if (nl == std::string_view::npos) break;
    begin = nl + 1;
  }

  RequestFramer framer(limit);
  std::vector<RequestFramer::Item> got;
  for (std::size_t at = 0; at < stream.size();) {
    chunk_seed = chunk_seed * 1103515245u + 12345u;  // chunks of 1..16 bytes, as recv() may cut
    const std::size_t n = std::min<std::size_t>(1 + (chunk_seed >> 16) % 16, stream.size() - at);
    framer.feed(stream.substr(at, n), got);
    at += n;
    if (framer.pending_bytes() > limit) {
      return "the framer holds " + std::to_string(framer.pending_bytes()) + " bytes, limit " +
             std::to_string(limit);
    }
  }
  if (got.size() != want.size()) {
    return std::to_string(got.size()) + " items, a plain split gives " +
           std::to_string(want.size());
  }
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (got[i].oversize != want[i].oversize || got[i].line != want[i].line) {
      return "item " + std::to_string(i) + " differs from a plain split: '" + got[i].line +
             "' against '" + want[i].line + "'";
    }
  }
  return "";
}

std::string fuzz_telemetry(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  Telemetry t;
  try {
    t = parse_telemetry_csv(in, "fuzz.csv");
  } catch (const std::runtime_error& e) {
    return fz_check_telemetry_error(e.what(), text);
  } catch (const std::exception& e) {
    // armctl report turns runtime_error into a usage error; anything else escapes to main.
    return std::string("parse_telemetry_csv threw other than runtime_error: ") + e.what();
  }
  if (t.path != "fuzz.csv") return "telemetry path is '" + t.path + "'";
  const std::size_t lines = fz_count_lines(text);
  if (t.rows.size() + 1 > std::max<std::size_t>(lines, 1)) {
    return std::to_string(t.rows.size()) + " rows from " + std::to_string(lines) + " lines";
  }
  for (const TickRecord& r : t.rows) {
    if (std::string_view(to_string(r.state)) == "unknown") return "a row with an unknown state";
    if (std::string_view(to_string(r.fault)) == "unknown") {
      return "a row with an unknown fault code " + std::to_string(static_cast<int>(r.fault));
    }
  }
  RunMetricsOptions opt;
  opt.timing_columns = t.has_timing;
  const RunMetrics m = compute_run_metrics(t.rows, opt);
  if (m.rows != t.rows.size()) return "metrics count another number of rows";
  if (m.running_rows > m.rows || m.contour_samples > m.running_rows) {
    return "metrics: more Running or contour samples than rows";
  }
  // With no rows compute_run_metrics returns before it looks at the timing columns.
  if ((!t.rows.empty() && m.has_timing != t.has_timing) ||
      (t.has_timing && m.latency_us.samples != t.rows.size())) {
    return "metrics: timing samples do not match the rows";
  }
  if (m.missing_after_overrun + m.missing_other != m.missing_ticks || m.gaps > m.rows) {
    return "metrics: missing ticks do not add up";
  }
  return "";
}

}  // namespace armctl::fuzz
