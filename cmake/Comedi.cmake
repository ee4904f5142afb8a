# The Comedi backend's tools and its test against the real comedi_test kernel driver under QEMU.
# Included from the top-level CMakeLists.txt; does nothing when the backend is not built.
if(NOT TARGET armctl_hal_comedi)
  return()
endif()

# The simulated arm behind a comedi_test device (closes the loop through the kernel driver).
add_executable(armctl-plant-emulator src/programs/comedi/plant_emulator_main.cpp)
target_link_libraries(armctl-plant-emulator PRIVATE armctl_hal_comedi armctl_cli)
target_compile_options(armctl-plant-emulator PRIVATE ${ARMCTL_WARNINGS})

# info / read / write / watch: wiring and counts-per-revolution checks on the rig.
add_executable(armctl-comedi src/programs/comedi/comedi_tool_main.cpp)
target_link_libraries(armctl-comedi PRIVATE armctl_hal_comedi armctl_cli)
target_compile_options(armctl-comedi PRIVATE ${ARMCTL_WARNINGS})

if(ARMCTL_BUILD_TESTS AND TARGET armctld)
  # enable_testing() comes later in the top-level file; calling it here too is harmless and
  # makes this add_test() count wherever the include sits.
  enable_testing()
  # Boots Debian's kernel under QEMU (TCG), loads comedi + comedi_test and runs the daemon, the
  # plant emulator and the set-up error cases against /dev/comedi0. Fetches qemu-system-x86,
  # busybox-static and the kernel package through apt on first use (cached afterwards); exits 77
  # (skipped) when they cannot be had.
  add_test(NAME comedi_qemu
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/qemu-comedi-test
      --bin-dir $<TARGET_FILE_DIR:armctld> --source-dir ${PROJECT_SOURCE_DIR})
  set_tests_properties(comedi_qemu PROPERTIES
    LABELS "e2e;comedi;qemu;no-sanitize" TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()
