#include "daemon/loop_thread.h"

#include <pthread.h>
#include <unistd.h>

#include "runtime/alloc/alloc_hook.h"
#include "runtime/last_resort.h"

namespace armctl {

std::vector<RtStep> LoopThread::start(std::function<void()> run, int priority, int cpu,
                                      std::size_t stack_prefault) {
  run_ = std::move(run);
  auto ready = ready_.get_future();
  thread_ = std::thread([this, priority, cpu, stack_prefault] {
    pthread_setname_np(pthread_self(), "armctl-loop");
    steps_ = setup_thread_realtime(priority, cpu, stack_prefault);
    last_resort_alt_stack();
    // The baselines are taken before set_value(), which orders them before every read of them
    // by the owner (status). The thread then only spins until the go, touching nothing new.
    tid_ = static_cast<int>(gettid());
    begin_ = thread_page_faults();
    allocs_begin_ = counted_allocations();
    ready_.set_value();
    while (!go_.load(std::memory_order_acquire)) std::this_thread::yield();
    count_allocations_on_this_thread(true);
    run_();
    count_allocations_on_this_thread(false);
    end_ = thread_page_faults();
  });
  ready.wait();
  return steps_;
}

void LoopThread::join() {
  if (thread_.joinable()) {
    thread_.join();
    joined_ = true;
  }
}

std::optional<PageFaults> LoopThread::page_faults() const {
  PageFaults now = end_;
  if (!joined_) {
    const std::optional<PageFaults> live = task_page_faults(tid_);
    if (!live) return std::nullopt;
    now = *live;
  }
  return PageFaults{now.minor - begin_.minor, now.major - begin_.major};
}

PageFaults LoopThread::final_page_faults() const noexcept {
  return {end_.minor - begin_.minor, end_.major - begin_.major};
}

std::optional<std::uint64_t> LoopThread::allocations() const {
  if (!allocations_counted()) return std::nullopt;
  return counted_allocations() - allocs_begin_;
}

}  // namespace armctl
