// Timing of the outer loop and of the whole cascade (Google Benchmark).
//
//   BM_Llt20Baseline     Eigen LLT of the MPC's own 20 x 20 QP Hessian (the baseline)
//   BM_MpcStep           one fixed-thrust MPC step: gradient, warm-started box QP, angles
//   BM_MpcReschedule     one thrust rescheduling: DARE (Eq. (60)), Hessian, factorisation
//   BM_ControllerTick    one controller inner tick, amortised (SMC + mixer every tick, the
//                        outer MPC step every 10th)
//   BM_InnerOnly         SMC + mixer only (Controller::inner)
//   BM_WorstCase         every Controller::step of both paper cases, each timed on its own,
//                        beside a 20 x 20 LLT timed the same way after every tick, 5 passes:
//                        maximum and mean QP iterations, mean / median / 99.9th percentile /
//                        maximum over all samples, and the slowest tick (the fastest of its 5
//                        passes, preemptions filtered out), as ratios to the LLT's median
//
// Inputs are recorded closed-loop flights (the digital controller flying the paper's cases from
// the paper's initial state, ERRATA E14, RK4 plant with 4 sub-steps per 1 ms tick), replayed in
// order so the warm start sees consecutive steps: the first 4 s of Case I for the per-call
// benchmarks, the whole of both cases (60 s + 80 s, ERRATA E6) for BM_WorstCase. A smoke run
// (--benchmark_min_time below 0.1 s, as ctest runs it) records only the first 2 s of each case.
// Report medians of repetitions, as ratios to BM_Llt20Baseline (docs/mpc.md):
//   bench_mpc --benchmark_repetitions=15 --benchmark_report_aggregates_only=true
//   bench_mpc --benchmark_filter=WorstCase --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "smcmpc/controller.hpp"
#include "smcmpc/dynamics.hpp"  // the plant that records the flights

