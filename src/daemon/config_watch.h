// run.reload_on_change: the config file's directory watched by inotify (not the file: editors
// save by writing a new file and renaming it over the old one), and a reload due once the
// file has been quiet for 200 ms (an editor may write in several steps).
#pragma once

#include <chrono>
#include <string>

#include "base/unique_fd.h"

namespace armctl {

class ConfigWatch {
 public:
  using Clock = std::chrono::steady_clock;

  // Watches path's directory for path; false (a warning logged) if it cannot.
  bool watch(const std::string& path);
  void stop() { fd_.reset(); }
  // The descriptor to poll for POLLIN; -1 when not watching (poll ignores it).
  [[nodiscard]] int fd() const noexcept { return fd_.get(); }
  // After poll() found fd() readable: a write of the file makes a reload due 200 ms from now.
  void on_readable(Clock::time_point now);
  // true once per quiet period, when a reload noted by on_readable() is due.
  [[nodiscard]] bool take_due(Clock::time_point now);

 private:
  UniqueFd fd_;
  std::string name_;  // the file's name in its directory
  Clock::time_point due_{};
  bool pending_ = false;
};

}  // namespace armctl
