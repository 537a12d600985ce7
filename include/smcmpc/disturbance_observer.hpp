/// @file
/// The offset-free loop (docs/offset-free.md): an estimate of a constant, or slowly varying,
/// horizontal acceleration disturbance per axis (a steady wind, a thrust axis that leans, a
/// model error), from the velocity the MPC measures and the virtual control the measured
/// attitude gave, for the MPC of Eqs. (41)-(62) to cancel; and, for the inner loop's laws to
/// cancel, a vertical one (update_vertical(): a payload) and one per attitude axis
/// (update_attitude(): a torque, such as a centre of mass off the rotors' centre).
///
/// The model of the outer loop, Eq. (44) (ERRATA E7), with a horizontal acceleration
/// disturbance d [m/s^2] entering where the thrust's acceleration does:
///   v(k+1) = v(k) + dt ((F_z / m) u(k) + d).
/// So the disturbance is matched: the MPC plans the total acceleration (F_z / m) w, and the
/// Controller turns (F_z / m) w - d_hat into the move (Controller::move_from_plan, the exact
/// thrust direction) with the plan's box moved to match. With d_hat = d its steady state is
/// that of the undisturbed loop (zero position and velocity error on a point or a path): the
/// offset-free construction of Pannocchia and Rawlings (2003) with the disturbance on the
/// input, the condition of Maeder, Borrelli and Morari (2009) met (one disturbance per tracked
/// axis, A - I and B_d of full column rank on the velocities).
///
/// The estimate is a first-order filter, in m/s^2, of the acceleration each step's velocity
/// change implies beyond the model's:
///   a_k = (v(k) - v(k-1)) / (t_k - t_k-1) - mean over the step of (F_z / m) u_att,
/// with u_att the virtual control the attitude gave (Eqs. (38)-(39) of the measured attitude)
/// and F_z the thrust the mixer gave: the Controller sums them tick by tick (the mean of the
/// attitude at both ends of each tick). Not the move the MPC asked:
/// the inner loop's lag behind it would be read as a disturbance (on the paper's cases that
/// tripled the roll and pitch IAE); with the attitude's own virtual control the estimate is
/// the outside push alone, and still offset-free in steady state, where the attitude holds the
/// move (u_att = u),
///   a_hat <- a_hat + a (a_k - a_hat),  a = min(1, (t_k - t_k-1) / time_constant_s),
/// and d_hat = a_hat / (F_z / m) at each step's F_z. Filtered in m/s^2, not in units of u: a
/// steady wind is a constant force, but its share of u changes with the thrust the path needs
/// (ThrustModel::kScheduled), and a filter of d_hat lagged that change (on a 10 s eight in 0.3 g
/// of wind across it, 3.7 mm of tracking error against 0.6 mm calm; docs/offset-free.md). The
/// filter follows a step of the disturbance with time constant time_constant_s (5 time
/// constants to within 1 %). Velocity noise of sigma reaches the estimate as about a sigma / dt
/// (the difference telescopes in the filter); measured with typical sensor noise (2 cm/s) and
/// digital(SensorNoise)'s measurement filter: a standard deviation of 0.015 m/s^2
/// (docs/offset-free.md).
///
/// Anti-windup: the estimate is frozen while the inner loop could not give the move (a rotor
/// at a limit since the last step: the velocity change is then not the model's), and bounded
/// to what the move's box can hold, d_hat in [-f hi, -f lo] for u in [lo, hi] (a_hat within
/// F_z / m times that): it never asks for a tilt the envelope does not allow, and after a burst
/// beyond it there is nothing to unwind.
/// A gap (no step for more than twice the model step, or the first step after reset()) only
/// restarts the difference.
///
/// Real-time: fixed size, no allocation, noexcept, bounded work; a non-finite input keeps the
/// estimate (kNonFiniteInput).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>

