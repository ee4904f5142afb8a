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
find_package(Threads REQUIRED)
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(COMEDI IMPORTED_TARGET comedilib)
  pkg_check_modules(SYSTEMD IMPORTED_TARGET libsystemd)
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

# model <- control <- runtime <- app; model <- hal <- app. Controllers never see the HAL.
add_library(armctl_model STATIC
  src/model/kinematics.cpp src/model/dynamics.cpp src/model/trajectory.cpp)
target_include_directories(armctl_model PUBLIC src)
target_link_libraries(armctl_model PUBLIC Eigen3::Eigen)
target_compile_options(armctl_model PRIVATE ${ARMCTL_WARNINGS})

add_library(armctl_control STATIC
  src/control/controller.cpp src/control/synthetic_velocity.cpp src/control/inverse_dynamics.cpp)
target_link_libraries(armctl_control PUBLIC armctl_model)
target_compile_options(armctl_control PRIVATE ${ARMCTL_WARNINGS})

add_library(armctl_config STATIC src/config/config.cpp src/config/input_file.cpp)
target_link_libraries(armctl_config PUBLIC armctl_control PRIVATE yaml-cpp)
target_compile_options(armctl_config PRIVATE ${ARMCTL_WARNINGS})

add_library(armctl_hal STATIC hal/hal.cpp hal/sim/sim_plant.cpp)
target_include_directories(armctl_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(armctl_hal PUBLIC armctl_model)
target_compile_options(armctl_hal PRIVATE ${ARMCTL_WARNINGS})

file(GLOB ARMCTL_RUNTIME_SOURCES CONFIGURE_DEPENDS src/runtime/*.cpp)
add_library(armctl_runtime STATIC ${ARMCTL_RUNTIME_SOURCES})
target_link_libraries(armctl_runtime PUBLIC armctl_config armctl_control armctl_hal
  Threads::Threads)
target_compile_options(armctl_runtime PRIVATE ${ARMCTL_WARNINGS})

if(ARMCTL_WITH_COMEDI)
  file(GLOB ARMCTL_COMEDI_SOURCES CONFIGURE_DEPENDS hal/comedi/*.cpp)
  if(ARMCTL_COMEDI_SOURCES)
    add_library(armctl_hal_comedi STATIC ${ARMCTL_COMEDI_SOURCES})
    target_link_libraries(armctl_hal_comedi PUBLIC armctl_hal armctl_config PRIVATE PkgConfig::COMEDI)
    target_compile_options(armctl_hal_comedi PRIVATE ${ARMCTL_WARNINGS})
  endif()
endif()

# Shared pieces of the two programs (CLI parsing, JSON text, the control protocol).
file(GLOB ARMCTL_APP_SOURCES CONFIGURE_DEPENDS src/app/common/*.cpp)
add_library(armctl_app STATIC ${ARMCTL_APP_SOURCES})
target_include_directories(armctl_app PUBLIC src)
target_link_libraries(armctl_app PUBLIC armctl_runtime PRIVATE yaml-cpp)
# Where `armctl compare` finds the bench config when --config is not given: the source tree's
# when run from a build, else the installed copy.
include(GNUInstallDirs)
target_compile_definitions(armctl_app PRIVATE
  ARMCTL_DEFAULT_SIM_CONFIG="${PROJECT_SOURCE_DIR}/config/sim.yaml"
  ARMCTL_INSTALLED_SIM_CONFIG="${CMAKE_INSTALL_FULL_DATADIR}/armctl/sim.yaml")
target_compile_options(armctl_app PRIVATE ${ARMCTL_WARNINGS})

add_executable(armctl src/app/armctl_main.cpp)
target_link_libraries(armctl PRIVATE armctl_app)
target_compile_options(armctl PRIVATE ${ARMCTL_WARNINGS})

# The allocation counter interposes malloc for the whole process: an object library, so that
# only the programs that want it (armctld, the unit tests) get it.
add_library(armctl_alloc_hook OBJECT src/runtime/alloc/alloc_hook.cpp)
target_include_directories(armctl_alloc_hook PUBLIC src)
target_compile_options(armctl_alloc_hook PRIVATE ${ARMCTL_WARNINGS})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/app/armctld_main.cpp)
  # The daemon's pieces (supervisor, control server, backends) as a library, so that the unit
  # tests reach them; armctld is its main() and the allocation hook.
  file(GLOB ARMCTL_DAEMON_SOURCES CONFIGURE_DEPENDS src/app/daemon/*.cpp)
  add_library(armctl_daemon STATIC ${ARMCTL_DAEMON_SOURCES})
  target_link_libraries(armctl_daemon PUBLIC armctl_app spdlog::spdlog)
  if(SYSTEMD_FOUND)
    target_link_libraries(armctl_daemon PRIVATE PkgConfig::SYSTEMD)
    target_compile_definitions(armctl_daemon PRIVATE ARMCTL_HAVE_SYSTEMD=1)
  endif()
  if(TARGET armctl_hal_comedi)
    target_link_libraries(armctl_daemon PUBLIC armctl_hal_comedi)
    target_compile_definitions(armctl_daemon PRIVATE ARMCTL_HAVE_COMEDI=1)
  endif()
  target_compile_options(armctl_daemon PRIVATE ${ARMCTL_WARNINGS})
  add_executable(armctld src/app/armctld_main.cpp)
  target_link_libraries(armctld PRIVATE armctl_alloc_hook armctl_daemon)
  target_compile_options(armctld PRIVATE ${ARMCTL_WARNINGS})
endif()

# Extra targets kept in their own files (the Comedi test tools; install rules and packaging).
include(cmake/Comedi.cmake OPTIONAL)
include(cmake/Packaging.cmake OPTIONAL)

# The fuzz targets are built by scripts/fuzz with clang's libFuzzer; this never-built object
# library only puts them in the compile database, so that scripts/lint checks them too.
option(ARMCTL_FUZZ_OBJECTS "List the fuzz targets in the compile database (for lint)" OFF)
if(ARMCTL_FUZZ_OBJECTS)
  file(GLOB ARMCTL_FUZZ_SOURCES CONFIGURE_DEPENDS tests/fuzz/*.cpp)
  add_library(armctl_fuzz_lint OBJECT EXCLUDE_FROM_ALL ${ARMCTL_FUZZ_SOURCES})
  target_include_directories(armctl_fuzz_lint PRIVATE tests)
  target_link_libraries(armctl_fuzz_lint PRIVATE armctl_app yaml-cpp)
endif()

if(ARMCTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARMCTL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
