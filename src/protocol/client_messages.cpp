#include "protocol/client_messages.h"

#include <utility>

namespace armctl {

ClientRequest& ClientRequest::file(std::string path) {
  file_ = std::move(path);
  return *this;
}

ClientRequest& ClientRequest::force(bool force) {
  force_ = force;
  return *this;
}

ClientRequest& ClientRequest::trajectory(std::string path) {
  trajectory_ = std::move(path);
  return *this;
}

ClientRequest& ClientRequest::columns(std::vector<std::string> names) {
  columns_ = std::move(names);
  return *this;
}

ClientRequest& ClientRequest::rate_hz(double hz) {
  rate_hz_ = hz;
  return *this;
}

std::string ClientRequest::line() const {
  Json line{{"cmd", to_string(command_)}};
  if (file_) line["file"] = *file_;
  if (force_) line["force"] = true;
  if (trajectory_) line["trajectory"] = *trajectory_;
  if (columns_) line["columns"] = *columns_;
  if (rate_hz_) line["rate_hz"] = *rate_hz_;
  return json_text(line);
}

std::string request_line(RequestCommand command) { return ClientRequest(command).line(); }

std::optional<ControlReply> read_reply(std::string_view line, std::string& why) {
  Json body = Json::parse(line, nullptr, /*allow_exceptions=*/false);
  const bool is_object = !body.is_discarded() && body.is_object();
  const auto ok = is_object ? body.find("ok") : body.end();
  if (!is_object || ok == body.end() || !ok->is_boolean()) {
    why = "unreadable reply: " + std::string(line);
    return std::nullopt;
  }
  ControlReply reply;
  reply.ok = ok->get<bool>();
  if (!reply.ok) {
    const auto error = body.find("error");
    reply.error =
        error != body.end() && error->is_string() ? error->get<std::string>() : std::string(line);
  }
  reply.body = std::move(body);
  return reply;
}

}  // namespace armctl