#include "smcmpc/attitude_reference.hpp"
#include "smcmpc/detail/checks.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/state.hpp"
#include "smcmpc/status.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// ControllerConfig::offset_free: the disturbance estimate of the outer loop.
template <typename Scalar>
struct OffsetFreeSettings {
  /// Off (the default): the MPC of the paper, no estimate (every preset's results as before).
  bool enabled = false;
  /// Time constant of the estimate's first-order response to a disturbance step [s].
  Scalar time_constant_s = Scalar(0.5);
  /// The estimate is held within this fraction of the move's box, in [0, 1] (1: the whole
  /// box; the estimate may then ask for the whole tilt the envelope allows).
  Scalar bound_fraction = Scalar(1);
  /// Also a vertical estimate, cancelled in the altitude law's reference acceleration
  /// (Eq. (29)): no altitude offset from a payload or a thrust coefficient that is off.
  bool altitude = true;
  /// Also a torque estimate per axis (roll, pitch, yaw) in angular acceleration, cancelled in
  /// the attitude laws' reference accelerations (Eqs. (22), (27), (28)): no attitude offset,
  /// and so no position offset, from a centre of mass off the rotors' centre, a rotor that
  /// gives less thrust than its neighbours, or a drag-torque coefficient that is off.
  bool attitude = true;
  /// Time constant of the attitude estimate's first-order response [s]: slower than the
  /// horizontal one, for what it cancels does not change in flight and what it must not follow
  /// does (the rotors' lag and the attitude loop's ringing on slow rotors, docs/offset-free.md).
  Scalar attitude_time_constant_s = Scalar(2);

  /// Every invalid field, named `<prefix>.<field>`. Empty when valid.
  ConfigIssues check(const std::string& prefix = "offset_free") const {
    ConfigIssues out;
    detail::check_positive(out, prefix + ".time_constant_s", time_constant_s);
    detail::check_positive(out, prefix + ".attitude_time_constant_s", attitude_time_constant_s);
    const bool f = detail::check_finite(out, prefix + ".bound_fraction", bound_fraction);
    if (f && !(value_of(bound_fraction) >= 0.0 && value_of(bound_fraction) <= 1.0)) {
      out.push_back({prefix + ".bound_fraction", value_of(bound_fraction), "must be in [0, 1]"});
    }
    return out;
  }
};

/// The disturbance estimate of the offset-free outer loop (file comment), one per axis x, y.
template <typename Scalar>
class DisturbanceObserver {
 public:
  /// Two axes (u_x, u_y).
  using Vec = Vec2<Scalar>;

  /// `settings` is assumed valid (OffsetFreeSettings::check; the Controller checks it).
  explicit DisturbanceObserver(const OffsetFreeSettings<Scalar>& settings = {}) noexcept
      : settings_(settings) {}

  /// Forgets the estimate and the last sample.
  void reset() noexcept {
    estimate_.setZero();
    estimate_m_s2_.setZero();
    has_sample_ = false;
    estimate_z_ = Scalar(0);
    has_sample_z_ = false;
    for (int i = 0; i < 3; ++i) estimate_att_(i) = rates_last_[i] = Scalar(0);
    has_sample_att_ = false;
    samples_att_ = 0;
    frozen_ = false;
  }

  /// One outer step at t_s [s]: the measured horizontal velocity `vel_m_s` = (x_dot, y_dot)
  /// [m/s], the horizontal acceleration the thrust gave since the last step, `thrust_accel_m_s2`
  /// (F_z / m times the virtual control of the attitude, Eqs. (38)-(39), averaged over the
  /// step: the model's acceleration of Eq. (44) without the disturbance), the model's
  /// acceleration per unit of u, F_z / m [m/s^2] (Eq. (44); converts the estimate to units of u
  /// and scales the box), the box [lo, hi] of this step's move, the model step dt_s [s], and
  /// `freeze`: the inner loop did not give the move since the last step.
  Status update(const Scalar& t_s, const Vec& vel_m_s, const Vec& thrust_accel_m_s2,
                const Scalar& accel_per_u_m_s2, const Vec& lo, const Vec& hi, const Scalar& dt_s,
                bool freeze) noexcept {
    if (!is_finite(t_s) || !all_finite(vel_m_s) || !all_finite(thrust_accel_m_s2) ||
        !is_finite(accel_per_u_m_s2) || !all_finite(lo) || !all_finite(hi) || !is_finite(dt_s)) {
      return Status::kNonFiniteInput;
    }
    const Scalar gap = t_s - t_last_;
    const bool usable = has_sample_ && value_of(gap) > 0.0 &&
                        value_of(gap) <= 2.0 * value_of(dt_s) && value_of(accel_per_u_m_s2) > 0.0;
    frozen_ = usable && freeze;
    if (usable && !freeze) {
      Scalar a = gap / settings_.time_constant_s;
      if (value_of(a) > 1.0) a = Scalar(1);
      for (int i = 0; i < 2; ++i) {
        const Scalar implied = (vel_m_s(i) - vel_last_(i)) / gap -
                               thrust_accel_m_s2(i);  // Eq. (44) solved for d [m/s^2]
        estimate_m_s2_(i) += a * (implied - estimate_m_s2_(i));
      }
    }
    if (value_of(accel_per_u_m_s2) > 0.0) {
      for (int i = 0; i < 2; ++i) {  // anti-windup: what the box can hold at this step's F_z / m
        const Scalar top = -settings_.bound_fraction * lo(i) * accel_per_u_m_s2;
        const Scalar bottom = -settings_.bound_fraction * hi(i) * accel_per_u_m_s2;
        if (value_of(estimate_m_s2_(i)) > value_of(top)) estimate_m_s2_(i) = top;
        if (value_of(estimate_m_s2_(i)) < value_of(bottom)) estimate_m_s2_(i) = bottom;
      }
      estimate_ = estimate_m_s2_ / accel_per_u_m_s2;  // in units of u for this step's model
    }
    t_last_ = t_s;
    vel_last_ = vel_m_s;
    has_sample_ = true;
    return Status::kOk;
  }

