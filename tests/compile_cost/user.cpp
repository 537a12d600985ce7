// Compile-cost user file (tests/compile_cost/measure.sh): what a flight-code source file that
// takes smcmpc as a dependency does. The umbrella header, one Controller<double, 10> from the
// digital() preset, a few 1 kHz ticks on the paper's helix.
#include <smcmpc/smcmpc.hpp>

#include <cstdio>

int main() {
  using namespace smcmpc;
  Controller<double, 10> controller(ControllerConfig<double>::digital());
  const HelixTrajectory<double> helix;  // Eqs. (67)-(69)
  State<double> x = State<double>::Zero();
  ControllerOutput<double> out;
  int bad = 0;
  for (int k = 0; k < 20; ++k) {
    if (controller.step(1e-3 * k, x, helix, out) != Status::kOk) ++bad;
    x(state_index::kZ) += 1e-4;
  }
  std::printf("%d %g\n", bad, out.omega_rad_s.sum());
  return 0;
}
