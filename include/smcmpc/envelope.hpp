/// @file
/// The airframe's flight envelope for ControllerConfig::agile() (issue 15, docs/envelope.md):
///  - EnvelopeSettings and envelope_bounds(): each outer step, the bounds on the MPC's move
///    (u_x, u_y) from the thrust the rotors can give, minus what the altitude loop needs, minus a
///    reserve for attitude control, capped at a maximum tilt and kept inside the disc of Eq. (40);
///  - apply_agile_design(): the agile preset's settings, derived from the airframe (QuadParams).
/// The paper's fixed box of Eq. (62) is the special case "no envelope" (EnvelopeSettings::enabled
/// false, the default).
/// EnvelopeSettings itself is in envelope_settings.hpp (a member of ControllerConfig, in
/// controller_config.hpp); this file includes both, and controller.hpp includes this file.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>

#include "smcmpc/config_error.hpp"
#include "smcmpc/controller_config.hpp"
#include "smcmpc/detail/checks.hpp"
#include "smcmpc/envelope_settings.hpp"
#include "smcmpc/mixer.hpp"
#include "smcmpc/mpc_model.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/smc_options.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// One outer step's envelope (docs/envelope.md): the half-widths of the box on (u_x, u_y) and
/// the quantities they came from.
template <typename Scalar>
struct EnvelopeBounds {
  Vec2<Scalar> half_width = Vec2<Scalar>::Zero();  ///< a_x, a_y: |u_x| <= a_x, |u_y| <= a_y
  Scalar radius = Scalar(0);              ///< s = |u| allowed, sin of the tilt bound (Eq. (E2))
  Scalar tilt_bound_rad = Scalar(0);      ///< asin(s)
  Scalar thrust_available_N = Scalar(0);  ///< F_av = (1 - reserve) 4 b w_max^2 (Eq. (E1))
  /// The altitude loop needs more than F_av even level: the box is at its floor.
  bool vertical_limited = false;
};

/// The envelope of one outer step (docs/envelope.md, Eqs. (E1)-(E4)):
///   F_av  = (1 - rho) 4 b w_max^2                                         (E1)
///   s     = min(sqrt(1 - (m a_z / F_av)^2), sin(tilt_max)),  0 if m a_z >= F_av   (E2)
///   w_x   = clamp(d_x^2 / |d|^2, w_min, 1 - w_min)  (1/2 if |d| = 0)      (E3)
///   a_x   = max(s sqrt(w_x), a_min),  a_y = max(s sqrt(1 - w_x), a_min)   (E4)
/// with a_z [m/s^2] the vertical acceleration the altitude law asks for (g + z_r_ddot - lambda
/// e_z_dot - k sgn(s_z) of Eq. (29)) and d the direction of demand. a_x^2 + a_y^2 <= s^2 (plus
/// the floors) < 1: the box lies inside the disc of Eq. (40). No allocation, no throw.
template <typename Scalar>
EnvelopeBounds<Scalar> envelope_bounds(const EnvelopeSettings<Scalar>& e,
                                       const QuadParams<Scalar>& quad, const Scalar& a_z_m_s2,
                                       const Vec2<Scalar>& demand) noexcept {
  using std::asin;
  using std::sin;
  using std::sqrt;
  EnvelopeBounds<Scalar> out;
  const Scalar F_max = quad.max_thrust_N();  // 4 b w_max^2 (ERRATA E8: 2 m g for the paper)
  out.thrust_available_N = (Scalar(1) - e.thrust_reserve) * F_max;  // (E1)
  Scalar a_z = a_z_m_s2;
  if (!(value_of(a_z) > 0.0)) a_z = Scalar(0);  // a falling command needs no thrust (NaN too)
  const Scalar c_min = quad.mass_kg * a_z / out.thrust_available_N;  // smallest cos(tilt)
  const Scalar s_tilt = sin(e.max_tilt_rad);
  Scalar s(0);
  if (value_of(c_min) < 1.0) s = sqrt(Scalar(1) - c_min * c_min);  // (E2)
  out.vertical_limited = !(value_of(c_min) < 1.0);
  if (value_of(s) > value_of(s_tilt)) s = s_tilt;
  out.radius = s;
  out.tilt_bound_rad = asin(s);
  // (E3): the share of s^2 that goes to u_x, following the demand's direction.
  const Scalar d2 = demand.squaredNorm();
  Scalar w = Scalar(0.5);
  if (value_of(d2) > 1e-12 && is_finite(d2)) w = demand(0) * demand(0) / d2;
  if (value_of(w) < value_of(e.min_axis_share)) w = e.min_axis_share;
  if (value_of(w) > 1.0 - value_of(e.min_axis_share)) w = Scalar(1) - e.min_axis_share;
  out.half_width << s * sqrt(w), s * sqrt(Scalar(1) - w);  // (E4)
  for (int i = 0; i < 2; ++i) {
    if (value_of(out.half_width(i)) < value_of(e.min_half_width)) {
      out.half_width(i) = e.min_half_width;
    }
  }
  return out;
}

