#include "scope/scope_server.h"

#include <httplib.h>
// httplib.h brings <resolv.h>, whose macro _res would rewrite Eigen's parameters of that name
// (in the headers below, and in the next files of a unity build).
#undef _res

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "client/control_client.h"
#include "protocol/client_messages.h"
#include "scope/errors.h"
#include "scope/scope_gains.h"

namespace armctl::scope {

namespace {

void reply_json(httplib::Response& res, int http_status, const Json& body) {
  res.status = http_status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(json_text(body), "application/json");
}

Json error_body(const std::string& why) { return Json{{"ok", false}, {"error", why}}; }

std::string read_asset(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw ScopeError("cannot read " + path + " (the scope's page)");
  return text.str();
}

// A request body as a JSON object, or nullopt after answering 400.
std::optional<Json> body_object(const httplib::Request& req, httplib::Response& res) {
  std::string why;
  std::optional<Json> body = request_object(req.body, why);
  if (!body) reply_json(res, 400, error_body(why));
  return body;
}

// The daemon's reply line as JSON (a line that is not is passed on as the error).
Json daemon_reply(const std::string& line) {
  std::string unreadable;
  std::optional<ControlReply> reply = read_reply(line, unreadable);
  return reply ? std::move(reply->body) : error_body(unreadable);
}

// A request the Front has read whole, as cpp-httplib's stream: reads come from it, writes go
// to the reply; no socket is touched.
class MemoryStream final : public httplib::Stream {
 public:
  MemoryStream(const std::string& request, std::string ip, int port)
      : request_(request), ip_(std::move(ip)), port_(port) {}
  bool is_readable() const override { return true; }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, request_.size() - read_);
    std::memcpy(ptr, request_.data() + read_, n);
    read_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    reply_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = ip_;
    port = port_;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip.clear();
    port = 0;
  }
  socket_t socket() const override { return INVALID_SOCKET; }
  std::string take_reply() { return std::move(reply_); }

 private:
  const std::string& request_;
  std::size_t read_ = 0;
  std::string ip_;
  int port_;
  std::string reply_;
};

}  // namespace

// cpp-httplib's server for its routing only: its own sockets and thread pool are never used.
class HttpRouter : public httplib::Server {
 public:
  // One request's whole reply (the connection is closed after it).
  std::string answer(const std::string& request, const std::string& ip, int port) {
    MemoryStream stream(request, ip, port);
    bool closed = true;
    (void)process_request(stream, true, closed, nullptr);
    return stream.take_reply();
  }
};

ScopeServer::ScopeServer(ServerOptions options, DaemonLink& link, FrameBuffer& frames)
    : options_(std::move(options)),
      link_(link),
      frames_(frames),
      router_(std::make_unique<HttpRouter>()) {
  load_assets();
  add_routes();
  options_.limits.max_body_bytes = kMaxRequestBody;
  front_ = std::make_unique<Front>(
      options_.limits, [this](const std::string& request, const std::string& ip, int port) {
        return router_->answer(request, ip, port);
      });
}

ScopeServer::~ScopeServer() = default;

void ScopeServer::load_assets() {
  const std::string& page = options_.page_dir;
  const std::string& dygraphs = options_.dygraphs_dir;
  assets_["/"] = {read_asset(page + "/index.html"), "text/html; charset=utf-8"};
  assets_["/scope.js"] = {read_asset(page + "/scope.js"), "text/javascript; charset=utf-8"};
  assets_["/scope.css"] = {read_asset(page + "/scope.css"), "text/css; charset=utf-8"};
  assets_["/dygraph.min.js"] = {read_asset(dygraphs + "/dygraph.min.js"),
                                "text/javascript; charset=utf-8"};
  assets_["/dygraph.min.css"] = {read_asset(dygraphs + "/dygraph.min.css"),
                                 "text/css; charset=utf-8"};
}

