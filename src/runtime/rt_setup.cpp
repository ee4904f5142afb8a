#include "runtime/rt_setup.h"

#include <alloca.h>
#include <fcntl.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace armctl {

namespace {
std::string errno_text(int e) { return std::strerror(e); }

// Touches a stack region so its pages are mapped (and locked by MCL_FUTURE) before the loop.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) {
  // alloca on purpose: the point is to grow this thread's own stack, which no other allocator
  // touches.
  // cppcheck-suppress allocaCalled
  volatile unsigned char* buf = static_cast<volatile unsigned char*>(alloca(bytes));
  const long page = sysconf(_SC_PAGESIZE);
  for (std::size_t i = 0; i < bytes; i += static_cast<std::size_t>(page)) buf[i] = 0;
}
}  // namespace

ProcessRt setup_process_realtime(std::size_t heap_bytes) {
  ProcessRt out;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    out.steps.push_back({"mlockall", true, "MCL_CURRENT|MCL_FUTURE"});
  } else {
    out.steps.push_back(
        {"mlockall", false, errno_text(errno) + " (needs CAP_IPC_LOCK or LimitMEMLOCK=infinity)"});
  }
  // Keep freed memory in the process (no trim, no mmap for large blocks), then touch a block
  // of heap_bytes and free it: later allocations off the loop reuse locked, mapped pages.
  mallopt(M_TRIM_THRESHOLD, -1);
  mallopt(M_MMAP_MAX, 0);
  if (heap_bytes > 0) {
    auto* p = static_cast<unsigned char*>(std::malloc(heap_bytes));
    if (p) {
      const long page = sysconf(_SC_PAGESIZE);
      for (std::size_t i = 0; i < heap_bytes; i += static_cast<std::size_t>(page)) p[i] = 0;
      std::free(p);
      out.steps.push_back({"heap prefault", true, std::to_string(heap_bytes >> 20) + " MiB"});
    } else {
      out.steps.push_back({"heap prefault", false, "malloc failed"});
    }
  }
  const int fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd >= 0) {
    const std::int32_t zero = 0;
    if (write(fd, &zero, sizeof zero) == static_cast<ssize_t>(sizeof zero)) {
      out.dma_latency_fd = fd;
      out.steps.push_back({"cpu_dma_latency", true, "held at 0 us"});
    } else {
      out.steps.push_back({"cpu_dma_latency", false, errno_text(errno)});
      close(fd);
    }
  } else {
    out.steps.push_back({"cpu_dma_latency", false, "/dev/cpu_dma_latency: " + errno_text(errno)});
  }
  return out;
}

std::vector<RtStep> setup_thread_realtime(int priority, int cpu, std::size_t stack_bytes) {
  std::vector<RtStep> steps;
  sched_param sp{};
  sp.sched_priority = priority;
  if (const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); e == 0) {
    steps.push_back({"SCHED_FIFO", true, "priority " + std::to_string(priority)});
  } else {
    steps.push_back({"SCHED_FIFO", false,
                     "priority " + std::to_string(priority) + ": " + errno_text(e) +
                         " (needs CAP_SYS_NICE or LimitRTPRIO)"});
  }
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(cpu), &set);
    if (const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set); e == 0) {
      steps.push_back({"affinity", true, "CPU " + std::to_string(cpu)});
    } else {
      steps.push_back({"affinity", false, "CPU " + std::to_string(cpu) + ": " + errno_text(e)});
    }
  } else {
    steps.push_back({"affinity", true, "not pinned (loop.cpu -1, or auto with one CPU)"});
  }
  prefault_stack(stack_bytes);
  steps.push_back({"stack prefault", true, std::to_string(stack_bytes >> 10) + " KiB"});
  return steps;
}

std::optional<PageFaults> task_page_faults(int tid) {
  const std::string path = "/proc/self/task/" + std::to_string(tid) + "/stat";
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) return std::nullopt;
  char buf[1024];
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  buf[n] = '\0';
  // The command name (field 2) is in parentheses and may hold spaces: count from its end.
  const char* p = std::strrchr(buf, ')');
  if (p == nullptr) return std::nullopt;
  // After ") ": 3 state, 4 ppid, 5 pgrp, 6 session, 7 tty_nr, 8 tpgid, 9 flags, 10 minflt,
  // 11 cminflt, 12 majflt.
  long field[13] = {};
  const int got = std::sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %ld %ld %ld", &field[10],
                              &field[11], &field[12]);
  if (got != 3) return std::nullopt;
  return PageFaults{field[10], field[12]};
}

PageFaults thread_page_faults() noexcept {
  rusage ru{};
  getrusage(RUSAGE_THREAD, &ru);
  return {ru.ru_minflt, ru.ru_majflt};
}

}  // namespace armctl
