#include "scope/scope_frames.h"

#include <algorithm>
#include <utility>

namespace armctl::scope {

FrameBuffer::FrameBuffer(std::size_t max_frames, double max_age_s, std::size_t max_events)
    : max_frames_(std::max<std::size_t>(max_frames, 1)),
      max_events_(std::max<std::size_t>(max_events, 1)),
      max_age_s_(max_age_s) {}

void FrameBuffer::begin_session(std::vector<std::string> columns) {
  const std::lock_guard lock(mutex_);
  ++session_;
  columns_ = std::move(columns);
  frames_.clear();
  events_.clear();
  dropped_ = 0;
}

void FrameBuffer::push_frame(double time_s, std::vector<double> values, std::uint64_t dropped) {
  const std::lock_guard lock(mutex_);
  frames_.push_back(Frame{next_seq_++, time_s, std::move(values)});
  dropped_ = dropped;
  trim_locked();
}

void FrameBuffer::push_event(std::string json) {
  const std::lock_guard lock(mutex_);
  events_.push_back(StreamEvent{next_seq_++, std::move(json)});
  while (events_.size() > max_events_) events_.pop_front();
}

void FrameBuffer::trim_locked() {
  while (frames_.size() > max_frames_) frames_.pop_front();
  const double newest = frames_.back().time_s;
  while (frames_.size() > 1 && newest - frames_.front().time_s > max_age_s_) frames_.pop_front();
}

FrameSlice FrameBuffer::since(std::uint64_t since_seq, std::size_t max_frames) const {
  const std::lock_guard lock(mutex_);
  FrameSlice out;
  out.session = session_;
  out.last_seq = next_seq_ - 1;
  out.columns = columns_;
  out.dropped = dropped_;
  // Sequence numbers grow along the deque: the first newer frame by binary search.
  const auto newer = [since_seq](const auto& item) { return item.seq > since_seq; };
  auto first = std::partition_point(frames_.begin(), frames_.end(),
                                    [&](const Frame& f) { return !newer(f); });
  const auto available = static_cast<std::size_t>(frames_.end() - first);
  if (available > max_frames) first += static_cast<std::ptrdiff_t>(available - max_frames);
  out.frames.assign(first, frames_.end());
  for (const StreamEvent& e : events_) {
    if (newer(e)) out.events.push_back(e);
  }
  return out;
}

std::size_t FrameBuffer::frame_count() const {
  const std::lock_guard lock(mutex_);
  return frames_.size();
}

}  // namespace armctl::scope
