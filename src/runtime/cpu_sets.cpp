#include "runtime/cpu_sets.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <system_error>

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

std::vector<int> parse_cpu_list(std::string_view text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.remove_suffix(1);
  std::vector<int> cpus;
  while (!text.empty()) {
    const std::size_t comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    text = comma == std::string_view::npos ? std::string_view{} : text.substr(comma + 1);
    const std::size_t dash = item.find('-');
    int first = -1;
    int last = -1;
    const std::string_view a = item.substr(0, dash);
    const std::string_view b = dash == std::string_view::npos ? a : item.substr(dash + 1);
    const auto ra = std::from_chars(a.data(), a.data() + a.size(), first);
    const auto rb = std::from_chars(b.data(), b.data() + b.size(), last);
    // A range of more than CPU_SETSIZE CPUs is no kernel's list: refuse it, not loop over it.
    if (ra.ec != std::errc{} || ra.ptr != a.data() + a.size() || rb.ec != std::errc{} ||
        rb.ptr != b.data() + b.size() || first < 0 || last < first || last >= CPU_SETSIZE) {
      return {};
    }
    for (int c = first; c <= last; ++c) cpus.push_back(c);
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

bool cpu_in_hex_mask(std::string_view mask, int cpu) {
  if (cpu < 0) return false;
  int bit = 0;  // of the digit being read, counted from the end (CPU 0)
  for (auto it = mask.rbegin(); it != mask.rend(); ++it) {
    const char ch = *it;
    if (ch == ',' || ch == '\n' || ch == ' ') continue;
    int v = -1;
    if (ch >= '0' && ch <= '9') v = ch - '0';
    if (ch >= 'a' && ch <= 'f') v = ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') v = ch - 'A' + 10;
    if (v < 0) return false;
    if (cpu >= bit && cpu < bit + 4) return ((v >> (cpu - bit)) & 1) != 0;
    bit += 4;
  }
  return false;
}

namespace {

std::string first_line(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

}  // namespace

CpuIntrusions find_cpu_intrusions(int cpu, const std::string& proc_root,
                                  const std::string& sys_root) {
  namespace fs = std::filesystem;
  CpuIntrusions out;
  if (cpu < 0) return out;
  std::error_code ec;
  std::vector<std::pair<int, std::string>> found;
  for (fs::directory_iterator it(fs::path(proc_root) / "irq", ec), end; !ec && it != end;
       it.increment(ec)) {
    out.readable = true;
    const std::string number = it->path().filename().string();
    int irq = -1;
    const auto r = std::from_chars(number.data(), number.data() + number.size(), irq);
    if (r.ec != std::errc{} || r.ptr != number.data() + number.size()) continue;
    // A requested interrupt has a directory per handler (its name); one without is idle.
    std::string names;
    std::error_code sub_ec;
    for (fs::directory_iterator h(it->path(), sub_ec), hend; !sub_ec && h != hend;
         h.increment(sub_ec)) {
      if (h->is_directory(sub_ec))
        names += (names.empty() ? "" : ",") + h->path().filename().string();
    }
    if (names.empty()) continue;
    // Delivered there (the effective affinity, where the kernel has one) and allowed there:
    // an interrupt just moved away keeps its old effective CPU until it next fires.
    const std::vector<int> allowed = parse_cpu_list(first_line(it->path() / "smp_affinity_list"));
    const std::string effective_text = first_line(it->path() / "effective_affinity_list");
    const std::vector<int> effective =
        effective_text.empty() ? allowed : parse_cpu_list(effective_text);
    if (std::binary_search(allowed.begin(), allowed.end(), cpu) &&
        std::binary_search(effective.begin(), effective.end(), cpu)) {
      found.emplace_back(irq, std::to_string(irq) + " " + names);
    }
  }
  std::sort(found.begin(), found.end());
  for (auto& f : found) out.interrupts.push_back(std::move(f.second));
  const std::string wq = first_line(fs::path(sys_root) / "devices/virtual/workqueue/cpumask");
  out.unbound_workqueues = !wq.empty() && cpu_in_hex_mask(wq, cpu);
  const std::vector<int> isolated =
      parse_cpu_list(first_line(fs::path(sys_root) / "devices/system/cpu/isolated"));
  out.isolated = std::binary_search(isolated.begin(), isolated.end(), cpu);
  return out;
}

}  // namespace armctl
