// The last resort (runtime/last_resort.h): a process that dies mid-motion (a SIGSEGV, an
// abort, an exception escaping a noexcept function) writes 0 V and disables the amplifier on
// its way out. Each case runs the daemon's ControlCore in a forked child until the arm is
// driven, kills it the way named, and reads the child's last HAL writes from shared memory.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <memory>
#include <stdexcept>

#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/last_resort.h"
#include "runtime/offline_sim.h"
#include "support/test_support.h"
#ifdef ARMCTL_HAVE_COMEDI
#include "hal/comedi/comedi_hal.h"
#include "hal/comedi/fake_comedi_device.h"
#endif

namespace armctl {
namespace last_resort_test {

// What the child's HAL did last, in memory the parent still sees after the child died.
struct SharedOutputs {
  int writes = 0;             // write() calls with a non-zero command
  double last_u[2] = {};      // the last voltage written [V] (write or write_zero)
  double max_abs_u = 0.0;     // the largest |u| written before the end [V]
  bool enabled = false;       // the amplifier enable as last set
  int ao_code[2] = {-1, -1};  // the fake Comedi device's AO codes after the last instruction
};

SharedOutputs* shared() {
  static SharedOutputs* s = [] {
    void* p = mmap(nullptr, sizeof(SharedOutputs), PROT_READ | PROT_WRITE,
                   MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    return static_cast<SharedOutputs*>(p);
  }();
  return s;
}

// Forwards to a real backend and mirrors every write into shared memory.
class Mirrored final : public Hal {
 public:
  explicit Mirrored(Hal& inner) : inner_(inner) {}
  const char* name() const noexcept override { return inner_.name(); }
  void on_tick(std::uint64_t k) noexcept override { inner_.on_tick(k); }
  bool take_gain_corruption(int& joint) noexcept override {
    return inner_.take_gain_corruption(joint);
  }
  HalStatus read(HalReading& out) noexcept override { return inner_.read(out); }
  HalStatus write(const Eigen::Vector2d& u) noexcept override {
    SharedOutputs& s = *shared();
    s.last_u[0] = u(0);
    s.last_u[1] = u(1);
    s.max_abs_u = std::max(s.max_abs_u, u.cwiseAbs().maxCoeff());
    if (u.cwiseAbs().maxCoeff() > 0.0) ++s.writes;
    return inner_.write(u);
  }
  HalStatus write_zero() noexcept override {
    shared()->last_u[0] = shared()->last_u[1] = 0.0;
    return inner_.write_zero();
  }
  HalStatus set_enable(bool on) noexcept override {
    shared()->enabled = on;
    return inner_.set_enable(on);
  }
  Eigen::Vector2d reference_posture() const noexcept override { return inner_.reference_posture(); }

 private:
  Hal& inner_;
};

enum class Death { kSegfault, kAbort, kThrowInNoexcept, kSignalFromOutside };

void throw_runtime_error() { throw std::runtime_error("escaped"); }
// Through a pointer the compiler cannot see through: the throw reaches the noexcept boundary
// at run time, as a bug would.
void (*volatile g_thrower)() = throw_runtime_error;
void call_noexcept() noexcept { g_thrower(); }

[[noreturn]] void die(Death how) {
  switch (how) {
    case Death::kSegfault: {
      // A real invalid access, not a raise(): a page mapped with no access at all (a null
      // pointer would be caught first by UBSan in the sanitizer builds).
      void* page = mmap(nullptr, 4096, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      *static_cast<volatile int*>(page) = 1;
      break;
    }
    case Death::kAbort:
      std::abort();
    case Death::kThrowInNoexcept:
      call_noexcept();
      break;
    case Death::kSignalFromOutside:
      kill(getpid(), SIGSEGV);  // as `kill -SEGV PID` would
      break;
  }
  std::_Exit(3);  // not reached
}

// Runs `drive` in a child (it arms the last resort and ticks until the arm is driven, then
// dies `how`); returns the child's wait status.
int run_child(const std::function<void()>& drive) {
  *shared() = SharedOutputs{};
  const pid_t pid = fork();
  if (pid == 0) {
    drive();
    std::_Exit(4);  // drive() must not return
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

void expect_died_safe(int status, int signal) {
  ASSERT_TRUE(WIFSIGNALED(status))
      << "exit status " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  EXPECT_EQ(WTERMSIG(status), signal) << "the signal is re-raised with its default action";
  const SharedOutputs& s = *shared();
  EXPECT_GT(s.writes, 10) << "the arm was not driven before the crash";
  EXPECT_GT(s.max_abs_u, 0.05);
  EXPECT_EQ(s.last_u[0], 0.0) << "the last voltage written is 0 V";
  EXPECT_EQ(s.last_u[1], 0.0);
  EXPECT_FALSE(s.enabled) << "the amplifier is disabled";
}

// The simulated plant, ControlCore at 1 kHz, 200 ticks of tracking, then death.
void drive_sim(Death how) {
  const std::shared_ptr<const Config> cfg = test::shipped_sim_config();
  SimHal sim(sim_plant_params(cfg->plant, cfg->loop.period_s));
  Mirrored hal(sim);
  ControlCore core(*cfg, hal);
  core.prime();
  arm_last_resort(&hal, &core, nullptr, 1'000'000);
  core.command(Command::kStart);
  TickRecord rec;
  for (std::uint64_t k = 0; k < 200; ++k) core.tick(k, rec);
  if (rec.state != LoopState::kRunning) std::_Exit(5);
  die(how);
}

TEST(LastResort, ASegfaultMidMotionWritesZeroVolts) {
  expect_died_safe(run_child([] { drive_sim(Death::kSegfault); }), SIGSEGV);
}

TEST(LastResort, AnAbortMidMotionWritesZeroVolts) {
  expect_died_safe(run_child([] { drive_sim(Death::kAbort); }), SIGABRT);
}

TEST(LastResort, AnExceptionEscapingNoexceptWritesZeroVolts) {
  expect_died_safe(run_child([] { drive_sim(Death::kThrowInNoexcept); }), SIGABRT);
}

TEST(LastResort, ASignalSentFromOutsideWritesZeroVolts) {
  expect_died_safe(run_child([] { drive_sim(Death::kSignalFromOutside); }), SIGSEGV);
}

// The handler also tells the loop: the core's next tick is a fault at 0 V, whatever a tick in
// flight was about to write.
TEST(LastResort, NotArmedTheCrashIsPlainAndNothingIsWritten) {
  const int status = run_child([] {
    const std::shared_ptr<const Config> cfg = test::shipped_sim_config();
    SimHal sim(sim_plant_params(cfg->plant, cfg->loop.period_s));
    Mirrored hal(sim);
    ControlCore core(*cfg, hal);
    core.prime();
    arm_last_resort(&hal, &core, nullptr, 1'000'000);
    disarm_last_resort();  // an orderly end came first
    core.command(Command::kStart);
    TickRecord rec;
    for (std::uint64_t k = 0; k < 200; ++k) core.tick(k, rec);
    die(Death::kAbort);
  });
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGABRT);
  EXPECT_NE(shared()->last_u[0], 0.0) << "disarmed: the handler must not touch the HAL";
}

#ifdef ARMCTL_HAVE_COMEDI
// Hands the backend the fake device and mirrors the AO codes into shared memory after every
// instruction list, so that the parent sees what the device held when the child died.
class MirroredDevice final : public comedi::ComediDevice {
 public:
  MirroredDevice(comedi::FakeComediDevice& f, unsigned ao) : f_(f), ao_(ao) {}
  std::string driver_name() const override { return f_.driver_name(); }
  std::string board_name() const override { return f_.board_name(); }
  int n_subdevices() const override { return f_.n_subdevices(); }
  comedi::SubdeviceType subdevice_type(unsigned s) const override { return f_.subdevice_type(s); }
  int n_channels(unsigned s) const override { return f_.n_channels(s); }
  comedi::Sample maxdata(unsigned s, unsigned c) const override { return f_.maxdata(s, c); }
  int n_ranges(unsigned s, unsigned c) const override { return f_.n_ranges(s, c); }
  std::optional<comedi::RangeInfo> range(unsigned s, unsigned c, unsigned r) const override {
    return f_.range(s, c, r);
  }
  int do_insnlist(comedi::Insn* insns, unsigned n) noexcept override {
    const int r = f_.do_insnlist(insns, n);
    shared()->ao_code[0] = static_cast<int>(f_.value(ao_, 0));
    shared()->ao_code[1] = static_cast<int>(f_.value(ao_, 1));
    return r;
  }
  const char* error_text() const noexcept override { return f_.error_text(); }

 private:
  comedi::FakeComediDevice& f_;
  unsigned ao_;
};

// The rig's backend (config/rig.yaml on a fake Sensoray 626): after a SIGSEGV mid-motion the
// device holds the zero-volt code on both D/As.
TEST(LastResort, OnTheComediBackendTheDeviceIsLeftAtZeroVolts) {
  const ConfigResult r = load_config(test::source_path("config/rig.yaml"));
  ASSERT_TRUE(r.config) << test::joined(r.errors);
  const Config& cfg = *r.config;
  const unsigned ao = static_cast<unsigned>(cfg.hal.comedi.dacs[0].subdevice);
  int zero_code[2] = {-1, -1};
  {
    comedi::FakeComediDevice f(comedi::s626_device_info());
    comedi::ComediHal hal(cfg.hal.comedi, std::make_unique<MirroredDevice>(f, ao));
    (void)hal.write_zero();
    zero_code[0] = static_cast<int>(f.value(ao, 0));
    zero_code[1] = static_cast<int>(f.value(ao, 1));
  }
  const int status = run_child([&cfg, ao] {
    comedi::FakeComediDevice f(comedi::s626_device_info());
    comedi::ComediHal comedi_hal(cfg.hal.comedi, std::make_unique<MirroredDevice>(f, ao));
    Mirrored hal(comedi_hal);
    Config running = cfg;
    running.run.approach = ApproachMode::kNone;  // Running from the first tick
    running.run.max_start_offset_m = 0.17;       // from q(0), 160 mm off the circle's start
    ControlCore core(running, hal);
    core.prime();
    arm_last_resort(&hal, &core, nullptr, 1'000'000);
    core.command(Command::kStart);
    TickRecord rec;
    // The fake's encoders never move, so the command grows; 50 ticks stay below the frozen-
    // encoder limit.
    for (std::uint64_t k = 0; k < 50; ++k) core.tick(k, rec);
    if (rec.state != LoopState::kRunning) std::_Exit(5);
    die(Death::kSegfault);
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  EXPECT_EQ(WTERMSIG(status), SIGSEGV);
  EXPECT_GT(shared()->max_abs_u, 0.0) << "the arm was not driven before the crash";
  EXPECT_EQ(shared()->ao_code[0], zero_code[0]) << "D/A 0 not at its 0 V code";
  EXPECT_EQ(shared()->ao_code[1], zero_code[1]) << "D/A 1 not at its 0 V code";
  EXPECT_FALSE(shared()->enabled);
}
#endif

}  // namespace last_resort_test
}  // namespace armctl
