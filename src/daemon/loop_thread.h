// The loop's thread (armctl-loop): its real-time set-up, then, once released, the loop until it
// returns; its page faults and heap allocations counted from the moment it is ready.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <future>
#include <optional>
#include <thread>
#include <vector>

#include "runtime/rt_setup.h"

namespace armctl {

class LoopThread {
 public:
  LoopThread() = default;
  LoopThread(const LoopThread&) = delete;
  LoopThread& operator=(const LoopThread&) = delete;
  ~LoopThread() { join(); }

  // Starts the thread: its name, SCHED_FIFO priority, CPU (-1: not pinned), stack_prefault
  // bytes of stack touched, the last resort's alternate stack, the baselines. Returns the
  // set-up's steps once it is ready; run() starts only at release(). Once only.
  std::vector<RtStep> start(std::function<void()> run, int priority, int cpu,
                            std::size_t stack_prefault);
  // Lets the thread run (or, when the loop was asked to exit before, return at once).
  void release() noexcept { go_.store(true, std::memory_order_release); }
  // Waits for run() to return (the caller has made it return); the counts are final then.
  void join();

  // The thread's page faults since it was ready: live from /proc until join(), then final;
  // none if /proc cannot be read.
  [[nodiscard]] std::optional<PageFaults> page_faults() const;
  // The page faults while run() ran, after join().
  [[nodiscard]] PageFaults final_page_faults() const noexcept;
  // Heap allocations by run() so far; none when not counted (a sanitizer build).
  [[nodiscard]] std::optional<std::uint64_t> allocations() const;

 private:
  std::function<void()> run_;
  std::thread thread_;
  // A member, not a local of start(): set_value() may still touch the shared state after
  // wait() returns, so it must outlive start() (the thread is joined before it goes).
  std::promise<void> ready_;
  std::atomic<bool> go_{false};
  std::vector<RtStep> steps_;
  int tid_ = 0;          // the thread's kernel id, for its page-fault counters in /proc
  bool joined_ = false;  // end_ is final (the owner's thread only)
  PageFaults begin_{}, end_{};
  std::uint64_t allocs_begin_ = 0;
};

}  // namespace armctl
