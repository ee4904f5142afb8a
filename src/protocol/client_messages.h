// The clients' half of the control protocol (protocol.h): the request line a client writes and
// the reader of the daemon's one-line reply. parse_request reads every line ClientRequest writes
// as the same request.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "base/json.h"
#include "protocol/protocol.h"

namespace armctl {

// A request as a client states it, member by member; line() writes it. Absent members are left
// out of the line.
class ClientRequest {
 public:
  explicit ClientRequest(RequestCommand command) : command_(command) {}
  // reload: the file to apply (absolute: the daemon reads it).
  ClientRequest& file(std::string path);
  // reload: a gain may step by more than limits.max_gain_step_factor while the arm is driven.
  ClientRequest& force(bool force);
  // start: a file whose trajectory: section to run; "": the configuration file's own again.
  ClientRequest& trajectory(std::string path);
  ClientRequest& columns(std::vector<std::string> names);  // subscribe: telemetry columns
  ClientRequest& rate_hz(double hz);                       // subscribe [Hz]

  // One JSON object, without its newline: "cmd" first, then file, force (only when true),
  // trajectory, columns and rate_hz as far as given ({"cmd":"status"}).
  [[nodiscard]] std::string line() const;

 private:
  RequestCommand command_;
  std::optional<std::string> file_, trajectory_;
  bool force_ = false;
  std::optional<std::vector<std::string>> columns_;
  std::optional<double> rate_hz_;
};

// The line of a request with no members: ClientRequest(command).line().
[[nodiscard]] std::string request_line(RequestCommand command);

// The implicit moves are nlohmann's noexcept ones, whose invariant check clang-tidy cannot see
// through.
// NOLINTNEXTLINE(bugprone-exception-escape)
struct ControlReply {
  bool ok = false;
  // !ok: the reply's "error" text, or the whole line when it has none.
  std::string error;
  Json body;  // the reply object, its members in the daemon's order
};

// The daemon's reply line read: nullopt with why = "unreadable reply: LINE" for anything but a
// JSON object with a boolean "ok".
[[nodiscard]] std::optional<ControlReply> read_reply(std::string_view line, std::string& why);

}  // namespace armctl
