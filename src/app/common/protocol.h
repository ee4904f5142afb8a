// The control socket's protocol: one JSON object per line each way.
//   request:  {"cmd": "status" | "start" | "stop" | "clear-fault" | "reload" [, "file": PATH]}
//   response: {"ok": true, ...} or {"ok": false, "error": "what was wrong"}
// Requests longer than kMaxRequestBytes, or not UTF-8 (JSON text is; the error reply quotes the
// request), are refused; so is a file name with a NUL in it.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace armctl {

inline constexpr std::size_t kMaxRequestBytes = 4096;

struct Request {
  std::string cmd;
  std::string file;  // reload only; empty: the daemon's own config file
};

// nullopt with `error` set for anything but a well-formed known request.
[[nodiscard]] std::optional<Request> parse_request(std::string_view line, std::string& error);
[[nodiscard]] std::string error_response(std::string_view message);

}  // namespace armctl
