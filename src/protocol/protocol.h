// The control socket's protocol: one JSON object per line each way.
//   request:  {"cmd": "status" | "start" | "stop" | "release" | "clear-fault" | "reload" |
//              "subscribe" [, "file": PATH] [, "trajectory": PATH] [, "columns": [NAME, ...]]
//              [, "rate_hz": N] [, "force": true]}
//   response: {"ok": true, ...} or {"ok": false, "error": "what was wrong"}
// A subscription turns its connection into a stream of telemetry frames (docs/live-scope.md).
// Requests longer than kMaxRequestBytes, or not UTF-8 (JSON text is; the error reply quotes the
// request), are refused; so is a file name with a NUL in it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace armctl {

inline constexpr std::size_t kMaxRequestBytes = 4096;

enum class RequestCommand : std::uint8_t {
  kStatus,
  kStart,
  kStop,
  kRelease,
  kClearFault,
  kReload,
  kSubscribe,
};
// The command's name in the protocol ("clear-fault").
[[nodiscard]] const char* to_string(RequestCommand c) noexcept;

// A subscription's rate when the request names none [Hz].
inline constexpr double kDefaultStreamRateHz = 100.0;

struct Request {
  RequestCommand command = RequestCommand::kStatus;
  std::string file;  // reload only; empty: the daemon's own config file
  // start only: a file holding a `trajectory:` section to run from now on; "": the config
  // file's own trajectory again; absent: the trajectory in force.
  std::optional<std::string> trajectory;
  // subscribe only: indices into kTelemetryColumns (runtime/telemetry_columns.h), in the
  // request's order, each once; empty: every column.
  std::vector<std::size_t> columns;
  double rate_hz = kDefaultStreamRateHz;  // subscribe only: > 0 (the daemon bounds it)
  // reload only: while the arm is driven, a gain may step by more than
  // limits.max_gain_step_factor (never to an unstable or out-of-range value).
  bool force = false;

  bool operator==(const Request&) const = default;
};

// nullopt with `error` set for anything but a well-formed known request.
[[nodiscard]] std::optional<Request> parse_request(std::string_view line, std::string& error);

// A top-level member's value, as far as the protocol reads it.
struct RequestValue {
  enum class Kind : std::uint8_t { kString, kNumber, kStringArray, kBool, kOther };
  Kind kind = Kind::kOther;
  std::string text;                  // kString
  double number = 0.0;               // kNumber
  std::vector<std::string> strings;  // kStringArray: an array of strings only
  bool flag = false;                 // kBool
};

// What the request's members mean: each one is judged as soon as its value is complete (so a
// reader reports a bad field before a later syntax error), then the whole. Shared by the
// daemon's reader (nlohmann's SAX parser) and the fuzz target's independent JSON reader, so
// that those two differ only in how they read JSON.
class RequestBuilder {
 public:
  // false with error set if this member cannot be part of a request.
  bool take(const std::string& key, RequestValue value, std::string& error);
  // After the last member: the request, or nullopt with error set.
  [[nodiscard]] std::optional<Request> finish(std::string& error);

 private:
  Request req_;
  std::string cmd_;
  unsigned seen_ = 0;  // a bit per known field
};

// The text checks every reader makes before reading JSON (length, a leading '{', control
// characters, UTF-8): nullopt or the refusal.
[[nodiscard]] std::optional<std::string> request_text_refusal(std::string_view line);
[[nodiscard]] std::string error_response(std::string_view message);

// Cuts a client's byte stream into request lines, whatever chunks recv() returns. A line longer
// than max_line_bytes is refused once, as it grows past the limit, and the rest of it, up to its
// '\n', is discarded: its tail never becomes a request of its own. Buffers at most
// max_line_bytes of an unfinished line.
class RequestFramer {
 public:
  struct Item {
    bool oversize = false;  // a line over the limit: refuse it (`line` is empty)
    std::string line;       // without its '\n'
  };
  explicit RequestFramer(std::size_t max_line_bytes = kMaxRequestBytes)
      : max_line_bytes_(max_line_bytes) {}
  // Appends to `out` the items that `bytes` completes, in stream order.
  void feed(std::string_view bytes, std::vector<Item>& out);
  // Bytes of an unfinished line held (0 while discarding an oversize line's tail).
  [[nodiscard]] std::size_t pending_bytes() const noexcept { return partial_.size(); }

 private:
  std::size_t max_line_bytes_;
  std::string partial_;
  bool discarding_ = false;
};

}  // namespace armctl