  /// The vertical part (OffsetFreeSettings::altitude), once per outer step like update(): the
  /// measured vertical velocity z_dot [m/s], the thrust's mean vertical acceleration over the
  /// step, F_z cos(phi) cos(theta) / m of the model's mass (Eq. (29)) [m/s^2], g [m/s^2], the
  /// bounds [lo, hi] of the estimate [m/s^2] (what the thrust band can hold), the model step
  /// dt_s [s] and `freeze` (a rotor at a limit since the last step). The estimate is the
  /// first-order filter of
  ///   d_z,k = (z_dot(k) - z_dot(k-1)) / (t_k - t_k-1) - (thrust_accel_z - g),
  /// with the time constant of the horizontal one; a gap restarts the difference, non-finite
  /// inputs keep the estimate.
  Status update_vertical(const Scalar& t_s, const Scalar& z_dot_m_s,
                         const Scalar& thrust_accel_z_m_s2, const Scalar& g_m_s2, const Scalar& lo,
                         const Scalar& hi, const Scalar& dt_s, bool freeze) noexcept {
    if (!is_finite(t_s) || !is_finite(z_dot_m_s) || !is_finite(thrust_accel_z_m_s2) ||
        !is_finite(g_m_s2) || !is_finite(lo) || !is_finite(hi) || !is_finite(dt_s)) {
      return Status::kNonFiniteInput;
    }
    const Scalar gap = t_s - t_last_z_;
    const bool usable =
        has_sample_z_ && value_of(gap) > 0.0 && value_of(gap) <= 2.0 * value_of(dt_s);
    if (usable && !freeze) {
      Scalar a = gap / settings_.time_constant_s;
      if (value_of(a) > 1.0) a = Scalar(1);
      const Scalar implied = (z_dot_m_s - z_dot_last_) / gap - (thrust_accel_z_m_s2 - g_m_s2);
      estimate_z_ += a * (implied - estimate_z_);
    }
    if (value_of(estimate_z_) > value_of(hi)) estimate_z_ = hi;
    if (value_of(estimate_z_) < value_of(lo)) estimate_z_ = lo;
    t_last_z_ = t_s;
    z_dot_last_ = z_dot_m_s;
    has_sample_z_ = true;
    return Status::kOk;
  }

