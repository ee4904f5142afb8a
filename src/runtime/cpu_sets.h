// Which CPUs the daemon's threads run on. The loop thread gets one CPU of its own (loop.cpu);
// every other thread (supervisor, telemetry writer, logger, and any added later) runs on the
// housekeeping CPUs: those the process may use, minus the loop's. A thread caught in a system
// call on the loop's CPU would otherwise delay the loop's wake-up.
#pragma once

#include <string>
#include <string_view>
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
// The reverse: "0-2,5" -> {0, 1, 2, 5}, ascending; nullopt-like empty on text that is not a
// cpu list (an empty list is empty too).
[[nodiscard]] std::vector<int> parse_cpu_list(std::string_view text);
// Whether cpu is set in a kernel cpumask in hex ("3", "ff,ffffffff": 32-bit words, the last
// word the lowest CPUs), as /sys/devices/virtual/workqueue/cpumask holds it.
[[nodiscard]] bool cpu_in_hex_mask(std::string_view mask, int cpu);

// What of the kernel's own work may still run on the loop's CPU after the daemon has moved its
// own threads off it: the interrupts whose (effective) affinity includes the CPU, and the
// unbound work queues (writeback, ...). Their handlers run before the loop's wake-up, on a
// kernel that is not PREEMPT_RT unpreempted, so they lengthen its tail. Read once at start-up
// by the supervisor from proc_root/irq/*/ and sys_root/devices/; the roots are parameters for
// the tests. Advice for the operator (docs/service.md, CPU isolation), not a fault.
struct CpuIntrusions {
  std::vector<std::string> interrupts;  // "36 virtio1-req.0", ascending by number
  bool unbound_workqueues = false;      // the workqueue cpumask includes the CPU
  bool isolated = false;                // the CPU is in isolcpus= (devices/system/cpu/isolated)
  bool readable = false;                // proc_root/irq could be listed
};
[[nodiscard]] CpuIntrusions find_cpu_intrusions(int cpu, const std::string& proc_root = "/proc",
                                                const std::string& sys_root = "/sys");

}  // namespace armctl
