// Speed of one inner-loop tick: Smc::step (Eqs. (20)-(35)) plus Mixer::mix (Eqs. (36)-(37)),
// as a ratio to one QuadDynamics::derivative evaluation (Eqs. (6)-(16)) timed in the same run.
// Each benchmark runs with repetitions; the ratio uses the medians of the CPU time (the machine
// is shared, so wall time is noisier). Prints
//   bench_smc: smc_step+mix <ns> ns, derivative <ns> ns, ratio <r> (medians of <n> repetitions)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "smcmpc/dynamics.hpp"
#include "smcmpc/mixer.hpp"
#include "smcmpc/smc.hpp"

namespace {

using namespace smcmpc;
namespace si = smcmpc::state_index;

State<double> hover_state() {
  State<double> x = State<double>::Zero();
  x(si::kZ) = 1.0;
  x(si::kPhi) = 0.02;
  x(si::kTheta) = -0.01;
  x(si::kPhid) = 0.1;
  return x;
}

template <bool kSampled>
void BM_SmcStepMix(benchmark::State& state) {
  const auto q = QuadParams<double>::paper();
  const Smc<double> smc(q, SmcGains<double>::paper(),
                        kSampled ? SmcOptions<double>::sampled(1e-3) : SmcOptions<double>::paper());
  const Mixer<double> mixer(q);
  State<double> x = hover_state();
  SmcReference<double> ref;
  ref.z = 1.0;
  SmcOutput<double> out;
  MixerOutput<double> mo;
  double eps = 1e-9;
  for (auto _ : state) {
    x(si::kPhi) += eps;  // a fresh input every call
    eps = -eps;
    benchmark::DoNotOptimize(x.data());
    const Status st = smc.step(x, ref, out);
    const Status sm = mixer.mix(out.wrench, mo);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(sm);
    benchmark::DoNotOptimize(mo.omega_rad_s.data());
  }
}

void BM_DynamicsDerivative(benchmark::State& state) {
  const QuadDynamics<double> plant(QuadParams<double>::paper());
  State<double> x = hover_state();
  Vec4<double> omega = Vec4<double>::Constant(250.0);
  const DisturbanceAccel<double> d = DisturbanceAccel<double>::Zero();
  double eps = 1e-9;
  for (auto _ : state) {
    x(si::kPhi) += eps;
    eps = -eps;
    benchmark::DoNotOptimize(x.data());
    benchmark::DoNotOptimize(omega.data());
    State<double> dx = plant.derivative(x, omega, d);
    benchmark::DoNotOptimize(dx.data());
  }
}

constexpr int kRepetitions = 9;
BENCHMARK(BM_DynamicsDerivative)->Repetitions(kRepetitions);
BENCHMARK_TEMPLATE(BM_SmcStepMix, false)->Name("BM_SmcStepMix/paper")->Repetitions(kRepetitions);
BENCHMARK_TEMPLATE(BM_SmcStepMix, true)->Name("BM_SmcStepMix/sampled")->Repetitions(kRepetitions);

/// Console output as usual, plus the medians kept for the ratio.
class MedianReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median") {
        medians_ns[r.run_name.function_name +
                   (r.run_name.args.empty() ? "" : "/" + r.run_name.args)] = r.GetAdjustedCPUTime();
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> medians_ns;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  double base = 0;
  for (const auto& [name, ns] : reporter.medians_ns) {
    if (name.find("BM_DynamicsDerivative") != std::string::npos) base = ns;
  }
  for (const auto& [name, ns] : reporter.medians_ns) {
    if (name.find("BM_SmcStepMix") == std::string::npos || base <= 0) continue;
    std::printf(
        "bench_smc: %s %.1f ns per step, derivative %.1f ns, ratio %.2f (medians of %d "
        "repetitions)\n",
        name.c_str(), ns, base, ns / base, kRepetitions);
  }
  return 0;
}