  /// The attitude part (OffsetFreeSettings::attitude), once per outer step like update(): the
  /// measured Euler-angle rates (phi_dot, theta_dot, psi_dot) [rad/s], the model's mean angular
  /// acceleration over the step without a disturbance, `model_accel_rad_s2` (Eqs. (10)-(12)
  /// with the torques the mixer gave: the Controller sums it tick by tick), the bound of the
  /// estimate per axis [rad/s^2] and the model step dt_s [s]. The
  /// estimate is the first-order filter, of time constant attitude_time_constant_s, of
  ///   d_k = (rates(k) - rates(k-1)) / (t_k - t_k-1) - model_accel,
  /// the torque disturbance over the inertia (d_phi, d_theta, d_psi of Eqs. (10)-(12)), started
  /// as the mean of the samples so far (gain max(dt / time constant, 1 / n) on the n-th sample
  /// since reset()): a torque present from take-off is read within a few steps, not over
  /// several time constants. A gap restarts the difference, non-finite inputs keep the
  /// estimate.
  ///
  /// It has no freeze: the torques it reads are those the mixer gave (clipped rotors
  /// included), so a rotor at a limit does not make the model wrong. Freezing it there
  /// was measured and left: on slow rotors (24-30 ms) with an inertia 0.7x the model, whose
  /// attitude loop rings with a rotor at a limit on half the ticks, the steps it kept were one
  /// phase of the ringing, and the estimate read 40 rad/s^2 of roll that was not there
  /// (docs/offset-free.md). Its bound (the Controller: the torque the rotors give from hover)
  /// is what keeps it from asking for more than the rotors have.
  ///
  /// With an inertia I_t for the model's I the estimate reads (I / I_t - 1) times the law's
  /// own acceleration too, and cancels it: the loop d_hat <- d_hat + a (d + (r - 1) v - r d_hat),
  /// r = I / I_t, is stable for 0 < a r < 2 (any vehicle with I_t > I a / 2) and makes the
  /// vehicle answer the laws at low frequency as the model would.
  Status update_attitude(const Scalar& t_s, const Scalar (&rates_rad_s)[3],
                         const Scalar (&model_accel_rad_s2)[3], const Scalar (&bound_rad_s2)[3],
                         const Scalar& dt_s) noexcept {
    bool finite = is_finite(t_s) && is_finite(dt_s);
    for (int i = 0; i < 3; ++i) {
      finite = finite && is_finite(rates_rad_s[i]) && is_finite(model_accel_rad_s2[i]) &&
               is_finite(bound_rad_s2[i]);
    }
    if (!finite) return Status::kNonFiniteInput;
    const Scalar gap = t_s - t_last_att_;
    const bool usable =
        has_sample_att_ && value_of(gap) > 0.0 && value_of(gap) <= 2.0 * value_of(dt_s);
    // The mean of the samples so far until there are attitude_time_constant_s of them, then
    // the first-order filter: a torque present from the start is read within a few steps.
    Scalar a = gap / settings_.attitude_time_constant_s;
    const double first = 1.0 / double(samples_att_ + 1);
    if (value_of(a) < first) a = Scalar(first);
    if (value_of(a) > 1.0) a = Scalar(1);
    for (int i = 0; i < 3; ++i) {
      Scalar& e = estimate_att_(i);
      if (usable) {
        // Eqs. (10)-(12) solved for d [rad/s^2]
        const Scalar implied = (rates_rad_s[i] - rates_last_[i]) / gap - model_accel_rad_s2[i];
        e += a * (implied - e);
      }
      // anti-windup: what the rotors can give
      if (value_of(e) > value_of(bound_rad_s2[i])) e = bound_rad_s2[i];
      if (value_of(e) < -value_of(bound_rad_s2[i])) e = -bound_rad_s2[i];
      rates_last_[i] = rates_rad_s[i];
    }
    if (usable && samples_att_ < (1 << 30)) ++samples_att_;
    t_last_att_ = t_s;
    has_sample_att_ = true;
    return Status::kOk;
  }

  /// The attitude estimate (d_phi, d_theta, d_psi) [rad/s^2] (update_attitude; 0 when it is
  /// not used).
  const Vec3<Scalar>& estimate_attitude_rad_s2() const noexcept { return estimate_att_; }

  /// The vertical estimate [m/s^2] (update_vertical; 0 when it is not used).
  const Scalar& estimate_z_m_s2() const noexcept { return estimate_z_; }

  /// The estimate d_hat in units of u: estimate_m_s2() over the last update's F_z / m.
  const Vec& estimate() const noexcept { return estimate_; }
  /// The estimate as a horizontal acceleration [m/s^2] (what is filtered and bounded).
  const Vec& estimate_m_s2() const noexcept { return estimate_m_s2_; }
  /// The last update() was frozen (anti-windup).
  bool frozen() const noexcept { return frozen_; }
  /// The settings.
  const OffsetFreeSettings<Scalar>& settings() const noexcept { return settings_; }