bool ScopeServer::refused(const httplib::Request& req, httplib::Response& res) const {
  RequestFacts facts;
  facts.method = req.method;
  facts.host = req.get_header_value("Host");
  if (req.has_header("Origin")) facts.origin = req.get_header_value("Origin");
  facts.token =
      request_token(req.get_header_value("X-Armctl-Token"), req.get_header_value("Authorization"));
  for (const char* name : {"Host", "Origin", "X-Armctl-Token", "Authorization"}) {
    if (req.get_header_value_count(name) > 1) facts.repeated.emplace_back(name);
  }
  const auto why = request_refusal(facts, allowed_hosts_, options_.token);
  if (!why) return false;
  std::fprintf(stderr, "armctl scope: refused %s %s from %s: %s\n", req.method.c_str(),
               req.path.c_str(), req.remote_addr.c_str(), why->c_str());
  reply_json(res, 403, error_body(*why));
  return true;
}

void ScopeServer::add_routes() {
  httplib::Server& s = *router_;
  s.set_payload_max_length(kMaxRequestBody);
  // The page comes only from here, runs only its own scripts, and is never framed by another
  // site (a framed page's buttons could be clicked for the user); the token in the URL never
  // leaves in a Referer.
  s.set_default_headers({{"Content-Security-Policy",
                          "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' "
                          "data:; frame-ancestors 'none'"},
                         {"X-Frame-Options", "DENY"},
                         {"X-Content-Type-Options", "nosniff"},
                         {"Referrer-Policy", "no-referrer"}});
  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    return refused(req, res) ? httplib::Server::HandlerResponse::Handled
                             : httplib::Server::HandlerResponse::Unhandled;
  });
  for (const auto& [path, asset] : assets_) {
    // A route is a regular expression: the dots of a file name are literal.
    std::string pattern;
    for (const char c : path) pattern += c == '.' ? std::string("\\.") : std::string(1, c);
    s.Get(pattern, [&asset = asset](const httplib::Request&, httplib::Response& res) {
      res.set_content(asset.body, asset.mime.c_str());
    });
  }
  s.Get("/api/frames",
        [this](const httplib::Request& req, httplib::Response& res) { frames(req, res); });
  s.Get("/api/status",
        [this](const httplib::Request& req, httplib::Response& res) { status(req, res); });
  s.Post("/api/command",
         [this](const httplib::Request& req, httplib::Response& res) { command(req, res); });
  s.Post("/api/gains",
         [this](const httplib::Request& req, httplib::Response& res) { apply_gains(req, res); });
}

// The page polls this every 100 ms rather than holding a server-sent-events stream: cpp-httplib
// gives each open connection one thread of its fixed pool for as long as it lasts, so a few
// open tabs would take every thread and leave none for the controls; a poll takes a thread for
// a millisecond and carries ~10 frames, and a page that was away catches up in one answer.
void ScopeServer::frames(const httplib::Request& req, httplib::Response& res) const {
  std::uint64_t since = 0;
  if (req.has_param("since") && !parse_sequence(req.get_param_value("since"), since)) {
    reply_json(res, 400, error_body("since: expected a sequence number (decimal digits)"));
    return;
  }
  // A minute at 100 Hz: a fresh page gets the whole buffer in one answer.
  const FrameSlice slice = frames_.since(since, 6000);
  Json rows = Json::array();
  for (const Frame& f : slice.frames) {
    Json row = Json::array({f.time_s});
    for (const double v : f.values) row.push_back(v);  // NaN is written as null
    rows.push_back(std::move(row));
  }
  Json events = Json::array();
  for (const StreamEvent& e : slice.events) {
    events.push_back(Json{{"seq", e.seq}, {"event", Json::parse(e.json, nullptr, false)}});
  }
  reply_json(res, 200,
             Json{{"session", slice.session},
                  {"last_seq", slice.last_seq},
                  {"columns", slice.columns},
                  {"dropped", slice.dropped},
                  {"connected", link_.snapshot().stream_connected},
                  {"frames", std::move(rows)},
                  {"events", std::move(events)}});
}