/// The agile preset's numbers for an airframe (docs/envelope.md, "The agile preset", Eqs.
/// (E5)-(E8)); apply_agile_design() writes them into a configuration.
template <typename Scalar>
struct AgileDesign {
  Scalar max_tilt_rad;    ///< (E5) min(0.7, acos(m g / F_av))
  Scalar lambda_att;      ///< (E6) 0.9 sqrt(l b w_max^2 / (I theta_max)), at most (E6') [1/s]
  Scalar thrust_reserve;  ///< (E7) (I_xx + I_yy) lambda^2 (theta_max / 2) / (l 4 b w_max^2)
  Scalar outer_omega;     ///< (E8) lambda / 4 [rad/s]
  Scalar q_position;      ///< Table 2's 100
  Scalar q_velocity;      ///< (E8) 2 q_p / omega^2
  Scalar r_input;         ///< (E8) q_p g^2 / omega^4

  /// The rotor lag the roll and pitch slope allows for (E6'): lambda tau_r <= this.
  static constexpr double kLagSlope = 0.2;
  /// ... and every SMC axis' band slope (E6''): sigma tau_r <= this (apply_agile_design).
  static constexpr double kLagBand = 1.2;

  /// For the + frame of q (the paper's design): the torque arm of (E6)-(E7) is l_m.
  static AgileDesign from(const QuadParams<Scalar>& q) { return from(q, q.l_m, q.l_m); }

  /// For any frame: arm_roll_m and arm_pitch_m are the frame's torque per newton of one rotor's
  /// thrust limit about x_B and y_B (Mixer::authority() over b w_max^2): l_m for the + frame,
  /// sqrt(2) l_m for an X frame at the same arm (two rotors push each way). The axis with the
  /// smaller angular authority arm f_max / I sets lambda (E6) and the reserve (E7).
  /// rotor_time_constant_s > 0: the rotors' first-order lag tau_r [s] the design allows for;
  /// the slope is then at most (E6') lambda <= kLagSlope / tau_r (docs/envelope.md: beyond it
  /// the attitude loop with the lag in it rings and the rotors saturate), and the reserve (E7)
  /// and the outer loop (E8) follow the lower slope.
  static AgileDesign from(const QuadParams<Scalar>& q, const Scalar& arm_roll_m,
                          const Scalar& arm_pitch_m,
                          const Scalar& rotor_time_constant_s = Scalar(0)) {
    using std::acos;
    using std::sqrt;
    AgileDesign d;
    const Scalar f_max = q.b_Ns2 * q.omega_sq_max();  // one rotor's thrust limit [N]
    const Scalar F_max = Scalar(4) * f_max;
    // The weaker axis: the smaller arm / I (for the + frame, the larger of I_xx, I_yy).
    const bool roll_weaker = value_of(arm_roll_m) * value_of(q.Iyy_kgm2) <
                                 value_of(arm_pitch_m) * value_of(q.Ixx_kgm2) ||
                             (value_of(arm_roll_m) == value_of(arm_pitch_m) &&
                              value_of(q.Ixx_kgm2) > value_of(q.Iyy_kgm2));
    const Scalar I = roll_weaker ? q.Ixx_kgm2 : q.Iyy_kgm2;
    const Scalar arm = roll_weaker ? arm_roll_m : arm_pitch_m;
    // (E7) needs lambda and theta_max, (E5) needs rho: take theta_max at rho = 0.2 first; the
    // reserve then follows, clamped to [0.05, 0.5], and the tilt cap from it.
    Scalar theta = Scalar(0.7);
    const Scalar level = acos(q.hover_thrust_N() / (Scalar(0.8) * F_max));
    if (value_of(level) < value_of(theta)) theta = level;
    d.lambda_att = Scalar(0.9) * sqrt(arm * f_max / (I * theta));  // (E6)
    if (value_of(rotor_time_constant_s) > 0.0) {
      const Scalar cap = Scalar(kLagSlope) / rotor_time_constant_s;  // (E6')
      if (value_of(cap) < value_of(d.lambda_att)) d.lambda_att = cap;
    }
    d.thrust_reserve = (q.Ixx_kgm2 + q.Iyy_kgm2) * d.lambda_att * d.lambda_att *
                       (theta / Scalar(2)) / (arm * F_max);  // (E7)
    if (value_of(d.thrust_reserve) < 0.05) d.thrust_reserve = Scalar(0.05);
    if (value_of(d.thrust_reserve) > 0.5) d.thrust_reserve = Scalar(0.5);
    const Scalar c = q.hover_thrust_N() / ((Scalar(1) - d.thrust_reserve) * F_max);
    d.max_tilt_rad = Scalar(0.7);  // (E5)
    if (value_of(c) < 1.0 && value_of(acos(c)) < value_of(d.max_tilt_rad)) d.max_tilt_rad = acos(c);
    if (!(value_of(c) < 1.0)) d.max_tilt_rad = Scalar(0.05);  // cannot even hover with the reserve
    d.outer_omega = d.lambda_att / Scalar(4);                 // (E8)
    d.q_position = Scalar(100);
    const Scalar w2 = d.outer_omega * d.outer_omega;
    d.q_velocity = Scalar(2) * d.q_position / w2;
    d.r_input = d.q_position * q.g_m_s2 * q.g_m_s2 / (w2 * w2);
    return d;
  }
};

