#include "runtime/cpu_sets.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>

#include "config/config.h"

namespace armctl {

CpuPlan plan_cpus(int configured, const std::vector<int>& allowed) {
  CpuPlan plan;
  plan.allowed = allowed;
  std::sort(plan.allowed.begin(), plan.allowed.end());
  if (configured == LoopConfig::kCpuAuto) {
    plan.loop_cpu = plan.allowed.size() > 1 ? plan.allowed.back() : -1;
  } else {
    plan.loop_cpu = configured < 0 ? -1 : configured;
  }
  for (const int c : plan.allowed) {
    if (c != plan.loop_cpu) plan.housekeeping.push_back(c);
  }
  if (plan.housekeeping.empty()) {
    plan.housekeeping = plan.allowed;
    plan.shared = plan.loop_cpu >= 0;
  }
  return plan;
}

std::vector<int> allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof set, &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  return cpus;
}

int set_thread_cpus(const std::vector<int>& cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int c : cpus) {
    if (c >= 0 && c < CPU_SETSIZE) CPU_SET(static_cast<unsigned>(c), &set);
  }
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

std::string cpu_list_text(const std::vector<int>& cpus) {
  std::string out;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += std::to_string(cpus[i]);
    if (j > i) out += '-' + std::to_string(cpus[j]);
    i = j + 1;
  }
  return out;
}

}  // namespace armctl