 private:
  OffsetFreeSettings<Scalar> settings_;
  Vec estimate_ = Vec::Zero();       ///< in units of u
  Vec estimate_m_s2_ = Vec::Zero();  ///< [m/s^2]
  Vec vel_last_ = Vec::Zero();
  Scalar t_last_ = Scalar(0);
  bool has_sample_ = false;
  bool frozen_ = false;
  Scalar estimate_z_ = Scalar(0);  ///< the vertical estimate [m/s^2]
  Scalar z_dot_last_ = Scalar(0);
  Scalar t_last_z_ = Scalar(0);
  bool has_sample_z_ = false;
  Vec3<Scalar> estimate_att_{Scalar(0), Scalar(0), Scalar(0)};  ///< the attitude estimate [rad/s^2]
  Scalar rates_last_[3] = {};
  Scalar t_last_att_ = Scalar(0);
  bool has_sample_att_ = false;
  int samples_att_ = 0;  ///< attitude samples filtered since reset() (the start's mean)
};

/// The Controller's per-tick sums for the estimates above, over each outer step: the thrust's
/// horizontal acceleration (F_z / m times the virtual control of the attitude, Eqs. (38)-(39)),
/// its vertical one (F_z cos(phi) cos(theta) / m, Eq. (29)) and, with `attitude`, the model's
/// angular acceleration (Eqs. (10)-(12) without a disturbance: the rates' coupling terms and
/// the torques over the inertias), each the mean of the attitude at both ends of a tick with
/// the thrust and torques the mixer gave for that tick. The mean over an outer step is what
/// the step's velocity and rate changes would be without a disturbance, the thrust and torques
/// as flown (not as the MPC or the laws asked, so the inner loop's lag and the mixer's clipping
/// are not read as a disturbance). Fixed size, no allocation, noexcept; plain arithmetic (no
/// Eigen expressions: docs/build_cost.md).
template <typename Scalar>
class OffsetFreeTicks {
 public:
  /// The model's mass and inertias (`quad`, assumed valid); `attitude`: also the angular sums.
  OffsetFreeTicks(const QuadParams<Scalar>& quad, bool attitude) noexcept
      : mass_kg_(quad.mass_kg), attitude_(attitude) {
    const Scalar inertia[3] = {quad.Ixx_kgm2, quad.Iyy_kgm2, quad.Izz_kgm2};
    ratio_[0] = (quad.Iyy_kgm2 - quad.Izz_kgm2) / quad.Ixx_kgm2;  // Eq. (21)
    ratio_[1] = (quad.Izz_kgm2 - quad.Ixx_kgm2) / quad.Iyy_kgm2;  // Eq. (30)
    ratio_[2] = (quad.Ixx_kgm2 - quad.Iyy_kgm2) / quad.Izz_kgm2;  // Eq. (31)
    for (int i = 0; i < 3; ++i) inv_inertia_[i] = Scalar(1) / inertia[i];
  }

  /// Forgets the sums and the last tick.
  void reset() noexcept {
    u_last_.setZero();
    thrust_N_ = Scalar(0);
    clear();
    n_z_last_ = Scalar(1);
    for (int i = 0; i < 3; ++i) coupling_last_[i] = torque_accel_[i] = Scalar(0);
    momentum_Nms_ = Scalar(0);
  }

  /// At the start of a tick, on its (filtered) state `x`: adds the tick since the last one
  /// (if `add`: there was one), then keeps this end of it.
  void add_tick(const State<Scalar>& x, bool add) noexcept {
    using namespace state_index;
    using std::cos;
    const Vec2<Scalar> u_att = virtual_control(x(kPhi), x(kTheta), x(kPsi));  // Eqs. (38)-(39)
    const Scalar n_z = cos(x(kPhi)) * cos(x(kTheta));                         // Eq. (29)
    Scalar c[3];
    if (attitude_) coupling(x, c);
    if (add) {
      const Scalar k = Scalar(0.5) * thrust_N_ / mass_kg_;
      horizontal_sum_ += (u_att + u_last_) * k;
      vertical_sum_ += (n_z + n_z_last_) * k;
      if (attitude_) {
        for (int i = 0; i < 3; ++i) {
          angular_sum_[i] += Scalar(0.5) * (c[i] + coupling_last_[i]) + torque_accel_[i];
        }
      }
      ++ticks_;
    }
    u_last_ = u_att;
    n_z_last_ = n_z;
    if (attitude_) {
      for (int i = 0; i < 3; ++i) coupling_last_[i] = c[i];
    }
  }

