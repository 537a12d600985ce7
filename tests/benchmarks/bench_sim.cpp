// Case II (80 s) end to end with the default (digital) preset: CVODE (the default integrator)
// against a fixed-step RK4 of the same closed loop, in the same process. The counter
// "x_realtime" is simulated time / wall time (goal: >= 300); BM_Case2Digital_CvodeOverRk4
// times both back to back on every iteration and reports their ratio.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "sim/cases.hpp"
#include "sim/output.hpp"
#include "sim/simulator.hpp"

namespace {

using namespace smcmpc;
using namespace smcmpc::sim;

RunResult fly(Preset p, const IntegratorSettings& integ, TickObserver* obs = nullptr,
              bool profile = false) {
  const FlightSetup setup = make_setup(p);
  const WaypointTrajectory<double> traj;
  const PaperDisturbance<double> dist;
  SimSettings s;
  s.inner_mode = setup.inner_mode;
  s.duration_s = 80.0;
  s.integrator = integ;
  s.profile = profile;
  return simulate(setup.cfg, traj, dist, s, obs);
}

IntegratorSettings rk4(double h) {
  IntegratorSettings s;
  s.kind = IntegratorKind::kRk4;
  s.rk4_step_s = h;
  return s;
}

void report(benchmark::State& state, const RunResult& r) {
  if (!r.ok) state.SkipWithError(r.error.c_str());
  state.counters["x_realtime"] = benchmark::Counter(80.0 * static_cast<double>(state.iterations()),
                                                    benchmark::Counter::kIsRate);
  state.counters["sat_frac"] = r.stats.rotor_saturation_fraction;
  state.counters["rhs_per_tick"] = double(r.stats.rhs_evals) / double(r.stats.ticks);
}

void BM_Case2Digital_Cvode(benchmark::State& state) {
  RunResult r;
  for (auto _ : state) r = fly(Preset::kDigital, IntegratorSettings{});
  report(state, r);
}
BENCHMARK(BM_Case2Digital_Cvode)->Unit(benchmark::kMillisecond);

void BM_Case2Digital_Rk4_1ms(benchmark::State& state) {
  RunResult r;
  for (auto _ : state) r = fly(Preset::kDigital, rk4(1e-3));
  report(state, r);
}
BENCHMARK(BM_Case2Digital_Rk4_1ms)->Unit(benchmark::kMillisecond);

void BM_Case2Digital_Rk4_01ms(benchmark::State& state) {
  RunResult r;
  for (auto _ : state) r = fly(Preset::kDigital, rk4(1e-4));
  report(state, r);
}
BENCHMARK(BM_Case2Digital_Rk4_01ms)->Unit(benchmark::kMillisecond);

/// CVODE / RK4 (one 1 ms step per tick) wall-time ratio, both timed on every iteration.
void BM_Case2Digital_CvodeOverRk4(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  double cvode_s = 0, rk4_s = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    benchmark::DoNotOptimize(fly(Preset::kDigital, IntegratorSettings{}));
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(fly(Preset::kDigital, rk4(1e-3)));
    const auto t2 = Clock::now();
    cvode_s += std::chrono::duration<double>(t1 - t0).count();
    rk4_s += std::chrono::duration<double>(t2 - t1).count();
  }
  state.counters["cvode_over_rk4"] = cvode_s / rk4_s;
}
BENCHMARK(BM_Case2Digital_CvodeOverRk4)->Unit(benchmark::kMillisecond);

/// CVODE with libsundials' own serial N_Vector kernels (IntegratorSettings::fast_vector_kernels
/// off): what src/sim/serial_kernels.hpp saves.
void BM_Case2Digital_CvodeSundialsKernels(benchmark::State& state) {
  IntegratorSettings s;
  s.fast_vector_kernels = false;
  RunResult r;
  for (auto _ : state) r = fly(Preset::kDigital, s);
  report(state, r);
}
BENCHMARK(BM_Case2Digital_CvodeSundialsKernels)->Unit(benchmark::kMillisecond);

/// With the per-tick CSV log written to a temporary file (what smcmpc-fly --out costs).
void BM_Case2Digital_CvodeWithCsv(benchmark::State& state) {
  const std::string path = "/tmp/smcmpc_bench_sim.csv";
  RunResult r;
  for (auto _ : state) {
    CsvTickLogger log(path);
    r = fly(Preset::kDigital, IntegratorSettings{}, &log);
  }
  report(state, r);
  std::remove(path.c_str());
}
BENCHMARK(BM_Case2Digital_CvodeWithCsv)->Unit(benchmark::kMillisecond);

/// The paper preset (continuous inner loop: the SMC runs inside every right-hand side call).
void BM_Case2Paper_Cvode(benchmark::State& state) {
  RunResult r;
  for (auto _ : state) r = fly(Preset::kPaper, IntegratorSettings{});
  report(state, r);
}
BENCHMARK(BM_Case2Paper_Cvode)->Unit(benchmark::kMillisecond);

/// Where the time goes: one profiled run per iteration; counters are seconds per run.
void BM_Case2Digital_Breakdown(benchmark::State& state) {
  RunResult r;
  for (auto _ : state) r = fly(Preset::kDigital, IntegratorSettings{}, nullptr, true);
  const RunStats& s = r.stats;
  const long inner_only = s.ticks - s.mpc_steps;
  const double smc_per_tick =
      inner_only > 0 ? (s.controller_time_s - s.controller_outer_ticks_time_s) / inner_only : 0;
  state.counters["controller_s"] = s.controller_time_s;
  state.counters["mpc_s"] = s.controller_outer_ticks_time_s - double(s.mpc_steps) * smc_per_tick;
  state.counters["smc_mixer_s"] = double(s.ticks) * smc_per_tick;
  state.counters["integrator_s"] = s.integrator_time_s;
  state.counters["wall_s"] = s.wall_time_s;
}
BENCHMARK(BM_Case2Digital_Breakdown)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
