// Fuzzes Smc::step (Eqs. (20)-(35)) in the paper's and the sampled-data setting: any state and
// reference gives a finite wrench, non-negative and bounded thrust under the tilt guard, and a
// non-ok status when an input is not finite.
#include "fuzz_common.hpp"
#include "smcmpc/smc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  using namespace smcmpc;
  FuzzedDataProvider in(data, size);
  const auto quad = QuadParams<double>::paper();
  static const Smc<double> paper(quad, SmcGains<double>::paper(), SmcOptions<double>::paper());
  static const Smc<double> sampled(quad, SmcGains<double>::paper(),
                                   SmcOptions<double>::sampled(0.001));
  const Smc<double>& smc = in.ConsumeBool() ? paper : sampled;
  State<double> x;
  fuzz::fill(in, x, -3.0, 3.0);
  SmcReference<double> r;
  double* fields[] = {&r.phi, &r.phi_dot, &r.phi_ddot, &r.theta, &r.theta_dot, &r.theta_ddot,
                      &r.psi, &r.psi_dot, &r.psi_ddot, &r.z,     &r.z_dot,     &r.z_ddot};
  for (double* f : fields) *f = fuzz::next_double(in, -2.0, 2.0);
  SmcOutput<double> out;
  const Status s = smc.step(x, r, out);
  FUZZ_CHECK(out.wrench.allFinite());
  bool finite = x.allFinite();
  for (double* f : fields) finite &= std::isfinite(*f);
  if (!finite) FUZZ_CHECK(s != Status::kOk);
  if (s == Status::kTiltLimit) {
    FUZZ_CHECK(out.wrench(3) >= 0.0 && out.wrench(3) <= 2.0 * quad.hover_thrust_N() * (1 + 1e-9));
  }
  return 0;
}
