// Real-time set-up, done once before the loop starts: memory locking, stack and heap prefault,
// SCHED_FIFO and CPU affinity for the loop thread only, /dev/cpu_dma_latency held at 0.
// Each step's outcome is returned for the supervisor to log; under RealtimePolicy::kEnforce a
// failed step is fatal for the daemon.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace armctl {

struct RtStep {
  std::string name;
  bool ok = false;
  std::string detail;
};

// Process-wide steps (call from the main thread before any other thread starts):
// mlockall(MCL_CURRENT | MCL_FUTURE), heap prefault (touch and keep `heap_bytes`), and open
// /dev/cpu_dma_latency writing 0. The returned fd must stay open while running (-1 if failed).
struct ProcessRt {
  std::vector<RtStep> steps;
  int dma_latency_fd = -1;
};
[[nodiscard]] ProcessRt setup_process_realtime(std::size_t heap_bytes);

// Thread steps, called on the loop thread itself: SCHED_FIFO at priority, affinity to cpu
// (cpu < 0: no pinning), and a stack prefault of stack_bytes.
[[nodiscard]] std::vector<RtStep> setup_thread_realtime(int priority, int cpu,
                                                        std::size_t stack_bytes);

// Minor and major page faults of the calling thread so far (getrusage RUSAGE_THREAD).
struct PageFaults {
  long minor = 0;
  long major = 0;
};
[[nodiscard]] PageFaults thread_page_faults() noexcept;
// The same counters of thread `tid` of this process, read by another thread from
// /proc/self/task/TID/stat (fields 10 and 12); nullopt if that cannot be read. Not for the loop.
[[nodiscard]] std::optional<PageFaults> task_page_faults(int tid);

}  // namespace armctl
