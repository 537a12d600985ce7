// Fuzzes Mixer::mix (Eqs. (36)-(37), ERRATA E8) in both rotor layouts (+ and X): whatever the
// wrench, the rotor speeds are finite and inside [0, w_max], the flags match the clipping, and a
// non-finite input is reported.
#include "fuzz_common.hpp"
#include "smcmpc/mixer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  using namespace smcmpc;
  FuzzedDataProvider in(data, size);
  static const Mixer<double> plus(QuadParams<double>::paper());
  static const Mixer<double> x_frame(QuadParams<double>::paper(), RotorLayout::kX);
  const Mixer<double>& mixer = in.ConsumeBool() ? x_frame : plus;
  const double w_max = mixer.params().omega_max_rad_s();
  Vec4<double> wrench;
  fuzz::fill(in, wrench, -20.0, 20.0);
  MixerOutput<double> out;
  const Status s = mixer.mix(wrench, out);
  FUZZ_CHECK(out.omega_rad_s.allFinite());
  FUZZ_CHECK(out.wrench_achieved.allFinite());
  for (int i = 0; i < 4; ++i) {
    FUZZ_CHECK(out.omega_rad_s(i) >= 0.0);
    FUZZ_CHECK(out.omega_rad_s(i) <= w_max * (1 + 1e-12));
    if (out.saturated_high & (1u << i))
      FUZZ_CHECK(out.omega_rad_s(i) == std::sqrt(mixer.omega_sq_max()));
    if (out.saturated_low & (1u << i)) FUZZ_CHECK(out.omega_rad_s(i) == 0.0);
  }
  if (!wrench.allFinite()) FUZZ_CHECK(s == Status::kNonFiniteInput);
  if (s == Status::kOk) {
    // Unclipped rotors reproduce the command: the wrench is exact when nothing saturated.
    if (!out.any_saturated()) {
      const double scale = 1.0 + wrench.cwiseAbs().maxCoeff();
      FUZZ_CHECK((out.wrench_achieved - wrench).cwiseAbs().maxCoeff() <= 1e-9 * scale);
    }
  }
  return 0;
}