void ScopeServer::status(const httplib::Request& req, httplib::Response& res) const {
  const LinkSnapshot link = link_.snapshot();
  const std::string token =
      request_token(req.get_header_value("X-Armctl-Token"), req.get_header_value("Authorization"));
  std::string error = link.stream_error;
  if (!link.status_error.empty()) error = link.status_error;
  reply_json(res, 200,
             Json{{"connected", link.stream_connected && link.status_connected},
                  {"stream_connected", link.stream_connected},
                  {"status_connected", link.status_connected},
                  {"error", error},
                  {"control", token_matches(token, options_.token)},
                  {"socket", link_.socket_path()},
                  {"gains_dir", options_.gains_dir.value_or("")},
                  {"u_max_V", link.u_max_V.empty() ? Json(nullptr) : Json(link.u_max_V)},
                  {"status", link.status ? *link.status : Json(nullptr)}});
}

void ScopeServer::command(const httplib::Request& req, httplib::Response& res) const {
  const std::optional<Json> body = body_object(req, res);
  if (!body) return;
  static const std::map<std::string, RequestCommand> kCommands{
      {"start", RequestCommand::kStart},
      {"stop", RequestCommand::kStop},
      {"release", RequestCommand::kRelease},
      {"clear-fault", RequestCommand::kClearFault}};
  const auto command = kCommands.find(body->value("cmd", ""));
  if (command == kCommands.end()) {
    reply_json(res, 400, error_body("cmd: expected start, stop, release or clear-fault"));
    return;
  }
  try {
    const std::string line = control_request(link_.socket_path(), request_line(command->second));
    link_.refresh_status();
    reply_json(res, 200, daemon_reply(line));
  } catch (const std::exception& e) {
    reply_json(res, 502, error_body(e.what()));
  }
}

void ScopeServer::apply_gains(const httplib::Request& req, httplib::Response& res) const {
  const std::optional<Json> body = body_object(req, res);
  if (!body) return;
  const std::shared_ptr<const Json> status_reply = link_.snapshot().status;
  if (!status_reply) {
    reply_json(res, 503, error_body("no status from the daemon yet (disconnected)"));
    return;
  }
  const Json& status = *status_reply;
  const std::string config_file = status.value("config_file", "");
  std::string written;
  try {
    const auto gains =
        gains_from_json(body->value("gains", Json()), status.value("controller", ""));
    const std::string dir = options_.gains_dir.value_or(directory_of(config_file));
    written = write_merged_config(config_file, gains, dir, std::time(nullptr));
  } catch (const GainsError& e) {
    reply_json(res, 422, error_body(e.what()));
    return;
  }
  Json reply;
  bool keep_file = true;
  try {
    reply = daemon_reply(control_request(
        link_.socket_path(), ClientRequest(RequestCommand::kReload).file(written).line(),
        kReloadReplyMs));
    // A refused file is no configuration of this rig: it goes, and nothing has changed.
    keep_file = reply.value("ok", false);
  } catch (const std::exception& e) {
    // The reply is lost, not the reload, which may well have been applied: never guess.
    ApplyOutcome settled = outcome_without_reply(written, e.what(), status_after_reload().get());
    reply = std::move(settled.reply);
    keep_file = settled.keep_file;
  }
  if (!keep_file) unlink(written.c_str());
  reply["file"] = reply.value("ok", false) ? written : std::string();
  link_.refresh_status();
  reply_json(res, 200, reply);
}

std::shared_ptr<const Json> ScopeServer::status_after_reload() const {
  try {
    std::string unreadable;
    std::optional<ControlReply> reply = read_reply(
        control_request(link_.socket_path(), request_line(RequestCommand::kStatus), kReloadReplyMs),
        unreadable);
    if (reply) return std::make_shared<const Json>(std::move(reply->body));
  } catch (const std::exception&) {
  }
  return nullptr;
}

int ScopeServer::bind() {
  ListenAddress& a = options_.listen;
  const int port = front_->bind(a.host, a.port);
  if (port <= 0) {
    throw ScopeError("cannot listen on " + allowed_hosts(a).front() + ": " + std::strerror(errno) +
                     " (in use, or not an address of this machine)");
  }
  a.port = port;
  allowed_hosts_ = allowed_hosts(a);
  return a.port;
}

void ScopeServer::serve() { front_->serve(); }

void ScopeServer::stop() { front_->stop(); }

std::string ScopeServer::url(bool with_token) const {
  return "http://" + allowed_hosts_.front() + "/" + (with_token ? "?token=" + options_.token : "");
}

}  // namespace armctl::scope
