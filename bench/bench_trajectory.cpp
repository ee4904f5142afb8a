// Timing of the trajectory's calls in the tick (model/trajectory.h): at(t) and the contouring
// error against the sampled path (2048 points for a periodic kind, up to 4096 for a finite one).
//
// The tip is queried where the loop finds it: 1 mm off the reference, the reference moving on
// 1 ms per call, so that the closest block changes as it does in a run.
#include <benchmark/benchmark.h>

#include <cmath>

#include "model/trajectory.h"

namespace armctl {
namespace {

TrajectoryConfig bench_traj_config(TrajectoryKind kind) {
  TrajectoryConfig c;
  c.kind = kind;
  if (kind == TrajectoryKind::kFile) {
    // The paper's circle sampled every 10 ms for 60 s: a 4096-point path.
    const CircleTrajectory circle{CircleParams{}};
    for (int i = 0; i <= 6000; ++i) {
      TrajectorySample s;
      s.t_s = 0.01 * i;
      s.y = circle.at(s.t_s).y;
      c.file.samples.push_back(s);
    }
  }
  return c;
}

void BM_TrajectoryContouringError(benchmark::State& state, TrajectoryKind kind) {
  const Trajectory tr(bench_traj_config(kind), RigParams{});
  const double length_s = std::isfinite(tr.duration_s()) ? tr.duration_s() : tr.period_s();
  double t_s = 0.0;
  for (auto _ : state) {
    const Vec2 y = tr.at(t_s).y + Vec2(7e-4, -7e-4);  // ~1 mm off [m]
    benchmark::DoNotOptimize(tr.contouring_error(y));
    t_s += 1e-3;
    if (t_s >= length_s) t_s = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["path_points"] = static_cast<double>(tr.path().size());
}
BENCHMARK_CAPTURE(BM_TrajectoryContouringError, lemniscate, TrajectoryKind::kLemniscate);
BENCHMARK_CAPTURE(BM_TrajectoryContouringError, file, TrajectoryKind::kFile);

void BM_TrajectoryAt(benchmark::State& state, TrajectoryKind kind) {
  const Trajectory tr(bench_traj_config(kind), RigParams{});
  const double length_s = std::isfinite(tr.duration_s()) ? tr.duration_s() : tr.period_s();
  double t_s = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tr.at(t_s));
    t_s += 1e-3;
    if (t_s >= length_s) t_s = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_TrajectoryAt, circle, TrajectoryKind::kCircle);
BENCHMARK_CAPTURE(BM_TrajectoryAt, file, TrajectoryKind::kFile);

}  // namespace
}  // namespace armctl
