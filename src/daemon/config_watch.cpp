#include "daemon/config_watch.h"

#include <spdlog/spdlog.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace armctl {

bool ConfigWatch::watch(const std::string& path) {
  const auto slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  name_ = slash == std::string::npos ? path : path.substr(slash + 1);
  fd_.reset(inotify_init1(IN_NONBLOCK | IN_CLOEXEC));
  if (!fd_.valid() || inotify_add_watch(fd_.get(), dir.c_str(), IN_CLOSE_WRITE | IN_MOVED_TO) < 0) {
    spdlog::warn("run.reload_on_change: cannot watch {}: {}; reload by SIGHUP or armctl reload",
                 dir, std::strerror(errno));
    fd_.reset();
    return false;
  }
  spdlog::info("run.reload_on_change: reloading {} when it is written", path);
  return true;
}

void ConfigWatch::on_readable(Clock::time_point now) {
  alignas(inotify_event) char buf[4096];
  ssize_t n;
  while ((n = read(fd_.get(), buf, sizeof buf)) > 0) {
    for (char* p = buf; p < buf + n;) {
      const auto* ev = reinterpret_cast<const inotify_event*>(p);
      if (ev->len > 0 && name_ == ev->name) {
        pending_ = true;
        due_ = now + std::chrono::milliseconds(200);
      }
      p += sizeof(inotify_event) + ev->len;
    }
  }
}

bool ConfigWatch::take_due(Clock::time_point now) {
  if (!pending_ || now < due_) return false;
  pending_ = false;
  return true;
}

}  // namespace armctl
