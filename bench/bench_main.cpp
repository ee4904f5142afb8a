// Timing of the real-time path and of the offline simulation.
//
// Floors (issues): controller step() <= 300 ns median for both controllers; a 10 s closed-loop
// simulation in <= 20 ms, i.e. a real-time factor >= 500. Run with
//   scripts/bench            (= armctl_bench --benchmark_repetitions=5
//                               --benchmark_report_aggregates_only=true, medians summarised)
//
// The controllers are fed the encoder readings [rad] of a recorded closed-loop run of the bench
// twin (config/sim.yaml), sample k at t = k T, so every step sees a moving, quantised q and the
// integrator, filter and Euler-difference states evolve as they do on the rig. A constant q
// would let branch predictors and the trigonometric fast paths flatter the figures.
#include <benchmark/benchmark.h>
#include <time.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "control/inverse_dynamics.h"
#include "control/synthetic_velocity.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "runtime/tick_record.h"

namespace armctl {
namespace {

constexpr double kSimDuration_s = 10.0;  // the offline run the 20 ms floor is stated for [s]

// The bench configuration, loaded once; null (and the errors kept) if it does not load.
const ConfigResult& bench_config() {
  static const ConfigResult result = load_config(ARMCTL_SOURCE_DIR "/config/sim.yaml");
  return result;
}

bool get_config(benchmark::State& state, Config& out, ControllerKind kind) {
  const ConfigResult& r = bench_config();
  if (!r.config) {
    std::string msg = "config/sim.yaml does not load";
    for (const std::string& e : r.errors) msg += "; " + e;
    state.SkipWithError(msg.c_str());
    return false;
  }
  out = *r.config;
  out.controller.type = kind;
  return true;
}

// One closed-loop run of the bench twin: what the encoders read [rad] and what was written to
// the D/A [V] at each tick k = 0..N (t = k T).
struct Recording {
  std::vector<Vec2> q;
  std::vector<Vec2> u;
  bool ok = false;
};

Recording record_closed_loop(const Config& cfg) {
  Recording rec;
  SimHal hal(sim_plant_params(cfg.plant, cfg.loop.period_s));
  ControlCore core(cfg, hal);
  core.prime();
  core.command(Command::kStart);
  const auto n = static_cast<std::uint64_t>(std::llround(kSimDuration_s / cfg.loop.period_s));
  rec.q.reserve(n + 1);
  rec.u.reserve(n + 1);
  TickRecord tr;
  for (std::uint64_t k = 0; k <= n; ++k) {
    core.tick(k, tr);
    if (tr.state != LoopState::kRunning) return rec;
    rec.q.emplace_back(tr.q[0], tr.q[1]);
    rec.u.emplace_back(tr.u[0], tr.u[1]);
  }
  rec.ok = true;
  return rec;
}

const Recording& recording(ControllerKind kind) {
  const auto make = [](ControllerKind k) {
    Recording r;
    const ConfigResult& cr = bench_config();
    if (!cr.config) return r;
    Config cfg = *cr.config;
    cfg.controller.type = k;
    return record_closed_loop(cfg);
  };
  static const Recording sv = make(ControllerKind::kSyntheticVelocity);
  static const Recording id = make(ControllerKind::kInverseDynamics);
  return kind == ControllerKind::kSyntheticVelocity ? sv : id;
}

bool get_recording(benchmark::State& state, ControllerKind kind, const Recording*& out) {
  out = &recording(kind);
  if (!out->ok) {
    state.SkipWithError("the recorded closed-loop run faulted or the config did not load");
    return false;
  }
  return true;
}

// Controller::step() along the recorded run. Past the end it resets and starts again at t = 0
// (once per 10 001 steps, inside the timing: < 0.01 % of it).
template <typename Controller, typename Gains>
void run_controller_step(benchmark::State& state, ControllerKind kind, const Gains& gains) {
  Config cfg;
  const Recording* rec = nullptr;
  if (!get_config(state, cfg, kind) || !get_recording(state, kind, rec)) return;
  Controller ctl(cfg.model, gains(cfg), cfg.loop.period_s);
  // The reference is evaluated inside the timing, as the controllers did before they took it
  // as an input (comparable figures).
  const CircleTrajectory circle(cfg.trajectory.circle());
  const std::size_t n = rec->q.size();
  const double period_s = cfg.loop.period_s;
  ControlInput in;
  in.q = rec->q[0];
  in.ref = circle.at(0.0);
  ctl.reset(in);
  ControlOutput out;
  std::size_t i = 0;
  std::uint64_t not_ok = 0;
  for (auto _ : state) {
    in.ref = circle.at(static_cast<double>(i) * period_s);
    in.q = rec->q[i];
    ctl.step(in, out);
    benchmark::DoNotOptimize(out);
    not_ok += out.ok ? 0 : 1;
    if (++i == n) {
      i = 0;
      in.ref = circle.at(0.0);
      in.q = rec->q[0];
      ctl.reset(in);
    }
  }
  if (not_ok != 0) state.SkipWithError("step() reported !ok along the recorded run");
  state.SetItemsProcessed(state.iterations());
}

void BM_SyntheticVelocityStep(benchmark::State& state) {
  run_controller_step<SyntheticVelocityController>(
      state, ControllerKind::kSyntheticVelocity,
      [](const Config& c) { return c.controller.synthetic_velocity; });
}
BENCHMARK(BM_SyntheticVelocityStep);

void BM_InverseDynamicsStep(benchmark::State& state) {
  run_controller_step<InverseDynamicsController>(
      state, ControllerKind::kInverseDynamics,
      [](const Config& c) { return c.controller.inverse_dynamics; });
}
BENCHMARK(BM_InverseDynamicsStep);

// SimPlant::step: one 1 ms sample (config substeps, 10 RK4 steps by default) with the recorded
// u replayed. The plant is deterministic, so replaying from q(0) reproduces the recorded motion;
// past the end the state is set back to q(0) and the replay starts again.
void sim_plant_step(benchmark::State& state, const UnmodeledParams& unmodeled) {
  Config cfg;
  const Recording* rec = nullptr;
  if (!get_config(state, cfg, ControllerKind::kSyntheticVelocity) ||
      !get_recording(state, ControllerKind::kSyntheticVelocity, rec)) {
    return;
  }
  SimPlantParams p = sim_plant_params(cfg.plant, cfg.loop.period_s);
  p.unmodeled = unmodeled;
  SimPlant plant(p);
  const std::size_t n = rec->u.size();
  std::size_t i = 0;
  for (auto _ : state) {
    plant.step(rec->u[i]);
    benchmark::DoNotOptimize(plant.q());
    benchmark::DoNotOptimize(plant.qdot());
    if (++i == n) {
      i = 0;
      plant.set_state(p.q0_rad, p.qdot0_rad_s);
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["substeps"] = p.substeps;
}
void BM_SimPlantStep(benchmark::State& state) { sim_plant_step(state, UnmodeledParams{}); }
BENCHMARK(BM_SimPlantStep);

// The same with every plant.unmodeled effect on (docs/bench.md): stick/slip friction, cogging,
// the amplifier's lag, a 14-bit D/A and one period of output delay.
void BM_SimPlantStepUnmodeled(benchmark::State& state) {
  UnmodeledParams u;
  u.static_friction_V = {0.3, 0.2};
  u.stribeck_velocity_rad_s = {0.02, 0.02};
  u.cogging_V = {0.05, 0.03};
  u.cogging_cycles_per_rev = {24, 24};
  u.amplifier_bandwidth_hz = {1000.0, 1000.0};
  u.dac_bits = 14;
  u.output_delay_ticks = 1;
  sim_plant_step(state, u);
}
BENCHMARK(BM_SimPlantStepUnmodeled);

// The realistic bench's preset: config/bench-realistic.yaml's plant.unmodeled.
const ConfigResult& preset_config() {
  static const ConfigResult result = load_config(ARMCTL_SOURCE_DIR "/config/bench-realistic.yaml");
  return result;
}
void BM_SimPlantStepPreset(benchmark::State& state) {
  if (!preset_config().config) {
    state.SkipWithError("config/bench-realistic.yaml does not load");
    return;
  }
  sim_plant_step(state, unmodeled_params(preset_config().config->plant.unmodeled));
}
BENCHMARK(BM_SimPlantStepPreset);

// ControlCore::tick on SimHal: read, checks, controller, safety, write (which advances the plant
// one sample), record; the whole tick of the daemon, closed loop, Running throughout.
void BM_ControlCoreTick(benchmark::State& state, ControllerKind kind, bool preset = false) {
  Config cfg;
  if (!get_config(state, cfg, kind)) return;
  if (preset) {
    if (!preset_config().config) {
      state.SkipWithError("config/bench-realistic.yaml does not load");
      return;
    }
    cfg.plant.unmodeled = preset_config().config->plant.unmodeled;
  }
  SimHal hal(sim_plant_params(cfg.plant, cfg.loop.period_s));
  ControlCore core(cfg, hal);
  core.prime();
  core.command(Command::kStart);
  TickRecord rec;
  std::uint64_t k = 0;
  for (auto _ : state) {
    core.tick(k++, rec);
    benchmark::DoNotOptimize(rec);
  }
  if (core.state() != LoopState::kRunning) {
    state.SkipWithError((std::string("left Running: ") + to_string(core.fault())).c_str());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_ControlCoreTick, synthetic_velocity, ControllerKind::kSyntheticVelocity);
BENCHMARK_CAPTURE(BM_ControlCoreTick, inverse_dynamics, ControllerKind::kInverseDynamics);
// The same on config/bench-realistic.yaml's plant (the sim backend's share of the tick grows).
BENCHMARK_CAPTURE(BM_ControlCoreTick, synthetic_velocity_preset, ControllerKind::kSyntheticVelocity,
                  true);

// This thread's CPU time [s], the clock of Google Benchmark's "CPU" column.
double thread_cpu_s() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// run_offline: 10 s closed loop on the virtual clock, no telemetry. rt_factor = simulated time
// over this thread's CPU time (>= 500 is the floor), which other processes on a shared machine
// do not inflate; on a quiet machine it equals the wall-clock figure. Items are ticks.
void BM_OfflineSim10s(benchmark::State& state, ControllerKind kind) {
  Config cfg;
  if (!get_config(state, cfg, kind)) return;
  SimulationOptions opt;
  opt.duration_s = kSimDuration_s;
  SimulationResult res;
  const double cpu_start_s = thread_cpu_s();
  for (auto _ : state) {
    res = run_offline(cfg, opt);
    benchmark::DoNotOptimize(res);
  }
  const double cpu_s = thread_cpu_s() - cpu_start_s;
  if (res.fault != FaultCode::kNone) {
    state.SkipWithError((std::string("faulted: ") + to_string(res.fault)).c_str());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(res.ticks));
  state.counters["rt_factor"] = kSimDuration_s * static_cast<double>(state.iterations()) / cpu_s;
  state.counters["contour_pp_um"] = res.contour_pp_m * 1e6;
}
BENCHMARK_CAPTURE(BM_OfflineSim10s, synthetic_velocity, ControllerKind::kSyntheticVelocity)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OfflineSim10s, inverse_dynamics, ControllerKind::kInverseDynamics)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace armctl

BENCHMARK_MAIN();
