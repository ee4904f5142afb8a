// The scope's memory of the telemetry stream: the last minute of frames and the stream's events
// (state changes, reloads), numbered by one sequence so that a page asks for "what came after
// SEQ" and never misses or repeats one. Thread-safe: the stream thread writes, the HTTP threads
// read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace armctl::scope {

struct Frame {
  std::uint64_t seq = 0;
  double time_s = 0.0;         // the loop's time [s] (tick * period)
  std::vector<double> values;  // one per column, NaN where the daemon sent null
};

struct StreamEvent {
  std::uint64_t seq = 0;
  std::string json;  // the daemon's line as it came (type state or reload)
};

// What came after a sequence number. A new session (the stream reconnected: a restarted
// daemon starts its time again) makes the page drop what it holds.
struct FrameSlice {
  std::uint64_t session = 0;
  std::uint64_t last_seq = 0;  // ask for since=last_seq next
  std::vector<std::string> columns;
  std::vector<Frame> frames;
  std::vector<StreamEvent> events;
  std::uint64_t dropped = 0;  // frames the daemon dropped for this subscriber so far
};

class FrameBuffer {
 public:
  // At most max_frames frames, and none older than max_age_s [s] behind the newest.
  FrameBuffer(std::size_t max_frames, double max_age_s, std::size_t max_events = 256);

  // A new subscription: forgets the frames and events of the last one.
  void begin_session(std::vector<std::string> columns);
  // values: one per column of the session.
  void push_frame(double time_s, std::vector<double> values, std::uint64_t dropped);
  void push_event(std::string json);

  // Frames and events with seq > since, the oldest first, at most max_frames frames (the
  // newest of them when there are more: a page that fell behind catches up at once).
  [[nodiscard]] FrameSlice since(std::uint64_t since_seq, std::size_t max_frames) const;
  [[nodiscard]] std::size_t frame_count() const;

 private:
  void trim_locked();

  const std::size_t max_frames_, max_events_;
  const double max_age_s_;
  mutable std::mutex mutex_;
  std::uint64_t next_seq_ = 1, session_ = 0, dropped_ = 0;
  std::vector<std::string> columns_;
  std::deque<Frame> frames_;
  std::deque<StreamEvent> events_;
};

}  // namespace armctl::scope
