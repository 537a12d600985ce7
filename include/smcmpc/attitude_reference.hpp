/// @file
/// From the MPC's virtual inputs (u_x, u_y) to the roll and pitch references (paper Sec. III-B,
/// Eqs. (38)-(40) and (63)-(64)).
///
/// Two inversions are offered:
/// - AttitudeMode::kExact (default, ERRATA E10): exact for any yaw,
///   phi_r = asin(sin psi u_x - cos psi u_y), tan theta_r = (cos psi u_x + sin psi u_y) /
///   sqrt(1 - u_x^2 - u_y^2).
/// - AttitudeMode::kPaperSignRule: the magnitudes of Eqs. (63)-(64) with the sign rule the paper
///   states for psi ~ 0 (theta_r takes the sign of u_1, phi_r the opposite sign of u_2).
///
/// The magnitudes of the two agree for every yaw; only the signs differ, and only inside two
/// wedges of the (u_x, u_y) plane whose opening angle is |psi| (see docs/mpc.md).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "smcmpc/status.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// How (u_x, u_y) is turned into (phi_r, theta_r).
enum class AttitudeMode : std::uint8_t {
  kExact = 0,         ///< exact inversion of Eqs. (38)-(39) for any yaw (ERRATA E10)
  kPaperSignRule = 1  ///< Eqs. (63)-(64) with the paper's psi ~ 0 sign rule
};

/// Short stable name, for logs.
constexpr const char* to_string(AttitudeMode m) noexcept {
  return m == AttitudeMode::kExact ? "exact" : "paper_sign_rule";
}

/// Roll and pitch references [rad].
template <typename Scalar>
struct AttitudeAngles {
  Scalar phi_rad = Scalar(0);    ///< phi_r [rad]
  Scalar theta_rad = Scalar(0);  ///< theta_r [rad]
};

/// Eqs. (38)-(39): the virtual inputs [u_x, u_y] produced by the attitude (phi, theta, psi) [rad].
template <typename Scalar>
Vec2<Scalar> virtual_control(const Scalar& phi, const Scalar& theta, const Scalar& psi) noexcept {
  using std::cos;
  using std::sin;
  const Scalar cf = cos(phi), sf = sin(phi), st = sin(theta), cp = cos(psi), sp = sin(psi);
  Vec2<Scalar> u;
  u(0) = cp * st * cf + sp * sf;  // Eq. (38)
  u(1) = sp * st * cf - cp * sf;  // Eq. (39)
  return u;
}

/// Radius that an infeasible (u_x, u_y) (Eq. (40) violated: u_x^2 + u_y^2 >= 1) is scaled back
/// onto, keeping its direction. Tilt at this radius: acos(sqrt(1 - 0.999^2)) = 87.4 deg.
inline constexpr double kMaxVirtualControlNorm = 0.999;

/// (u_x, u_y) -> (phi_r, theta_r) at yaw psi [rad].
///
/// Guard of Eq. (40): if u_x^2 + u_y^2 >= 1 the vector is scaled onto kMaxVirtualControlNorm
///  (same direction), the angles are computed from it and Status::kVirtualControlInfeasible
/// is returned. Non-finite input gives level angles (0, 0) and Status::kNonFiniteInput.
/// No allocation, no throw.
template <typename Scalar>
Status attitude_reference(const Vec2<Scalar>& u_xy, const Scalar& psi_rad, AttitudeMode mode,
                          AttitudeAngles<Scalar>& out) noexcept {
  using std::abs;
  using std::asin;
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (!all_finite(u_xy) || !is_finite(psi_rad)) {
    out.phi_rad = Scalar(0);
    out.theta_rad = Scalar(0);
    return Status::kNonFiniteInput;
  }
  Status status = Status::kOk;
  Scalar u1 = u_xy(0), u2 = u_xy(1);
  Scalar norm_sq = u1 * u1 + u2 * u2;  // Eq. (40): = 1 - cos^2(theta) cos^2(phi)
  const double r_max = kMaxVirtualControlNorm;
  if (!(value_of(norm_sq) < 1.0)) {  // Eq. (40) guard: u_x^2 + u_y^2 < 1
    const Scalar scale = Scalar(r_max) / sqrt(norm_sq);
    u1 *= scale;
    u2 *= scale;
    norm_sq = u1 * u1 + u2 * u2;
    status = Status::kVirtualControlInfeasible;
  }
  const Scalar cp = cos(psi_rad), sp = sin(psi_rad);
  // Rotating (u_x, u_y) by -psi separates Eqs. (38)-(39):
  //   a = cos psi u_x + sin psi u_y = sin theta cos phi,   b = sin psi u_x - cos psi u_y = sin phi.
  const Scalar a = cp * u1 + sp * u2;
  const Scalar b = sp * u1 - cp * u2;
  // cos(theta) cos(phi) = sqrt(1 - u_x^2 - u_y^2) > 0, Eq. (40)
  const Scalar ctcf = sqrt(Scalar(1) - norm_sq);
  if (mode == AttitudeMode::kExact) {
    // ERRATA E10: phi_r = asin(b), theta_r = asin(a / cos phi_r) = atan2(a, cos theta cos phi).
    out.phi_rad = asin(b);
    out.theta_rad = atan2(a, ctcf);
    return status;
  }
  // Eq. (63), positive root: theta_c = atan(sqrt(a^2 / (1 - (u_1^2 + u_2^2)))) = atan2(|a|, ctcf).
  const Scalar theta_c = atan2(abs(a), ctcf);
  // Eq. (64), positive root: cos phi_c = sqrt(1 - (u_1^2 + u_2^2) + a^2). Since
  // u_1^2 + u_2^2 = a^2 + b^2, sin phi_c = |b| exactly; phi_c = asin(|b|) avoids the loss of
  // precision of acos near 1 and is the same angle in (0, pi/2).
  const Scalar phi_c = asin(abs(b));
  // The sign rule after Eq. (64): with psi ~ 0, (theta_c, phi_c) give u_x > 0 and u_y < 0. Keep
  // theta_c if u_1 has the sign of u_x (>= 0), else negate; keep phi_c if u_2 has the sign of
  // u_y (<= 0), else negate.
  out.theta_rad = value_of(u1) >= 0.0 ? theta_c : Scalar(-theta_c);
  out.phi_rad = value_of(u2) <= 0.0 ? phi_c : Scalar(-phi_c);
  return status;
}

}  // namespace smcmpc
