# Generates the installed bench configuration from config/sim.yaml (cmake -P):
#   cmake -DIN=config/sim.yaml -DOUT=bench.yaml -P cmake/armctl-bench-config.cmake
# The bench under systemd is config/sim.yaml with the service's paths and the rig's start-up
# rule. Each edit must match exactly once, so a change of sim.yaml that moves one of these keys
# fails the build here instead of shipping a bench config that silently differs.
cmake_minimum_required(VERSION 3.25)
file(READ "${IN}" text)

# anchor: the start of the line (no ';' in it: MATCHALL returns a list); the rest of the line,
# comment included, is replaced too.
function(edit what anchor replacement)
  string(REGEX MATCHALL "${anchor}" hits "${text}")
  list(LENGTH hits n)
  if(NOT n EQUAL 1)
    message(FATAL_ERROR "${IN}: ${what}: expected one line starting '${anchor}', found ${n}")
  endif()
  string(REGEX REPLACE "${anchor}[^\n]*" "${replacement}" text "${text}")
  set(text "${text}" PARENT_SCOPE)
endfunction()

edit("header" "^# armctl bench configuration:"
  "# armctl bench configuration for the service (armctld.service + bench.conf drop-in).\n# Generated from config/sim.yaml by cmake/armctl-bench-config.cmake: the simulated arm, with the\n# service's socket and telemetry paths, and run.autostart false as on the rig (a start or a\n# watchdog restart comes up Ready at 0 V; `armctl start` moves). Edit and `systemctl reload`.")
edit("run.autostart" "\n  autostart: true"
  "\n  autostart: false       # the service never starts motion by itself; `armctl start` does")
edit("telemetry.path" "\n  path: \"\""
  "\n  path: /var/lib/armctl/telemetry.csv  # StateDirectory=armctl; the previous run: .csv.1")
edit("socket.path" "\n  path: /tmp/armctl-sim.sock"
  "\n  path: /run/armctl/armctl.sock  # RuntimeDirectory=armctl                      (restart-only)")
edit("socket.group" "\n  group: \"\""
  "\n  group: armctl              # members of this group may use armctl")
file(WRITE "${OUT}" "${text}")