/// The agile preset on top of digital() (docs/envelope.md, "The agile preset"); every number is
/// derived from the airframe c.quad (AgileDesign::from):
///  - the desaturating mixer (MixerMode::kDesaturate) and the envelope bounds with the reserve
///    of (E7) and the tilt cap of (E5); the scheduled thrust model (ERRATA E7) with its band
///    widened to the thrust the envelope allows;
///  - roll and pitch surface slopes lambda of (E6) (yaw and altitude keep digital()'s), the
///    SMC's sampled-data sizing of ERRATA E9 unchanged (SmcOptions::sampled);
///  - MPC weights placing the unconstrained outer loop's poles at a critically damped pair of
///    (E8), four times slower than the attitude loop.
///
/// rotor_time_constant_s: the rotors' lag the design allows for ((E6'), AgileDesign::from); the
/// one-argument form takes the airframe's (Airframe::rotor_time_constant_s) when c describes
/// one (RotorLayout::kAirframe), else none (the paper's ideal rotors).
template <typename Scalar>
void apply_agile_design(ControllerConfig<Scalar>& c, const Scalar& rotor_time_constant_s) {
  Scalar arm_roll = c.quad.l_m, arm_pitch = c.quad.l_m;  // the + frame
  if (c.rotor_layout == RotorLayout::kX) {
    using std::sqrt;
    arm_roll = arm_pitch = sqrt(Scalar(2)) * c.quad.l_m;
  } else if (c.rotor_layout == RotorLayout::kAirframe) {
    const Vec4<Scalar> a = c.make_mixer().authority();
    const Scalar f_max = c.quad.b_Ns2 * c.quad.omega_sq_max();
    arm_roll = a(0) / f_max;
    arm_pitch = a(1) / f_max;
  }
  const AgileDesign<Scalar> d =
      AgileDesign<Scalar>::from(c.quad, arm_roll, arm_pitch, rotor_time_constant_s);
  c.mixer_mode = MixerMode::kDesaturate;
  c.envelope.enabled = true;
  c.envelope.thrust_reserve = d.thrust_reserve;
  c.envelope.max_tilt_rad = d.max_tilt_rad;
  c.envelope.min_axis_share = Scalar(0.3);
  c.envelope.min_half_width = Scalar(0.02);
  c.mpc_options.thrust_model = ThrustModel::kScheduled;
  c.mpc_options.thrust_band_max = (Scalar(1) - d.thrust_reserve) * Scalar(4) * c.quad.b_Ns2 *
                                  c.quad.omega_sq_max() / c.quad.hover_thrust_N();
  c.smc.lambda_phi = d.lambda_att;
  c.smc.lambda_theta = d.lambda_att;
  if (value_of(rotor_time_constant_s) > 0.0) {
    // (E6''): through lagging rotors a band slope beyond this rings on a vehicle lighter or
    // less inert than the model (the study's: the noise design's 54-73 1/s rang at 28-29 ms on
    // a vehicle 20-30 % lighter, 40 held; docs/envelope.md).
    const Scalar cap = Scalar(AgileDesign<Scalar>::kLagBand) / rotor_time_constant_s;
    for (int i = 0; i < 4; ++i) {
      Scalar& s = c.smc_options.band_slope_max_1_s(i);
      if (!(value_of(s) > 0.0) || value_of(s) > value_of(cap)) s = cap;
    }
  }
  c.mpc.Q = Mat4<Scalar>::Zero();
  c.mpc.Q(0, 0) = c.mpc.Q(2, 2) = d.q_position;
  c.mpc.Q(1, 1) = c.mpc.Q(3, 3) = d.q_velocity;
  c.mpc.R = Mat2<Scalar>::Identity() * d.r_input;
}

template <typename Scalar>
void apply_agile_design(ControllerConfig<Scalar>& c) {
  apply_agile_design(c, c.rotor_layout == RotorLayout::kAirframe
                            ? Scalar(c.airframe.rotor_time_constant_s)
                            : Scalar(0));
}

}  // namespace smcmpc
