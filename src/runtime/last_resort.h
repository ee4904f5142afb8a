// The last safe act of a process that dies abnormally. The s626 holds its last voltage when
// nobody writes to it, so a crash, an abort or an uncaught exception must not leave the arm
// driven. Once armed, a handler for the fatal signals (SIGSEGV, SIGBUS, SIGFPE, SIGILL,
// SIGABRT, SIGSYS, SIGXCPU) and a std::terminate handler:
//   1. raise a kFatalSignal fault in the control core (so the loop's next tick writes 0 V
//      itself, whatever it was doing),
//   2. write 0 V through the HAL and disable the amplifier, wait two periods for a tick in
//      flight to finish, and do it again,
//   3. remove the control socket's file, write one line to stderr,
//   4. re-raise the signal with its default action (a core dump, the exit status systemd sees).
// Everything done in the handler is async-signal-safe: lock-free atomics, the HAL's real-time
// write_zero()/set_enable() (one ioctl on the rig, a store in the simulator), unlink(2),
// write(2), clock_gettime(2). SIGKILL cannot be caught: the service's ExecStopPost
// (armctld --zero-outputs) covers it.
#pragma once

#include <cstdint>

#include "hal/hal.h"

namespace armctl {

class ControlCore;

// Installs the handlers (first call only) and arms them with hal (and core, and the socket
// file to remove; either may be null). hal must outlive the arming (disarm first).
void arm_last_resort(Hal* hal, ControlCore* core, const char* socket_path,
                     std::int64_t period_ns) noexcept;
// After an orderly shutdown: the handlers stay but do nothing but re-raise.
void disarm_last_resort() noexcept;
// Gives the calling thread an alternate signal stack, so that a stack overflow still reaches
// the handler. Call on each thread that may crash (set-up time: it allocates).
void last_resort_alt_stack() noexcept;
// How many times the handler has run its safe act in this process (tests).
[[nodiscard]] int last_resort_runs() noexcept;

}  // namespace armctl
