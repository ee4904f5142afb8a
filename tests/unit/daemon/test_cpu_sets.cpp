// Which CPU the loop gets and where every other thread goes (runtime/cpu_sets.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "config/config.h"
#include "daemon/daemon_log.h"
#include "runtime/cpu_sets.h"

namespace armctl {
namespace {

TEST(CpuPlan, AutoTakesTheLastAllowedCpuAndLeavesTheRestToHousekeeping) {
  const CpuPlan p = plan_cpus(LoopConfig::kCpuAuto, {3, 0, 1});
  EXPECT_EQ(p.loop_cpu, 3);
  EXPECT_EQ(p.allowed, (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(p.housekeeping, (std::vector<int>{0, 1}));
  EXPECT_FALSE(p.shared);
}

TEST(CpuPlan, AutoOnOneCpuPinsNothing) {
  const CpuPlan p = plan_cpus(LoopConfig::kCpuAuto, {2});
  EXPECT_EQ(p.loop_cpu, -1);
  EXPECT_EQ(p.housekeeping, (std::vector<int>{2}));
  EXPECT_FALSE(p.shared) << "nothing is pinned, so nothing is shared with a pinned loop";
}

TEST(CpuPlan, AnExplicitCpuIsKeptAndTakenOutOfHousekeeping) {
  const CpuPlan p = plan_cpus(0, {0, 1});
  EXPECT_EQ(p.loop_cpu, 0);
  EXPECT_EQ(p.housekeeping, (std::vector<int>{1}));
}

TEST(CpuPlan, MinusOneIsNotPinned) {
  const CpuPlan p = plan_cpus(-1, {0, 1});
  EXPECT_EQ(p.loop_cpu, -1);
  EXPECT_EQ(p.housekeeping, (std::vector<int>{0, 1}));
}

TEST(CpuPlan, TheLoopsOnlyCpuIsSharedAndSaidSo) {
  const CpuPlan p = plan_cpus(1, {1});
  EXPECT_EQ(p.loop_cpu, 1);
  EXPECT_EQ(p.housekeeping, (std::vector<int>{1}));
  EXPECT_TRUE(p.shared);
}

TEST(CpuPlan, ListsInTheKernelsNotation) {
  EXPECT_EQ(cpu_list_text({}), "");
  EXPECT_EQ(cpu_list_text({0}), "0");
  EXPECT_EQ(cpu_list_text({0, 1, 2, 5, 7, 8}), "0-2,5,7-8");
}

// A thread restricted to a set creates threads restricted to it (the daemon relies on this:
// the supervisor narrows itself before the logger and the writer start).
TEST(CpuPlan, ThreadsInheritTheirCreatorsCpus) {
  const std::vector<int> before = allowed_cpus();
  ASSERT_FALSE(before.empty());
  std::vector<int> seen_by_child;
  std::thread narrowing([&] {
    ASSERT_EQ(set_thread_cpus({before.front()}), 0);
    std::thread child([&] { seen_by_child = allowed_cpus(); });
    child.join();
  });
  narrowing.join();
  EXPECT_EQ(seen_by_child, (std::vector<int>{before.front()}));
  EXPECT_EQ(allowed_cpus(), before) << "only the narrowing thread changed";
}

TEST(CpuList, ParsesTheKernelsNotationAndRefusesAnythingElse) {
  EXPECT_EQ(parse_cpu_list("0-2,5\n"), (std::vector<int>{0, 1, 2, 5}));
  EXPECT_EQ(parse_cpu_list("1"), (std::vector<int>{1}));
  EXPECT_EQ(parse_cpu_list("3,1-2,2"), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(parse_cpu_list(cpu_list_text({0, 1, 2, 7, 9, 10})),
            (std::vector<int>{0, 1, 2, 7, 9, 10}));
  EXPECT_TRUE(parse_cpu_list("").empty());
  EXPECT_TRUE(parse_cpu_list("2-1").empty());
  EXPECT_TRUE(parse_cpu_list("0-99999999").empty());
  EXPECT_TRUE(parse_cpu_list("a").empty());
  EXPECT_TRUE(parse_cpu_list("1,,2").empty());
  EXPECT_TRUE(parse_cpu_list("-1").empty());
}

TEST(CpuList, ReadsHexMasksWordByWord) {
  EXPECT_TRUE(cpu_in_hex_mask("3\n", 0));
  EXPECT_TRUE(cpu_in_hex_mask("3", 1));
  EXPECT_FALSE(cpu_in_hex_mask("1", 1));
  EXPECT_FALSE(cpu_in_hex_mask("3", 2));
  EXPECT_TRUE(cpu_in_hex_mask("10,00000000", 36));
  EXPECT_FALSE(cpu_in_hex_mask("10,00000000", 4));
  EXPECT_TRUE(cpu_in_hex_mask("ff,fffffffe", 1));
  EXPECT_FALSE(cpu_in_hex_mask("ff,fffffffe", 0));
  EXPECT_FALSE(cpu_in_hex_mask("zz", 0));
  EXPECT_FALSE(cpu_in_hex_mask("3", -1));
}

// A /proc and /sys of our own making: the audit reads what is there, no more.
class FakeKernel : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() /
            ("armctl-cpus-" + std::to_string(getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(root_);
  }
  void TearDown() override { std::filesystem::remove_all(root_); }
  void write(const std::string& rel, const std::string& text) {
    const auto p = root_ / rel;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  void irq(int n, const std::string& handler, const std::string& effective,
           const std::string& allowed = "0-1") {
    const std::string d = "proc/irq/" + std::to_string(n) + "/";
    if (!handler.empty()) std::filesystem::create_directories(root_ / (d + handler));
    write(d + "smp_affinity_list", allowed + "\n");
    if (!effective.empty()) write(d + "effective_affinity_list", effective + "\n");
  }
  CpuIntrusions find(int cpu) {
    return find_cpu_intrusions(cpu, (root_ / "proc").string(), (root_ / "sys").string());
  }
  std::filesystem::path root_;
};

TEST_F(FakeKernel, NamesTheInterruptsDeliveredToTheLoopsCpu) {
  irq(36, "virtio1-req.0", "1");
  irq(34, "virtio4-input", "0");
  irq(9, "acpi", "");             // no effective affinity: the allowed one (0-1) counts
  irq(12, "", "1");               // no handler: idle, not reported
  irq(25, "ACPI:Ged", "1", "0");  // just moved to CPU 0: fires there from its next interrupt
  write("proc/irq/default_smp_affinity", "3\n");
  write("sys/devices/virtual/workqueue/cpumask", "3\n");
  const CpuIntrusions f = find(1);
  EXPECT_TRUE(f.readable);
  EXPECT_EQ(f.interrupts, (std::vector<std::string>{"9 acpi", "36 virtio1-req.0"}));
  EXPECT_TRUE(f.unbound_workqueues);
  EXPECT_FALSE(f.isolated);
  const CpuPlan plan = plan_cpus(1, {0, 1});
  const std::string w = cpu_intrusions_warning(plan, f).value_or("(no warning)");
  EXPECT_NE(w.find("CPU 1 (the loop's) also runs interrupts 9 acpi, 36 virtio1-req.0; the "
                   "kernel's unbound work queues"),
            std::string::npos)
      << w;
  EXPECT_NE(w.find("to CPUs 0"), std::string::npos) << w;
  EXPECT_EQ(find(0).interrupts, (std::vector<std::string>{"9 acpi", "34 virtio4-input"}));
}

TEST_F(FakeKernel, AnIsolatedCpuWithItsInterruptsMovedWarnsOfNothing) {
  irq(36, "virtio1-req.0", "0", "0");
  write("sys/devices/virtual/workqueue/cpumask", "1\n");
  write("sys/devices/system/cpu/isolated", "1\n");
  const CpuIntrusions f = find(1);
  EXPECT_TRUE(f.interrupts.empty());
  EXPECT_FALSE(f.unbound_workqueues);
  EXPECT_TRUE(f.isolated);
  EXPECT_EQ(cpu_intrusions_warning(plan_cpus(1, {0, 1}), f), std::nullopt);
  // Not pinned, or alone on one CPU: there is nowhere to move anything, so no advice.
  irq(40, "eth0", "1");
  EXPECT_EQ(cpu_intrusions_warning(plan_cpus(-1, {0, 1}), find(1)), std::nullopt);
  EXPECT_EQ(cpu_intrusions_warning(plan_cpus(1, {1}), find(1)), std::nullopt);
  // No /proc/irq at all (a container): nothing read, nothing claimed.
  EXPECT_FALSE(
      find_cpu_intrusions(1, (root_ / "nowhere").string(), (root_ / "sys").string()).readable);
}

TEST(CpuIntrusionsOfThisMachine, ListsOnlyInterruptsThatCanReachTheCpu) {
  // Whatever this machine's interrupts are, each one listed names a number and a handler and
  // its affinity file includes the CPU.
  const std::vector<int> cpus = allowed_cpus();
  ASSERT_FALSE(cpus.empty());
  const CpuIntrusions f = find_cpu_intrusions(cpus.back());
  for (const std::string& s : f.interrupts) {
    const std::string n = s.substr(0, s.find(' '));
    ASSERT_NE(s.find(' '), std::string::npos) << s;
    std::ifstream eff("/proc/irq/" + n + "/effective_affinity_list");
    std::ifstream all("/proc/irq/" + n + "/smp_affinity_list");
    std::string effective;
    std::string allowed;
    std::getline(eff, effective);
    std::getline(all, allowed);
    for (const std::string& line : {effective, allowed}) {
      if (line.empty()) continue;
      const std::vector<int> on = parse_cpu_list(line);
      EXPECT_TRUE(std::find(on.begin(), on.end(), cpus.back()) != on.end()) << s << ": " << line;
    }
  }
}

}  // namespace
}  // namespace armctl