  /// At the end of a tick: the wrench the mixer gave, [tau_phi, tau_theta, tau_psi] [N m] and
  /// F_z [N], and its rotors' momentum J_r Omega [N m s] (read with `attitude` only).
  void record(const Vec4<Scalar>& wrench_achieved, const Scalar& momentum_Nms) noexcept {
    thrust_N_ = wrench_achieved(3);
    if (!attitude_) return;
    for (int i = 0; i < 3; ++i) torque_accel_[i] = wrench_achieved(i) * inv_inertia_[i];
    momentum_Nms_ = momentum_Nms;
  }

  /// Ticks summed since clear().
  int ticks() const noexcept { return ticks_; }
  /// The mean horizontal acceleration from thrust [m/s^2]; no tick yet: the last tick's
  /// attitude at `accel_m_s2` (F_z / m).
  Vec2<Scalar> mean_horizontal(const Scalar& accel_m_s2) const noexcept {
    return ticks_ > 0 ? Vec2<Scalar>(horizontal_sum_ / Scalar(ticks_))
                      : Vec2<Scalar>(u_last_ * accel_m_s2);
  }
  /// The mean vertical acceleration from thrust [m/s^2]; no tick yet: `fallback_m_s2`.
  Scalar mean_vertical(const Scalar& fallback_m_s2) const noexcept {
    return ticks_ > 0 ? Scalar(vertical_sum_ / Scalar(ticks_)) : Scalar(fallback_m_s2);
  }
  /// The mean model angular acceleration [rad/s^2]; no tick yet: the last tick's torques at
  /// the rates of `x`.
  void mean_angular(const State<Scalar>& x, Scalar (&out)[3]) const noexcept {
    coupling(x, out);
    for (int i = 0; i < 3; ++i) {
      out[i] =
          ticks_ > 0 ? Scalar(angular_sum_[i] / Scalar(ticks_)) : Scalar(out[i] + torque_accel_[i]);
    }
  }
  /// Starts the next outer step's sums (the last tick is kept).
  void clear() noexcept {
    horizontal_sum_.setZero();
    vertical_sum_ = Scalar(0);
    for (int i = 0; i < 3; ++i) angular_sum_[i] = Scalar(0);
    ticks_ = 0;
  }

  /// The thrust the mixer gave on the last tick [N].
  const Scalar& thrust_N() const noexcept { return thrust_N_; }
  /// 1 / I_xx, 1 / I_yy, 1 / I_zz of the model [1/(kg m^2)].
  const Scalar (&inv_inertia() const noexcept)[3] { return inv_inertia_; }

 private:
  /// The angular accelerations of Eqs. (10)-(12) that are not the torques', at the rates of
  /// `x` with the rotor momentum of the last tick [rad/s^2].
  void coupling(const State<Scalar>& x, Scalar (&c)[3]) const noexcept {
    using namespace state_index;
    const Scalar p = x(kPhid), q = x(kThetad), r = x(kPsid);
    c[0] = q * r * ratio_[0] - momentum_Nms_ * inv_inertia_[0] * q;  // Eq. (10)
    c[1] = p * r * ratio_[1] + momentum_Nms_ * inv_inertia_[1] * p;  // Eq. (11)
    c[2] = p * q * ratio_[2];                                        // Eq. (12)
  }

  Scalar mass_kg_;
  bool attitude_;
  Scalar ratio_[3] = {}, inv_inertia_[3] = {};  ///< Eqs. (21), (30), (31); 1 / I [1/(kg m^2)]
  Vec2<Scalar> u_last_ = Vec2<Scalar>::Zero();  ///< the last tick's virtual control
  Scalar n_z_last_ = Scalar(1);                 ///< and its cos(phi) cos(theta)
  Scalar coupling_last_[3] = {};                ///< and its coupling terms [rad/s^2]
  Scalar thrust_N_ = Scalar(0);                 ///< the thrust the mixer gave on it [N]
  Scalar torque_accel_[3] = {};                 ///< its torques over the inertias [rad/s^2]
  Scalar momentum_Nms_ = Scalar(0);             ///< its rotors' J_r Omega [N m s]
  Vec2<Scalar> horizontal_sum_ = Vec2<Scalar>::Zero();  ///< [m/s^2]
  Scalar vertical_sum_ = Scalar(0);                     ///< [m/s^2]
  Scalar angular_sum_[3] = {};                          ///< [rad/s^2]
  int ticks_ = 0;
};

}  // namespace smcmpc