namespace {

using namespace smcmpc;
namespace si = smcmpc::state_index;

struct Flight {
  std::vector<State<double>> x;  // state at each 1 kHz tick
  std::vector<double> t;
};

/// Flies `traj` with the digital controller for `ticks` 1 kHz ticks and records the states.
Flight record(const Trajectory<double>& traj, int ticks) {
  Flight fl;
  fl.x.reserve(std::size_t(ticks));
  fl.t.reserve(std::size_t(ticks));
  const auto cfg = ControllerConfig<double>::digital();
  Controller<double> ctrl(cfg);
  QuadDynamics<double> plant(cfg.quad);
  State<double> x = State<double>::Zero();
  x(si::kX) = -1;  // ERRATA E14: (-1, 0.5, 0), yaw 0.5
  x(si::kY) = 0.5;
  x(si::kPsi) = 0.5;
  const DisturbanceAccel<double> d = DisturbanceAccel<double>::Zero();
  ControllerOutput<double> out;
  const double h = 2.5e-4;
  for (int k = 0; k < ticks; ++k) {
    fl.x.push_back(x);
    fl.t.push_back(k * 1e-3);
    (void)ctrl.step(k * 1e-3, x, traj, out);
    for (int j = 0; j < 4; ++j) {
      const State<double> k1 = plant.derivative(x, out.omega_rad_s, d);
      const State<double> k2 = plant.derivative(x + h / 2 * k1, out.omega_rad_s, d);
      const State<double> k3 = plant.derivative(x + h / 2 * k2, out.omega_rad_s, d);
      const State<double> k4 = plant.derivative(x + h * k3, out.omega_rad_s, d);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  return fl;
}

const Flight& flight() {
  static const Flight f = record(HelixTrajectory<double>(), 4000);
  return f;
}

bool g_smoke = false;  // set in main(): a short --benchmark_min_time

/// Both paper cases, whole (or 2 s each in a smoke run).
const std::vector<Flight>& paper_flights() {
  static const std::vector<Flight> f = [] {
    const HelixTrajectory<double> helix;
    const WaypointTrajectory<double> wp;
    const double s1 = g_smoke ? 2.0 : helix.duration_s(), s2 = g_smoke ? 2.0 : wp.duration_s();
    return std::vector<Flight>{record(helix, int(s1 * 1000)), record(wp, int(s2 * 1000))};
  }();
  return f;
}

double quantile(std::vector<double> v, double q) {
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

void BM_Llt20Baseline(benchmark::State& state) {
  Mpc<double> mpc(QuadParams<double>::paper(), MpcSettings<double>::paper());
  const Eigen::Matrix<double, 20, 20> H = mpc.hessian();
  Eigen::LLT<Eigen::Matrix<double, 20, 20>> llt;
  for (auto _ : state) {
    benchmark::DoNotOptimize(H.data());
    llt.compute(H);
    benchmark::DoNotOptimize(llt.matrixLLT().data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Llt20Baseline);

void BM_MpcStep(benchmark::State& state) {
  const Flight& f = flight();
  Mpc<double> mpc(QuadParams<double>::paper(), MpcSettings<double>::paper());
  HelixTrajectory<double> helix;
  // The outer steps of the flight: state and reference window every 10 ms.
  std::vector<Mpc<double>::Xi> xi;
  std::vector<Mpc<double>::ReferenceWindow> win;
  for (std::size_t k = 0; k < f.x.size(); k += 10) {
    xi.push_back(Mpc<double>::xi_from_state(f.x[k]));
    Mpc<double>::ReferenceWindow w;
    (void)Mpc<double>::sample_reference(helix, f.t[k], 0.01, w);
    win.push_back(w);
  }
  std::size_t i = 0;
  long iters = 0, n = 0;
  for (auto _ : state) {
    Eigen::Vector2d u;
    const Status s = mpc.step(xi[i], win[i], u);
    AttitudeAngles<double> ang;
    const Status sa = attitude_reference(u, f.x[10 * i](si::kPsi), AttitudeMode::kExact, ang);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(sa);
    benchmark::DoNotOptimize(ang);
    iters += mpc.qp_iterations();
    ++n;
    if (++i == xi.size()) {
      i = 0;
      mpc.reset();
    }
  }
  state.counters["qp_solves"] = double(iters) / double(n);
}
BENCHMARK(BM_MpcStep);

void BM_MpcReschedule(benchmark::State& state) {
  MpcOptions<double> o;
  o.thrust_model = ThrustModel::kScheduled;
  o.reschedule_rel_tol = 0.0;
  const QuadParams<double> quad = QuadParams<double>::paper();
  Mpc<double> mpc(quad, MpcSettings<double>::paper(), o);
  const double mg = quad.hover_thrust_N();
  int k = 0;
  for (auto _ : state) {
    const Status s = mpc.update_thrust(mg * (0.9 + 0.02 * (k++ % 10)));
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_MpcReschedule);

void BM_ControllerTick(benchmark::State& state) {
  const Flight& f = flight();
  Controller<double> ctrl(ControllerConfig<double>::digital());
  HelixTrajectory<double> helix;
  ControllerOutput<double> out;
  std::size_t i = 0;
  for (auto _ : state) {
    const Status s = ctrl.step(f.t[i], f.x[i], helix, out);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(out.omega_rad_s.data());
    if (++i == f.x.size()) {
      i = 0;
      ctrl.reset();
    }
  }
}
BENCHMARK(BM_ControllerTick);

void BM_InnerOnly(benchmark::State& state) {
  const Flight& f = flight();
  Controller<double> ctrl(ControllerConfig<double>::digital());
  HelixTrajectory<double> helix;
  (void)ctrl.outer_step(0.0, f.x[0], helix);
  ControllerOutput<double> out;
  std::size_t i = 0;
  for (auto _ : state) {
    const Status s = ctrl.inner(f.t[i], f.x[i], helix, out);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(out.omega_rad_s.data());
    if (++i == f.x.size()) i = 0;
  }
}
BENCHMARK(BM_InnerOnly);

void BM_WorstCase(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  constexpr int kPasses = 5;  // each tick is timed this often, from the same controller state
  const std::vector<Flight>& flights = paper_flights();
  const HelixTrajectory<double> helix;
  const WaypointTrajectory<double> wp;
  const Trajectory<double>* trajs[2] = {&helix, &wp};
  Controller<double> ctrl(ControllerConfig<double>::digital());
  const Eigen::Matrix<double, 20, 20> H = ctrl.mpc().hessian();
  Eigen::LLT<Eigen::Matrix<double, 20, 20>> llt;
  std::size_t n = 0;
  for (const Flight& f : flights) n += f.x.size();
  // Every sample, and per tick the fastest of the passes: the replay is deterministic (same
  // states, same warm starts), so the per-tick minimum is the controller's own cost with the
  // machine's preemptions (a few ms on a loaded machine) filtered out.
  std::vector<double> step_ns, llt_ns, tick_min_ns(n, 1e300);
  step_ns.reserve(n * kPasses);
  llt_ns.reserve(n * kPasses);
  long outer = 0, iter_sum = 0;
  int iter_max = 0;
  double worst_min_ns = 0, worst_tick = 0;  // worst_tick: case * 1e6 + tick
  ControllerOutput<double> out;
  for (auto _ : state) {
    for (int pass = 0; pass < kPasses; ++pass) {
      std::size_t j = 0;
      for (int c = 0; c < 2; ++c) {
        const Flight& f = flights[std::size_t(c)];
        ctrl.reset();
        for (std::size_t i = 0; i < f.x.size(); ++i, ++j) {
          const auto t0 = Clock::now();
          const Status s = ctrl.step(f.t[i], f.x[i], *trajs[c], out);
          const auto t1 = Clock::now();
          benchmark::DoNotOptimize(s);
          benchmark::DoNotOptimize(out.omega_rad_s.data());
          llt.compute(H);  // the baseline, timed the same way right after
          benchmark::DoNotOptimize(llt.matrixLLT().data());
          benchmark::ClobberMemory();
          const auto t2 = Clock::now();
          const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count();
          step_ns.push_back(ns);
          llt_ns.push_back(std::chrono::duration<double, std::nano>(t2 - t1).count());
          tick_min_ns[j] = std::min(tick_min_ns[j], ns);
          if (pass == 0 && out.outer_updated) {
            ++outer;
            iter_sum += out.qp_iterations;
            iter_max = std::max(iter_max, out.qp_iterations);
          }
        }
      }
    }
  }
  for (std::size_t j = 0, c = 0; c < 2; ++c) {
    for (std::size_t i = 0; i < flights[c].x.size(); ++i, ++j) {
      if (tick_min_ns[j] > worst_min_ns) {
        worst_min_ns = tick_min_ns[j];
        worst_tick = double(c) * 1e6 + double(i);
      }
    }
  }
  double mean = 0;
  for (const double v : step_ns) mean += v;
  mean /= double(step_ns.size());
  const double base = quantile(llt_ns, 0.5);
  const double p999 = quantile(step_ns, 0.999);
  const double max = *std::max_element(step_ns.begin(), step_ns.end());
  state.counters["qp_iter_max"] = iter_max;
  state.counters["qp_iter_mean"] = double(iter_sum) / double(std::max(1L, outer));
  state.counters["llt_median_ns"] = base;
  state.counters["step_mean_ns"] = mean;
  state.counters["step_median_ns"] = quantile(step_ns, 0.5);
  state.counters["step_p999_ns"] = p999;
  state.counters["step_max_ns"] = max;           // includes preemptions
  state.counters["tick_max_ns"] = worst_min_ns;  // slowest tick, fastest of its passes
  state.counters["tick_p999_ns"] = quantile(tick_min_ns, 0.999);
  state.counters["mean_per_llt"] = mean / base;
  state.counters["p999_per_llt"] = p999 / base;
  state.counters["max_per_llt"] = max / base;
  state.counters["tick_max_per_llt"] = worst_min_ns / base;
  state.counters["ticks"] = double(n);
  state.counters["tick_max_at"] = worst_tick;  // case (0: I, 1: II) * 1e6 + tick
}
BENCHMARK(BM_WorstCase)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const char* flag = "--benchmark_min_time=";
    if (std::strncmp(argv[i], flag, std::strlen(flag)) == 0) {
      g_smoke = std::atof(argv[i] + std::strlen(flag)) < 0.1;
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
