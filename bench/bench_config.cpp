// Validation time of the shipped configurations (the reload path's cost off the loop thread).
#include <benchmark/benchmark.h>

#include <fstream>
#include <sstream>

#include "config/config.h"

namespace {

std::string read(const char* path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void BM_ValidateConfig(benchmark::State& state, const char* path) {
  const std::string text = read(path);
  for (auto _ : state) {
    armctl::ConfigResult r = armctl::parse_config(text, path);
    if (!r.config) state.SkipWithError("shipped config rejected");
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK_CAPTURE(BM_ValidateConfig, sim, ARMCTL_SOURCE_DIR "/config/sim.yaml")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ValidateConfig, rig, ARMCTL_SOURCE_DIR "/config/rig.yaml")
    ->Unit(benchmark::kMicrosecond);

}  // namespace
