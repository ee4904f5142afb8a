// `armctl scope`'s web server (scope_front.h's accept side, cpp-httplib's routing): the page and
// its files, the frames and the status as JSON for the page to poll, and the controls (start, stop,
// release, clear-fault, apply gains), each POST guarded by the token and the Origin, every request
// by the Host.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "scope/scope_frames.h"
#include "scope/scope_front.h"
#include "scope/scope_link.h"
#include "scope/scope_security.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace armctl::scope {

class HttpRouter;  // cpp-httplib's routing, run on requests the Front has read (scope_server.cpp)

struct ServerOptions {
  ListenAddress listen;
  std::string token;
  std::string page_dir;      // index.html, scope.js, scope.css
  std::string dygraphs_dir;  // dygraph.min.js, dygraph.min.css (Debian's libjs-dygraphs)
  std::optional<std::string> gains_dir;  // where applied gains go (default: the config's dir)
  FrontLimits limits;                    // the connections' caps and deadlines
};

// At most this many bytes in a request body (a gains edit is a few hundred).
inline constexpr std::size_t kMaxRequestBody = std::size_t{64} * 1024;
// How long a reload's reply (validation, then the loop's taking it) or the status after it is
// waited for [ms]: the daemon bounds the reload itself; a loaded machine can take seconds.
inline constexpr int kReloadReplyMs = 30000;

class ScopeServer {
 public:
  // Reads the page's files (throws ScopeError naming a missing one).
  ScopeServer(ServerOptions options, DaemonLink& link, FrameBuffer& frames);
  ~ScopeServer();
  ScopeServer(const ScopeServer&) = delete;
  ScopeServer& operator=(const ScopeServer&) = delete;

  // Binds the listen address; returns the port (the one chosen when 0 was asked). Throws
  // ScopeError if it cannot.
  int bind();
  // Serves until stop() (from another thread or a signal's thread).
  void serve();
  void stop();
  // The page's address, with ?token= (the Jupyter way: the URL is the key).
  [[nodiscard]] std::string url(bool with_token) const;

 private:
  struct Asset {
    std::string body, mime;
  };
  void load_assets();
  void add_routes();
  void frames(const httplib::Request& req, httplib::Response& res) const;
  void status(const httplib::Request& req, httplib::Response& res) const;
  void command(const httplib::Request& req, httplib::Response& res) const;
  void apply_gains(const httplib::Request& req, httplib::Response& res) const;
  // A status asked for after a reload whose reply was lost (null if none came).
  [[nodiscard]] std::shared_ptr<const Json> status_after_reload() const;
  [[nodiscard]] bool refused(const httplib::Request& req, httplib::Response& res) const;

  ServerOptions options_;
  DaemonLink& link_;
  FrameBuffer& frames_;
  std::vector<std::string> allowed_hosts_;
  std::map<std::string, Asset> assets_;  // by URL path
  std::unique_ptr<HttpRouter> router_;
  std::unique_ptr<Front> front_;
};

}  // namespace armctl::scope
