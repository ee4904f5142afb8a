find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests: one binary, every tests/unit/<room>/*.cpp (a folder for each room), with the
# daemon's allocation hook linked in.
file(GLOB_RECURSE ARMCTL_UNIT_TESTS CONFIGURE_DEPENDS unit/*.cpp)
# fuzz/fuzz_targets.cpp: the fuzz targets' contracts, which the unit suite replays over the seed
# corpus and the regression inputs (scripts/fuzz builds the same file into the fuzzers).
add_executable(armctl_unit_tests ${ARMCTL_UNIT_TESTS} fuzz/fuzz_targets.cpp)
target_include_directories(armctl_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(armctl_unit_tests PRIVATE armctl_alloc_hook armctl_commands armctl_daemon
  armctl_scope armctl_client
  armctl_protocol armctl_analysis armctl_tuning armctl_identification
  GTest::gtest GTest::gtest_main yaml-cpp spdlog::spdlog)
target_compile_definitions(armctl_unit_tests PRIVATE
  ARMCTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The Comedi backend's logic runs against its fake device (tests/unit/hal_comedi/), a library
# only the unit tests link; those files compile to nothing when the backend is not built.
if(TARGET armctl_hal_comedi)
  target_link_libraries(armctl_unit_tests PRIVATE armctl_hal_comedi armctl_hal_comedi_fake)
  target_compile_definitions(armctl_unit_tests PRIVATE ARMCTL_HAVE_COMEDI=1)
endif()
# One CTest entry per test, but the Identification* tests run as one: they share one designed
# excitation and its simulated 62 s fit (test_identification.cpp), which would otherwise be
# made again in each test's process (4x the time, 10x under the sanitizers).
gtest_discover_tests(armctl_unit_tests TEST_FILTER "-Identification*"
  PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
# no-tsan: they start no thread (design, simulation and fit run on the caller's), so
# ThreadSanitizer has nothing to look at, and took 173 s of its gate on them.
add_test(NAME unit_identification COMMAND armctl_unit_tests "--gtest_filter=Identification*")
set_tests_properties(unit_identification PROPERTIES LABELS "unit;no-tsan" TIMEOUT 900)

# End-to-end tests drive the built programs as a user would. Header lines of a script:
#   "# ctest-timeout: SECONDS"   a longer timeout than 300 s;
#   "# ctest-labels: L1 L2"      more labels (no-sanitize: not run on the sanitizer builds);
#   "# ctest-run-serial[: why]"  never beside another test (it loads the machine, or measures).
file(GLOB ARMCTL_E2E_TESTS CONFIGURE_DEPENDS e2e/*.sh)
foreach(script ${ARMCTL_E2E_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME e2e_${name}
    COMMAND bash ${script} $<TARGET_FILE_DIR:armctl> ${PROJECT_SOURCE_DIR})
  file(STRINGS ${script} timeout_line REGEX "^# ctest-timeout: [0-9]+$")
  set(timeout 300)
  if(timeout_line)
    string(REGEX REPLACE "^# ctest-timeout: " "" timeout "${timeout_line}")
  endif()
  set(labels e2e)
  file(STRINGS ${script} labels_line REGEX "^# ctest-labels: [a-z0-9 -]+$")
  if(labels_line)
    string(REGEX REPLACE "^# ctest-labels: " "" extra "${labels_line}")
    separate_arguments(extra)
    list(APPEND labels ${extra})
  endif()
  # Exit status 77: the environment cannot run the test (it says why); CTest shows it skipped.
  set_tests_properties(e2e_${name} PROPERTIES LABELS "${labels}" TIMEOUT ${timeout}
    SKIP_RETURN_CODE 77)
  file(STRINGS ${script} serial_line REGEX "^# ctest-run-serial(:.*)?$")
  if(serial_line)
    set_tests_properties(e2e_${name} PROPERTIES RUN_SERIAL TRUE)
  endif()
endforeach()

# The verification gates (README, "Verification"): static analysis, the suite on two sanitizer
# builds, and the offline simulation under valgrind. Each script fails on any finding.
if(ARMCTL_GATES)
  add_test(NAME gate_lint COMMAND ${PROJECT_SOURCE_DIR}/scripts/lint)
  add_test(NAME gate_sanitize_address COMMAND ${PROJECT_SOURCE_DIR}/scripts/sanitize address)
  add_test(NAME gate_sanitize_thread COMMAND ${PROJECT_SOURCE_DIR}/scripts/sanitize thread)
  add_test(NAME gate_valgrind COMMAND ${PROJECT_SOURCE_DIR}/scripts/valgrind-sim)
  # TIMEOUT guards against a hang: a sanitizer gate builds the tree and runs the suite 2-10x
  # slower, beside the other gate: a slow or loaded 2-core machine can need more than 25 min.
  set_tests_properties(gate_lint gate_sanitize_address gate_sanitize_thread gate_valgrind
    PROPERTIES LABELS gate TIMEOUT 3600 ENVIRONMENT "BUILD_DIR=${PROJECT_BINARY_DIR}")
  # The long, CPU-bound gates first (CTest starts the costliest first when it has no timings
  # yet), so that the tests that mostly wait on a running daemon fill the other CPU meanwhile.
  set_tests_properties(gate_sanitize_address gate_sanitize_thread PROPERTIES COST 1000)
  set_tests_properties(gate_lint PROPERTIES COST 900)
endif()
