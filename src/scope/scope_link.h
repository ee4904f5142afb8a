// The scope's two connections to the daemon: the telemetry stream (one subscription, frames into
// a FrameBuffer) and the status (polled about once a second, and at once after a state or
// reload event). Each runs on its own thread and reconnects, without end, while the daemon is
// away. snapshot() is safe from any thread.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "base/json.h"
#include "scope/scope_frames.h"

namespace armctl::scope {

struct LinkSnapshot {
  bool stream_connected = false, status_connected = false;
  std::string stream_error, status_error;  // why not connected ("" when connected)
  // The last status reply (null before the first): shared, as every poll of the page copies
  // the snapshot.
  std::shared_ptr<const Json> status;
  // limits.u_max_V of the configuration file in force [V] (empty: not readable), read by the
  // scope itself: the status does not carry it.
  std::vector<double> u_max_V;
};

class DaemonLink {
 public:
  DaemonLink(std::string socket_path, FrameBuffer& frames, std::vector<std::string> columns,
             double rate_hz);
  ~DaemonLink();
  DaemonLink(const DaemonLink&) = delete;
  DaemonLink& operator=(const DaemonLink&) = delete;

  void start();
  void stop();
  [[nodiscard]] LinkSnapshot snapshot() const;
  // Polls the status now (after a command, so that the page sees its effect at once).
  void refresh_status();
  [[nodiscard]] const std::string& socket_path() const { return socket_path_; }

 private:
  void stream_thread();
  void status_thread();
  // One subscription, until the stream ends; returns why it ended.
  std::string run_subscription();
  // A frame into the buffer; a state or reload event (line: as it came) too, and a status poll.
  void handle_stream_event(const Json& event, const std::string& line);
  void poll_status_once();
  // Waits up to seconds, or until stop() (or refresh_status() for the status thread).
  void pause(double seconds, bool wake_on_refresh);

  const std::string socket_path_;
  FrameBuffer& frames_;
  const std::vector<std::string> columns_;
  const double rate_hz_;
  std::vector<std::string> stream_columns_;  // as the daemon confirmed them (stream thread only)

  mutable std::mutex mutex_;  // guards the members below
  std::condition_variable wake_;
  bool stopping_ = false, refresh_ = false;
  LinkSnapshot snapshot_;

  std::thread stream_, status_;
};

}  // namespace armctl::scope
