// Which CPUs the daemon's threads run on. The loop thread gets one CPU of its own (loop.cpu);
// every other thread (supervisor, telemetry writer, logger, and any added later) runs on the
// housekeeping CPUs: those the process may use, minus the loop's. A thread caught in a system
// call on the loop's CPU would otherwise delay the loop's wake-up.
#pragma once

#include <string>
#include <vector>

namespace armctl {

struct CpuPlan {
  int loop_cpu = -1;              // -1: the loop is not pinned
  std::vector<int> allowed;       // the CPUs the process may use, ascending
  std::vector<int> housekeeping;  // allowed minus loop_cpu (allowed when that leaves none)
  bool shared = false;            // the loop's CPU is the only one: nothing can move off it
};

// configured: LoopConfig::cpu (kCpuAuto = -2: the last allowed CPU when more than one is
// allowed, else none; -1: none; else that CPU, allowed or not: pinning it then fails and says
// so). Pure: testable with any allowed set.
[[nodiscard]] CpuPlan plan_cpus(int configured, const std::vector<int>& allowed);

// The calling thread's allowed CPUs (sched_getaffinity); empty if that fails.
[[nodiscard]] std::vector<int> allowed_cpus();

// Restricts the calling thread (and the threads it creates from now on) to cpus. Returns 0 or
// the error number.
[[nodiscard]] int set_thread_cpus(const std::vector<int>& cpus);

// "0-2,5": the kernel's cpu-list notation (as /proc/PID/status Cpus_allowed_list).
[[nodiscard]] std::string cpu_list_text(const std::vector<int>& cpus);

}  // namespace armctl
