#include "commands/scope_cmd.h"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <thread>

#include "client/control_socket.h"
#include "scope/scope_frames.h"
#include "scope/scope_link.h"
#include "scope/scope_security.h"
#include "scope/scope_server.h"

namespace armctl {

namespace {

// The columns the page draws, at 100 frames/s (a line every 10 ms is smooth to the eye and
// 100 times lighter than the loop's rate).
const std::vector<std::string> kScopeColumns{"y1", "y2", "yd1", "yd2", "ec", "etrack", "u1", "u2"};
constexpr double kScopeRateHz = 100.0;
constexpr double kKeptSeconds = 60.0;
constexpr const char* kDebianDygraphsDir = "/usr/share/javascript/dygraphs";

struct ScopeFlags {
  std::optional<std::string> socket, config, listen, token_file, gains_dir, dygraphs_dir, page_dir;
};

bool readable_dir(const std::string& dir, const char* file) {
  return access((dir + "/" + file).c_str(), R_OK) == 0;
}

// The page: --page-dir, else the source tree's (a build run from its tree), else the installed.
std::string page_dir(const ScopeFlags& f) {
  if (f.page_dir) return *f.page_dir;
  if (readable_dir(ARMCTL_SCOPE_SOURCE_PAGE_DIR, "index.html")) return ARMCTL_SCOPE_SOURCE_PAGE_DIR;
  return ARMCTL_SCOPE_INSTALLED_PAGE_DIR;
}

std::string dygraphs_dir(const ScopeFlags& f) {
  if (f.dygraphs_dir) return *f.dygraphs_dir;
  if (const char* env = std::getenv("ARMCTL_DYGRAPHS_DIR")) return env;
  return kDebianDygraphsDir;
}

// --gains-dir as an absolute path (the daemon reads what the reload names) that this user may
// write, refused now rather than at the first apply.
std::optional<std::string> gains_dir(const ScopeFlags& f) {
  if (!f.gains_dir) return std::nullopt;
  char* abs = realpath(f.gains_dir->c_str(), nullptr);
  if (!abs) throw UsageError("--gains-dir: " + *f.gains_dir + ": " + std::strerror(errno));
  std::string dir(abs);
  std::free(abs);
  if (access(dir.c_str(), W_OK) != 0) {
    throw UsageError("--gains-dir: cannot write in " + dir + ": " + std::strerror(errno));
  }
  return dir;
}

// SIGINT and SIGTERM stop the server; they are blocked in every thread (the mask is inherited)
// and taken here, where stopping is safe.
class StopOnSignal {
 public:
  explicit StopOnSignal(scope::ScopeServer& server) {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
    thread_ = std::thread([this, &server] {
      const timespec poll{0, 200'000'000};
      while (!done_.load()) {
        if (sigtimedwait(&signals_, nullptr, &poll) > 0) {
          server.stop();
          return;
        }
      }
    });
  }
  ~StopOnSignal() {
    done_ = true;
    thread_.join();
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  sigset_t signals_{};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

scope::ListenAddress listen_address(const ScopeFlags& f) {
  std::string error;
  const auto listen = scope::parse_listen(f.listen.value_or("127.0.0.1:8080"), error);
  if (!listen) throw UsageError("--listen: " + error);
  if (!scope::is_loopback(listen->host)) {
    std::fprintf(stderr,
                 "armctl scope: warning: listening on %s, not loopback: anyone who can reach it "
                 "sees the arm; control still needs the token, which travels in clear HTTP (an "
                 "SSH tunnel to 127.0.0.1 is safer)\n",
                 listen->host.c_str());
  }
  return *listen;
}

void announce(const scope::ScopeServer& server, const ScopeFlags& f, const std::string& socket) {
  std::printf("armctl scope: the daemon at %s\n", socket.c_str());
  if (f.token_file) {
    std::printf("armctl scope: open %s?token=TOKEN (TOKEN: the contents of %s)\n",
                server.url(false).c_str(), f.token_file->c_str());
  } else {
    std::printf("armctl scope: open %s\n", server.url(true).c_str());
  }
  std::fflush(stdout);
}

int run_scope(const ScopeFlags& f) {
  const scope::ListenAddress listen = listen_address(f);
  const std::string socket = control_socket_path(f.socket, f.config);
  scope::ServerOptions options{listen,          scope::new_token(), page_dir(f),
                               dygraphs_dir(f), gains_dir(f),       scope::FrontLimits{}};
  if (f.token_file) scope::write_token_file(*f.token_file, options.token);
  // A little over the minute at 100 Hz, the time bound being the one that counts.
  scope::FrameBuffer frames(static_cast<std::size_t>(kKeptSeconds * kScopeRateHz * 1.1),
                            kKeptSeconds);
  scope::DaemonLink link(socket, frames, kScopeColumns, kScopeRateHz);
  scope::ScopeServer server(std::move(options), link, frames);
  server.bind();
  announce(server, f, socket);
  signal(SIGPIPE, SIG_IGN);  // a page that goes away mid-answer is an error return, not death
  StopOnSignal stop_on_signal(server);
  link.start();
  server.serve();
  link.stop();
  return 0;
}

}  // namespace

cli::Command add_scope_command(CLI::App& parent) {
  auto f = std::make_shared<ScopeFlags>();
  CLI::App* app = parent.add_subcommand(
      "scope",
      "A live web page of the arm (tip path, errors, voltages, timing, state, gains) with "
      "start/stop and a gains editor; prints its URL with the control token");
  add_socket_flags(*app, f->socket, f->config);
  cli::text(*app, "--listen", f->listen,
            "the page's address (default 127.0.0.1:8080; port 0: any free port; a non-loopback "
            "address is warned about)",
            "HOST:PORT");
  cli::text(*app, "--token-file", f->token_file,
            "write the control token to FILE (mode 0640) instead of printing it in the URL",
            "FILE");
  cli::text(*app, "--gains-dir", f->gains_dir,
            "where applied gains are written as new configuration files (default: the directory "
            "of the daemon's configuration file)",
            "DIR");
  cli::text(*app, "--dygraphs-dir", f->dygraphs_dir,
            "dygraph.min.js and dygraph.min.css (default: $ARMCTL_DYGRAPHS_DIR, else " +
                std::string(kDebianDygraphsDir) + ")",
            "DIR");
  cli::text(*app, "--page-dir", f->page_dir,
            "the page's own files (default: the source tree's share/scope, else the installed "
            "copy)",
            "DIR");
  return {app, [f] { return run_scope(*f); }};
}

}  // namespace armctl
