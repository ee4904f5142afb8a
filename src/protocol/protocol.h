// The control socket's protocol: one JSON object per line each way.
//   request:  {"cmd": "status" | "start" | "stop" | "release" | "clear-fault" | "reload" [, "file":
//   PATH]} response: {"ok": true, ...} or {"ok": false, "error": "what was wrong"}
// Requests longer than kMaxRequestBytes, or not UTF-8 (JSON text is; the error reply quotes the
// request), are refused; so is a file name with a NUL in it.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace armctl {

inline constexpr std::size_t kMaxRequestBytes = 4096;

struct Request {
  std::string cmd;
  std::string file;  // reload only; empty: the daemon's own config file
  // start only: a file holding a `trajectory:` section to run from now on; "": the config
  // file's own trajectory again; absent: the trajectory in force.
  std::optional<std::string> trajectory;
};

// nullopt with `error` set for anything but a well-formed known request.
[[nodiscard]] std::optional<Request> parse_request(std::string_view line, std::string& error);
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
