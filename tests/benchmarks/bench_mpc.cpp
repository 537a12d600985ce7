// Timing of the outer loop and of the whole cascade (Google Benchmark).
//
//   BM_Llt20Baseline     Eigen LLT of the MPC's own 20 x 20 QP Hessian (the baseline)
//   BM_MpcStep           one fixed-thrust MPC step: gradient, warm-started box QP, angles
//   BM_MpcReschedule     one thrust rescheduling: DARE (Eq. (60)), Hessian, factorisation
//   BM_ControllerTick    one controller inner tick, amortised (SMC + mixer every tick, the
//                        outer MPC step every 10th)
//   BM_InnerOnly         SMC + mixer only (Controller::inner)
//
// Inputs are a recorded closed-loop flight (the controller flying the Case I helix from the
// paper's initial state, RK4 plant), replayed in order so the warm start sees consecutive steps.
// Report medians of repetitions, as ratios to BM_Llt20Baseline (docs/solvers.md):
//   bench_mpc --benchmark_repetitions=15 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <vector>

#include "smcmpc/controller.hpp"

namespace {

using namespace smcmpc;
namespace si = smcmpc::state_index;

struct Flight {
  std::vector<State<double>> x;  // state at each 1 kHz tick
  std::vector<double> t;
};

const Flight& flight() {
  static const Flight f = [] {
    Flight fl;
    const auto cfg = ControllerConfig<double>::digital();
    Controller<double> ctrl(cfg);
    QuadDynamics<double> plant(cfg.quad);
    HelixTrajectory<double> helix;
    State<double> x = State<double>::Zero();
    x(si::kX) = -1;  // ERRATA E14: (-1, 0.5, 0), yaw 0.5
    x(si::kY) = 0.5;
    x(si::kPsi) = 0.5;
    const DisturbanceAccel<double> d = DisturbanceAccel<double>::Zero();
    ControllerOutput<double> out;
    const double h = 2.5e-4;
    for (int k = 0; k < 4000; ++k) {
      fl.x.push_back(x);
      fl.t.push_back(k * 1e-3);
      (void)ctrl.step(k * 1e-3, x, helix, out);
      for (int j = 0; j < 4; ++j) {
        const State<double> k1 = plant.derivative(x, out.omega_rad_s, d);
        const State<double> k2 = plant.derivative(x + h / 2 * k1, out.omega_rad_s, d);
        const State<double> k3 = plant.derivative(x + h / 2 * k2, out.omega_rad_s, d);
        const State<double> k4 = plant.derivative(x + h * k3, out.omega_rad_s, d);
        x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
    }
    return fl;
  }();
  return f;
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

}  // namespace

BENCHMARK_MAIN();
