// Fuzzes attitude_reference (Eqs. (38)-(40), (63)-(64), ERRATA E10) in both modes: the angles
// are always finite and within +-90 deg; a non-finite input is reported; a feasible input in the
// exact mode reproduces (u_x, u_y) through Eqs. (38)-(39).
#include "fuzz_common.hpp"
#include "smcmpc/attitude_reference.hpp"

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  using namespace smcmpc;
  FuzzedDataProvider in(data, size);
  Vec2<double> u;
  fuzz::fill(in, u, -1.2, 1.2);
  const double psi = fuzz::next_double(in, -4.0, 4.0);
  const AttitudeMode mode = in.ConsumeBool() ? AttitudeMode::kExact : AttitudeMode::kPaperSignRule;
  AttitudeAngles<double> a;
  const Status s = attitude_reference(u, psi, mode, a);
  FUZZ_CHECK(std::isfinite(a.phi_rad) && std::isfinite(a.theta_rad));
  FUZZ_CHECK(std::abs(a.phi_rad) <= EIGEN_PI / 2 + 1e-12);
  FUZZ_CHECK(std::abs(a.theta_rad) <= EIGEN_PI / 2 + 1e-12);
  if (!u.allFinite() || !std::isfinite(psi)) FUZZ_CHECK(s == Status::kNonFiniteInput);
  if (u.allFinite() && std::isfinite(psi) && u.squaredNorm() >= 1.0) FUZZ_CHECK(s != Status::kOk);
  if (s == Status::kOk && mode == AttitudeMode::kExact && std::abs(psi) < 1e6) {
    const Vec2<double> back = virtual_control(a.phi_rad, a.theta_rad, psi);
    FUZZ_CHECK((back - u).cwiseAbs().maxCoeff() <= 1e-9 / std::max(1e-3, 1.0 - u.squaredNorm()));
  }
  return 0;
}
