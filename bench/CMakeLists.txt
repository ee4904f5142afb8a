file(GLOB ARMCTL_BENCH_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(armctl_bench ${ARMCTL_BENCH_SOURCES})
target_link_libraries(armctl_bench PRIVATE armctl_runtime benchmark::benchmark)
target_compile_definitions(armctl_bench PRIVATE ARMCTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
