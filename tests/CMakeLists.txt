find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests: one binary, every tests/unit/*.cpp, with the allocation counter linked in.
file(GLOB ARMCTL_UNIT_TESTS CONFIGURE_DEPENDS unit/*.cpp)
add_executable(armctl_unit_tests ${ARMCTL_UNIT_TESTS} support/alloc_counter.cpp)
target_include_directories(armctl_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(armctl_unit_tests PRIVATE armctl_app GTest::gtest GTest::gtest_main
  yaml-cpp)
target_compile_definitions(armctl_unit_tests PRIVATE
  ARMCTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The Comedi backend's logic runs against its fake device (tests/unit/test_comedi_*.cpp);
# those files compile to nothing when the backend is not built.
if(TARGET armctl_hal_comedi)
  target_link_libraries(armctl_unit_tests PRIVATE armctl_hal_comedi)
  target_compile_definitions(armctl_unit_tests PRIVATE ARMCTL_HAVE_COMEDI=1)
endif()
gtest_discover_tests(armctl_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# End-to-end tests drive the built programs as a user would.
file(GLOB ARMCTL_E2E_TESTS CONFIGURE_DEPENDS e2e/*.sh)
foreach(script ${ARMCTL_E2E_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME e2e_${name}
    COMMAND bash ${script} $<TARGET_FILE_DIR:armctl> ${PROJECT_SOURCE_DIR})
  # A script may ask for a longer timeout with a line "# ctest-timeout: SECONDS".
  file(STRINGS ${script} timeout_line REGEX "^# ctest-timeout: [0-9]+$")
  set(timeout 300)
  if(timeout_line)
    string(REGEX REPLACE "^# ctest-timeout: " "" timeout "${timeout_line}")
  endif()
  # Exit status 77: the environment cannot run the test (it says why); CTest shows it skipped.
  set_tests_properties(e2e_${name} PROPERTIES LABELS e2e TIMEOUT ${timeout} SKIP_RETURN_CODE 77)
endforeach()
