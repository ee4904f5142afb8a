#include "runtime/last_resort.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <exception>

#include "base/monotonic_clock.h"
#include "runtime/control_core.h"

namespace armctl {

namespace {

constexpr int kFatalSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGSYS, SIGXCPU};

std::atomic<Hal*> g_hal{nullptr};
std::atomic<ControlCore*> g_core{nullptr};
std::atomic<std::int64_t> g_period_ns{1'000'000};
char g_socket_path[108] = {};  // sockaddr_un's limit; written only while disarmed
std::atomic<bool> g_has_socket{false};
std::atomic<int> g_state{0};  // 0 idle, 1 the safe act is running, 2 done
std::atomic<int> g_runs{0};
std::atomic<bool> g_installed{false};

void say(const char* s) noexcept {
  const std::size_t n = std::strlen(s);
  // Nothing can be done if stderr is gone; the outputs are safe either way.
  if (::write(STDERR_FILENO, s, n) < 0) return;
}

void say_number(int v) noexcept {
  char buf[16];
  int i = 15;
  buf[i] = '\0';
  unsigned u = v < 0 ? 0u : static_cast<unsigned>(v);
  do {
    buf[--i] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u != 0 && i > 0);
  say(buf + i);
}

void zero_everything(Hal* hal) noexcept {
  (void)hal->write_zero();
  (void)hal->set_enable(false);
}

// The safe act, once per process; a second thread dying meanwhile waits for the first.
void safe_act(int sig) noexcept {
  int idle = 0;
  if (!g_state.compare_exchange_strong(idle, 1)) {
    const std::int64_t give_up = monotonic_ns() + 100'000'000;
    while (g_state.load() != 2 && monotonic_ns() < give_up) {
    }
    return;
  }
  Hal* hal = g_hal.load();
  if (hal != nullptr) {
    if (ControlCore* core = g_core.load()) core->raise_fault(FaultCode::kFatalSignal);
    zero_everything(hal);
    // A tick in flight on the loop thread may still write its command after the first zero;
    // the next tick sees the fault and writes 0 V itself. Two periods cover both.
    const std::int64_t until = monotonic_ns() + 2 * g_period_ns.load();
    while (monotonic_ns() < until) {
    }
    zero_everything(hal);
    g_runs.fetch_add(1);
  }
  if (g_has_socket.load()) (void)::unlink(g_socket_path);
  say("armctld: fatal signal ");
  say_number(sig);
  say(" (");
  say(sigabbrev_np(sig) != nullptr ? sigabbrev_np(sig) : "?");
  say(hal != nullptr ? "): outputs written to 0 V, amplifier disabled\n" : "): nothing armed\n");
  g_state.store(2);
}

void on_fatal_signal(int sig, siginfo_t* /*info*/, void* /*context*/) {
  const int saved_errno = errno;
  safe_act(sig);
  errno = saved_errno;
  // SA_RESETHAND restored the default action; raise it now (unblocked) so that the process
  // ends as the signal says, with a core dump where that is the default.
  sigset_t only;
  sigemptyset(&only);
  sigaddset(&only, sig);
  (void)pthread_sigmask(SIG_UNBLOCK, &only, nullptr);
  (void)raise(sig);
}

void on_terminate() {
  safe_act(SIGABRT);
  std::abort();  // the SIGABRT handler finds the act done and only re-raises
}

void install() noexcept {
  if (g_installed.exchange(true)) return;
  struct sigaction sa {};
  sa.sa_sigaction = on_fatal_signal;
  sa.sa_flags = SA_SIGINFO | SA_RESETHAND | SA_ONSTACK;
  sigfillset(&sa.sa_mask);  // nothing else interrupts the safe act
  for (const int s : kFatalSignals) (void)sigaction(s, &sa, nullptr);
  std::set_terminate(on_terminate);
}

}  // namespace

void arm_last_resort(Hal* hal, ControlCore* core, const char* socket_path,
                     std::int64_t period_ns) noexcept {
  install();
  g_has_socket.store(false);
  g_socket_path[0] = '\0';
  if (socket_path != nullptr && std::strlen(socket_path) < sizeof g_socket_path) {
    std::strncpy(g_socket_path, socket_path, sizeof g_socket_path - 1);
    g_has_socket.store(true);
  }
  g_period_ns.store(period_ns > 0 ? period_ns : 1'000'000);
  g_core.store(core);
  g_hal.store(hal);
}

void disarm_last_resort() noexcept {
  g_hal.store(nullptr);
  g_core.store(nullptr);
  g_has_socket.store(false);
}

void last_resort_alt_stack() noexcept {
#ifdef ARMCTL_SANITIZED
  // The sanitizers give each thread an alternate stack of their own and unmap it when the
  // thread ends: one of ours in its place would make that fail.
  return;
#endif
  // A fixed pool, not the heap: a thread's alternate stack lives as long as the process, and
  // nothing would free it. 64 KiB each: the handler needs little, the HAL's write a few frames.
  constexpr std::size_t kBytes = 64u << 10;
  constexpr int kStacks = 8;
  alignas(16) static char pool[kStacks][kBytes];
  static std::atomic<int> next{0};
  const int i = next.fetch_add(1);
  if (i >= kStacks) return;
  stack_t ss{};
  ss.ss_sp = pool[i];
  ss.ss_size = kBytes;
  (void)sigaltstack(&ss, nullptr);
}

int last_resort_runs() noexcept { return g_runs.load(); }

}  // namespace armctl
