cmake_minimum_required(VERSION 3.25)
project(armctl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(COMEDI IMPORTED_TARGET comedilib)
  pkg_check_modules(SYSTEMD IMPORTED_TARGET libsystemd)
  # armctl scope's web server: Debian's cpp-httplib (a shared library, libcpp-httplib0.11).
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
endif()
option(ARMCTL_WITH_COMEDI "Build the Sensoray 626 / Comedi backend" ${COMEDI_FOUND})
option(ARMCTL_BUILD_TESTS "Build the tests" ON)
option(ARMCTL_BUILD_BENCH "Build the benchmarks" ON)
# The verification gates (sanitizer runs, lint, valgrind; see tests/CMakeLists.txt) are CTest
# tests of the main build; a sanitizer build does not register them again.
option(ARMCTL_GATES "Register the verification gates as CTest tests" ON)

# Unity builds compile several sources per translation unit: the heavy headers (Eigen, gtest,
# yaml-cpp, spdlog) are parsed once per batch, which halves the build and so CI's time.
# clang-tidy and cppcheck read a non-unity compile database (scripts/lint).
option(ARMCTL_UNITY_BUILD "Build with CMake unity builds" ON)
set(CMAKE_UNITY_BUILD ${ARMCTL_UNITY_BUILD})

set(ARMCTL_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# -DARMCTL_SANITIZE=address builds everything with AddressSanitizer, LeakSanitizer and
# UndefinedBehaviorSanitizer; =thread with ThreadSanitizer (scripts/sanitize runs the
# suite on both). Any report aborts or fails the process (no recovery). The daemon's allocation
# counter replaces malloc, which the sanitizers also do, so a sanitized armctld counts nothing
# and says so in its status (loop_allocations: null); it also skips mlockall, which cannot lock
# the sanitizers' shadow memory. -O1 -g1: a sanitized build is for finding bugs, not for speed,
# and it compiles faster.
set(ARMCTL_SANITIZE "" CACHE STRING "Sanitizers for the whole build: empty, address or thread")
if(ARMCTL_SANITIZE STREQUAL "address")
  set(ARMCTL_SANITIZER_FLAGS -fsanitize=address,undefined)
elseif(ARMCTL_SANITIZE STREQUAL "thread")
  # Without UBSan here: its vptr check probes memory through a pipe(), which TSan reports as
  # a race between any two threads (a false report). UBSan runs on the address build.
  set(ARMCTL_SANITIZER_FLAGS -fsanitize=thread)
elseif(NOT ARMCTL_SANITIZE STREQUAL "")
  message(FATAL_ERROR "ARMCTL_SANITIZE must be empty, address or thread, not ${ARMCTL_SANITIZE}")
endif()
if(ARMCTL_SANITIZER_FLAGS)
  add_compile_options(${ARMCTL_SANITIZER_FLAGS} -fno-sanitize-recover=all -fno-omit-frame-pointer
    -O1 -g1)
  add_link_options(${ARMCTL_SANITIZER_FLAGS})
  add_compile_definitions(ARMCTL_SANITIZED=1)
endif()

# ---- the rooms --------------------------------------------------------------------------------
# Each library is one room of docs/architecture.md. A room's headers are reached only through
# its include root, build/rooms/<target>/, which holds links to them under the names the code
# uses ("model/kinematics.h"); a target sees its own root and the roots of what it links, so a
# file that includes a room its target does not link fails to compile. scripts/check-layering
# checks the same graph from the sources (test layering).
#   model <- control <- config <- runtime <- {protocol, analysis, tuning} <- daemon, programs
#   model <- hal (the HAL interface, the sim backend, the comedi section) <- config
#   hal <- hal_comedi (the Comedi backend, only when libcomedi is found) <- daemon, comedi tools
set(ARMCTL_ROOMS ${PROJECT_BINARY_DIR}/rooms)
# armctl_room(TARGET NAME PATH [NAME PATH ...]): TARGET exports its root holding NAME -> PATH
# (a file or a folder, relative to the source tree) and gets the alias armctl::<room>.
function(armctl_room target)
  set(root ${ARMCTL_ROOMS}/${target})
  set(links ${ARGN})
  while(links)
    list(POP_FRONT links name path)
    get_filename_component(parent ${root}/${name} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    # A build directory from before a room's layout changed may hold a folder of links here.
    if(IS_DIRECTORY ${root}/${name} AND NOT IS_SYMLINK ${root}/${name})
      file(REMOVE_RECURSE ${root}/${name})
    endif()
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${path} ${root}/${name} SYMBOLIC)
  endwhile()
  string(REGEX REPLACE "^armctl_" "" room ${target})
  add_library(armctl::${room} ALIAS ${target})
  get_target_property(kind ${target} TYPE)
  if(kind STREQUAL "INTERFACE_LIBRARY")  # headers only: nothing of its own to compile
    target_include_directories(${target} INTERFACE $<BUILD_INTERFACE:${root}>)
  else()
    target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${root}>)
    target_compile_options(${target} PRIVATE ${ARMCTL_WARNINGS})
  endif()
endfunction()

# The bottom room every room may include: the descriptor owner and the other small pieces of
# plumbing no room should write again (signals taken as data, the monotonic clock, the JSON
# wrapper on nlohmann, UTF-8, the programs' guarded main, numbers as text: the shortest
# round-trip form and the one strict parse, split/trim).
add_library(armctl_base STATIC src/base/json.cpp src/base/stop_signals.cpp src/base/utf8.cpp
  src/base/numbers.cpp src/base/text.cpp)
armctl_room(armctl_base base src/base)
target_link_libraries(armctl_base PUBLIC nlohmann_json::nlohmann_json)

# The arm: kinematics, dynamics (43)-(47), Table 1, the reference (49). Eigen only.
add_library(armctl_model STATIC
  src/model/kinematics.cpp src/model/dynamics.cpp src/model/trajectory.cpp
  src/model/trajectory_kinds.cpp src/model/piecewise.cpp src/model/polyline.cpp
  src/model/min_jerk.cpp src/model/physical_theta.cpp)
armctl_room(armctl_model model src/model)
target_link_libraries(armctl_model PUBLIC armctl_base Eigen3::Eigen)

# The controllers (55)-(58) with filter (15)-(16) and kinematic loop (17)-(18). Never the HAL.
add_library(armctl_control STATIC
  src/control/controller.cpp src/control/synthetic_velocity.cpp src/control/inverse_dynamics.cpp)
armctl_room(armctl_control control src/control)
target_link_libraries(armctl_control PUBLIC armctl_model)

# The HAL interface, the simulated plant (43)-(48) and its config section, and the Comedi
# backend's config section (plain data, so that config needs no libcomedi).
add_library(armctl_hal STATIC hal/hal.cpp hal/sim/sim_plant.cpp hal/sim/sim_config.cpp
                              hal/sim/unmodeled.cpp)
armctl_room(armctl_hal hal/hal.h hal/hal.h hal/errors.h hal/errors.h hal/comedi_config.h hal/comedi_config.h hal/sim hal/sim)
target_link_libraries(armctl_hal PUBLIC armctl_model)

# The validated configuration (YAML -> Config) by its schema (config/schema.h: the keys, checks,
# reload classes and the README's table), and the bounded reader of input files.
add_library(armctl_config STATIC
  src/config/config.cpp src/config/config_checks.cpp src/config/config_custom.cpp
  src/config/config_reference.cpp src/config/input_file.cpp src/config/output_file.cpp
  src/config/read_as.cpp src/config/feasibility.cpp src/config/gain_stability.cpp
  src/config/theta_checks.cpp src/config/trajectory_file.cpp src/config/yaml_merge.cpp)
armctl_room(armctl_config config src/config)
target_link_libraries(armctl_config PUBLIC armctl_control armctl_hal PRIVATE yaml-cpp)

# The real-time core: ControlCore (the tick), the periodic loop, real-time set-up, telemetry
# (ring, writer, black box), the offline simulation.
add_library(armctl_runtime STATIC
  src/runtime/control_core.cpp src/runtime/cpu_sets.cpp src/runtime/last_resort.cpp
  src/runtime/start_refusal.cpp src/runtime/tick_record.cpp
  src/runtime/offline_sim.cpp src/runtime/periodic_loop.cpp src/runtime/rt_setup.cpp
  src/runtime/telemetry_csv.cpp src/runtime/telemetry_writer.cpp src/runtime/motion.cpp
  src/runtime/hold_window.cpp src/runtime/frozen_encoder.cpp src/runtime/timing_json.cpp)
armctl_room(armctl_runtime runtime src/runtime)
target_link_libraries(armctl_runtime PUBLIC armctl_config armctl_control armctl_hal
  Threads::Threads)

if(ARMCTL_WITH_COMEDI)
  # The Sensoray 626 / Comedi backend (libcomedi), and the plant emulator that closes the loop
  # through a comedi_test device.
  add_library(armctl_hal_comedi STATIC
    hal/comedi/comedi_codec.cpp hal/comedi/comedi_device.cpp hal/comedi/comedi_hal.cpp
    hal/comedi/plant_emulator.cpp hal/comedi/comedi_probe.cpp)
  armctl_room(armctl_hal_comedi hal/comedi hal/comedi)
  target_link_libraries(armctl_hal_comedi PUBLIC armctl_hal PRIVATE PkgConfig::COMEDI)
  if(ARMCTL_BUILD_TESTS)
    # The backend's device in memory, for the unit tests only (the same room, the same include
    # name "hal/comedi/fake_comedi_device.h"); no program links it.
    add_library(armctl_hal_comedi_fake STATIC hal/comedi/fake_comedi_device.cpp)
    target_link_libraries(armctl_hal_comedi_fake PUBLIC armctl_hal_comedi)
    target_compile_options(armctl_hal_comedi_fake PRIVATE ${ARMCTL_WARNINGS})
  endif()
endif()

# The control protocol, the one part both programs share: request framing and parsing (on
# nlohmann's SAX parser, through base/json.h) and the clients' half: their request lines and the
# reader of a reply. Reads runtime's telemetry column table for the names a subscription may
# ask for.
add_library(armctl_protocol STATIC src/protocol/protocol.cpp src/protocol/client_messages.cpp)
armctl_room(armctl_protocol protocol src/protocol)
target_link_libraries(armctl_protocol PUBLIC armctl_runtime)

# Analysis of runs: telemetry reading, run metrics, the report's figures and text.
add_library(armctl_analysis STATIC
  src/analysis/telemetry_read.cpp src/analysis/run_metrics.cpp src/analysis/report_figures.cpp
  src/analysis/report_text.cpp)
armctl_room(armctl_analysis analysis src/analysis)
target_link_libraries(armctl_analysis PUBLIC armctl_runtime)

# Gain tuning: the gain space, evaluation on the simulated rig, ranking, the YAML fragment and
# merge. Throws its own TuneError.
add_library(armctl_tuning STATIC
  src/tuning/gain_space.cpp src/tuning/evaluation.cpp src/tuning/gains_yaml.cpp)
armctl_room(armctl_tuning tuning src/tuning)
target_link_libraries(armctl_tuning PUBLIC armctl_runtime PRIVATE yaml-cpp)

# Identification of theta from telemetry: the regressor of (43)-(47), zero-phase filtering, the
# weighted least squares with its standard errors, excitation design, validation against a run,
# and the theta fragment (YAML) with its merge into a configuration.
add_library(armctl_identification STATIC
  src/identification/regressor.cpp src/identification/zero_phase.cpp
  src/identification/dataset.cpp src/identification/fit.cpp
  src/identification/excitation.cpp src/identification/validation.cpp
  src/identification/theta_fragment.cpp src/identification/residual_columns.cpp
  src/identification/residual_check.cpp)
armctl_room(armctl_identification identification src/identification)
target_link_libraries(armctl_identification PUBLIC armctl_runtime armctl_analysis PRIVATE yaml-cpp)

# Command-line parsing for every program, on CLI11 (UsageError, exit status 2).
add_library(armctl_cli STATIC src/cli/cli.cpp src/cli/socket_flags.cpp)
armctl_room(armctl_cli cli src/cli)
target_link_libraries(armctl_cli PUBLIC armctl_config CLI11::CLI11)

# The control socket's client side: which socket, connecting, the one connection every client
# talks through (a request line out, lines back under one bound).
add_library(armctl_client STATIC src/client/control_socket.cpp src/client/control_client.cpp)
armctl_room(armctl_client client src/client)
target_link_libraries(armctl_client PUBLIC armctl_cli)

# The web scope: its HTTP front (request bounds, per-user caps), the page's security, the link
# to the daemon and the gains editor, on Debian's cpp-httplib.
add_library(armctl_scope STATIC
  src/scope/scope_frames.cpp src/scope/scope_front.cpp src/scope/scope_gains.cpp
  src/scope/scope_link.cpp src/scope/scope_security.cpp src/scope/scope_server.cpp)
armctl_room(armctl_scope scope src/scope)
target_link_libraries(armctl_scope PUBLIC armctl_client armctl_protocol armctl_tuning
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)

# ---- the programs ----------------------------------------------------------------------------
# armctl's subcommands (client, stream, simulate, report, tune, identify, scope), a library so
# that the unit tests reach them; the program is its main().
include(GNUInstallDirs)
add_library(armctl_commands STATIC
  src/commands/client_cmd.cpp src/commands/simulate_cmd.cpp src/commands/report_cmd.cpp
  src/commands/stream_cmd.cpp src/commands/stream_datagram.cpp src/commands/tune_cmd.cpp
  src/commands/identify_cmd.cpp src/commands/scope_cmd.cpp)
armctl_room(armctl_commands commands src/commands)
target_link_libraries(armctl_commands PUBLIC armctl_cli
  PRIVATE armctl_client armctl_scope armctl_protocol armctl_analysis armctl_tuning
  armctl_identification armctl_runtime nlohmann_json::nlohmann_json)
# Where `armctl scope` finds its page (share/scope: index.html, scope.js, scope.css): the
# source tree's when run from a build, else the installed copy.
target_compile_definitions(armctl_commands PRIVATE
  ARMCTL_SCOPE_SOURCE_PAGE_DIR="${PROJECT_SOURCE_DIR}/share/scope"
  ARMCTL_SCOPE_INSTALLED_PAGE_DIR="${CMAKE_INSTALL_FULL_DATADIR}/armctl/scope")
# Where `armctl compare` finds the bench config when --config is not given: the source tree's
# when run from a build, else the installed copy.
target_compile_definitions(armctl_commands PRIVATE
  ARMCTL_DEFAULT_SIM_CONFIG="${PROJECT_SOURCE_DIR}/config/sim.yaml"
  ARMCTL_INSTALLED_SIM_CONFIG="${CMAKE_INSTALL_FULL_DATADIR}/armctl/sim.yaml")

add_executable(armctl src/programs/armctl/main.cpp)
target_link_libraries(armctl PRIVATE armctl_commands)
target_compile_options(armctl PRIVATE ${ARMCTL_WARNINGS})

# The allocation counter interposes malloc for the whole process: an object library, so that
# only the programs that want it (armctld, the unit tests) get it.
add_library(armctl_alloc_hook OBJECT src/runtime/alloc/alloc_hook.cpp)
armctl_room(armctl_alloc_hook runtime/alloc/alloc_hook.h src/runtime/alloc/alloc_hook.h)

# The daemon's pieces (supervisor, control server, peer access, backends) as a library, so
# that the unit tests reach them; armctld is its main() and the allocation hook.
add_library(armctl_daemon STATIC
  src/daemon/backends.cpp src/daemon/commands.cpp src/daemon/config_watch.cpp
  src/daemon/control_server.cpp src/daemon/daemon.cpp src/daemon/daemon_files.cpp
  src/daemon/daemon_requests.cpp src/daemon/stream_server.cpp
  src/daemon/daemon_log.cpp src/daemon/loop_events.cpp src/daemon/loop_thread.cpp
  src/daemon/peer_access.cpp src/daemon/reload.cpp src/daemon/run_text.cpp
  src/daemon/signals.cpp src/daemon/status.cpp)
armctl_room(armctl_daemon daemon src/daemon)
target_link_libraries(armctl_daemon PUBLIC armctl_protocol armctl_runtime
  PRIVATE armctl_alloc_hook spdlog::spdlog)
if(SYSTEMD_FOUND)
  target_link_libraries(armctl_daemon PRIVATE PkgConfig::SYSTEMD)
  target_compile_definitions(armctl_daemon PRIVATE ARMCTL_HAVE_SYSTEMD=1)
endif()
if(TARGET armctl_hal_comedi)
  target_link_libraries(armctl_daemon PRIVATE armctl_hal_comedi)
  target_compile_definitions(armctl_daemon PRIVATE ARMCTL_HAVE_COMEDI=1)
endif()
add_executable(armctld src/programs/armctld/main.cpp)
target_link_libraries(armctld PRIVATE armctl_alloc_hook armctl_daemon armctl_cli)
target_compile_options(armctld PRIVATE ${ARMCTL_WARNINGS})

# Extra targets kept in their own files (the Comedi test tools; install rules and packaging).
include(cmake/Comedi.cmake OPTIONAL)
include(cmake/Packaging.cmake OPTIONAL)

# What each room's target links, for scripts/check-layering --build (test e2e_layering): its
# rooms list and these include roots must agree. One line a target: name|direct|public links.
set(ARMCTL_ROOM_LINKS "")
foreach(target armctl_base armctl_model armctl_control armctl_hal armctl_hal_comedi
    armctl_hal_comedi_fake armctl_config armctl_runtime armctl_alloc_hook armctl_protocol
    armctl_analysis armctl_tuning armctl_identification armctl_cli armctl_client armctl_scope
    armctl_commands armctl_daemon armctl armctld armctl-comedi armctl-plant-emulator)
  if(TARGET ${target})
    get_target_property(direct ${target} LINK_LIBRARIES)
    get_target_property(public ${target} INTERFACE_LINK_LIBRARIES)
    string(APPEND ARMCTL_ROOM_LINKS "${target}|${direct}|${public}\n")
  endif()
endforeach()
file(WRITE ${ARMCTL_ROOMS}/links.txt "${ARMCTL_ROOM_LINKS}")

# The fuzz targets are built by scripts/fuzz with clang's libFuzzer; this never-built object
# library only puts them in the compile database, so that scripts/lint checks them too.
option(ARMCTL_FUZZ_OBJECTS "List the fuzz targets in the compile database (for lint)" OFF)
if(ARMCTL_FUZZ_OBJECTS)
  file(GLOB ARMCTL_FUZZ_SOURCES CONFIGURE_DEPENDS tests/fuzz/*.cpp)
  add_library(armctl_fuzz_lint OBJECT EXCLUDE_FROM_ALL ${ARMCTL_FUZZ_SOURCES})
  target_include_directories(armctl_fuzz_lint PRIVATE tests)
  # Each target defines libFuzzer's entry point: one translation unit each.
  set_target_properties(armctl_fuzz_lint PROPERTIES UNITY_BUILD OFF)
  target_link_libraries(armctl_fuzz_lint PRIVATE armctl_protocol armctl_analysis
    armctl_identification yaml-cpp)
endif()

if(ARMCTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARMCTL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
