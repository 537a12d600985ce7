/// @file
/// The integrated SMC-MPC controller of Fig. 2 (paper Sec. III) as one object: the outer MPC
/// (Eqs. (41)-(62)) turns the path into roll and pitch references (Eqs. (63)-(64), ERRATA E10),
/// the inner sliding-mode loop (Eqs. (20)-(35)) tracks them with yaw and altitude, and the mixer
/// (Eqs. (36)-(37), ERRATA E8) turns the wrench into rotor speeds.
///
/// Timing: step() is called at inner_rate_hz. On ticks 0, r, 2r, ... (r = inner_rate_hz /
/// outer_rate_hz, 10 by default) it first runs the outer step; its outputs (phi_r, theta_r and
/// their rates) are held until the next one. Roll and pitch reference rates and accelerations
/// are zero, as the paper says (or, optionally, the reference rate comes from the MPC's own plan).
/// psi_r and z_r with their derivatives come from the trajectory at every inner tick.
///
/// References come either from a Trajectory (step(t, x, traj, out): the window is sampled at the
/// outer steps, yaw and altitude every tick) or from a plain ReferenceInput the caller fills each
/// cycle (step(t, x, ref, out), reference.hpp); on the same samples both give identical outputs.
///
/// For a simulator that evaluates the inner law continuously (ERRATA E9): call outer_step() at
/// the outer rate and inner() inside the right-hand side; inner() is const and a pure function of
/// (t, x, trajectory, held outer output).
///
/// No harness inside: no integrator, no files, no allocation and no throw in step(), outer_step()
/// and inner(). The constructor validates the whole configuration; fields are named
/// "controller.<member>.<field>".
///
/// The configuration (ControllerConfig, ReferenceRates) is in controller_config.hpp, below the
/// designs noise_design.hpp and envelope.hpp; this file includes all three.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "smcmpc/attitude_reference.hpp"
#include "smcmpc/controller_config.hpp"
#include "smcmpc/envelope.hpp"
#include "smcmpc/measurement_filter.hpp"
#include "smcmpc/mixer.hpp"
#include "smcmpc/mpc.hpp"
#include "smcmpc/noise_design.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/reference.hpp"
#include "smcmpc/sensor_noise.hpp"
#include "smcmpc/smc.hpp"
#include "smcmpc/state.hpp"
#include "smcmpc/status.hpp"
#include "smcmpc/trajectory.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// What one inner tick produced, for the plant and for logging.
template <typename Scalar>
struct ControllerOutput {
  Vec4<Scalar> omega_rad_s = Vec4<Scalar>::Zero();  ///< rotor speeds w_1..w_4 [rad/s], Eq. (37)
  Vec2<Scalar> u_xy = Vec2<Scalar>::Zero();         ///< held MPC move [u_x, u_y], Eq. (62)
  Scalar phi_r = Scalar(0), theta_r = Scalar(0);    ///< roll, pitch references [rad]
  Scalar phi_r_dot = Scalar(0), theta_r_dot = Scalar(0);  ///< their rates [rad/s]
  Scalar psi_r = Scalar(0), z_r = Scalar(0);              ///< yaw [rad], altitude [m] references
  /// SMC command [tau_phi, tau_theta, tau_psi] [N m], F_z [N] (Eqs. (22), (27)-(29)).
  Vec4<Scalar> wrench_cmd = Vec4<Scalar>::Zero();
  /// Wrench the clipped rotor speeds produce (Eq. (17)).
  Vec4<Scalar> wrench_achieved = Vec4<Scalar>::Zero();
  Vec4<Scalar> surface = Vec4<Scalar>::Zero();  ///< s_phi, s_theta, s_psi, s_z
  std::uint8_t saturated_low = 0;               ///< bit i: rotor i+1 clipped at 0
  std::uint8_t saturated_high = 0;              ///< bit i: rotor i+1 clipped at w_max
  bool outer_updated = false;                   ///< the MPC ran on this tick
  int qp_iterations = 0;                        ///< of the MPC step on this tick (0 otherwise)
  Status outer_status = Status::kOk;            ///< of the MPC step on this tick (kOk otherwise)
  /// Of the SMC on this tick.
  Status smc_status = Status::kOk;
  /// Of the mixer on this tick.
  Status mixer_status = Status::kOk;
  Status status = Status::kOk;  ///< worst of mpc / smc / mixer this tick
  /// The MPC's move of the latest outer step lies on its bound (the box of Eq. (62) or the
  /// envelope bound of ControllerConfig::agile()); held between outer steps.
  bool envelope_limited = false;
  /// The mixer could not give the commanded wrench and gave part of it up on this tick (any
  /// rotor clipped, or the desaturating mixer gave up yaw torque or more).
  bool mixer_desaturated = false;
  /// The tilt bound of the latest outer step [rad]: asin of the envelope radius s of
  /// docs/envelope.md (Eq. (E2)), or of the box corner of Eq. (62) without the envelope.
  Scalar tilt_bound_rad = Scalar(0);
  /// The half-widths of the box on (u_x, u_y) at the latest outer step (symmetric envelope; the
  /// larger of |u_min|, |u_max| for the paper's box).
  Vec2<Scalar> u_bound = Vec2<Scalar>::Zero();
  /// step() only: the vehicle has left what the controller can hold (ControllerConfig::
  /// loss_of_control); `status` is then Status::kLossOfControl.
  bool loss_of_control = false;
  /// How long the roll/pitch tracking error has been beyond its bound without a break [s].
  Scalar attitude_lost_s = Scalar(0);
  /// How long the position error has been beyond its bound with the MPC's move on its bound [s].
  Scalar position_lost_s = Scalar(0);
  /// ControllerConfig::offset_free: the estimated horizontal acceleration disturbance
  /// (x, y, world frame) of the latest outer step [m/s^2] (0 when off).
  Vec2<Scalar> disturbance_m_s2 = Vec2<Scalar>::Zero();
  /// ControllerConfig::offset_free with offset_free.altitude: the estimated vertical
  /// acceleration disturbance of the latest outer step [m/s^2], cancelled in the altitude law
  /// (0 when off).
  Scalar disturbance_z_m_s2 = Scalar(0);
  /// ControllerConfig::offset_free with offset_free.attitude: the estimated torque disturbance
  /// over the inertia (d_phi, d_theta, d_psi of Eqs. (10)-(12)) of the latest outer step
  /// [rad/s^2], cancelled in the attitude laws (0 when off).
  Vec3<Scalar> disturbance_attitude_rad_s2 = Vec3<Scalar>::Zero();
  /// ControllerConfig::offset_free: the estimate was frozen at the latest outer step (a rotor
  /// was at a limit since the step before: anti-windup).
  bool disturbance_frozen = false;
};
/// @var ControllerOutput::phi_r
/// Roll reference [rad].
/// @var ControllerOutput::phi_r_dot
/// Roll reference rate [rad/s].
/// @var ControllerOutput::psi_r
/// Yaw reference [rad].

namespace detail {
/// Severity used to pick the "worst" status of a tick: data errors first (a non-finite state,
/// then a missing or non-finite reference), then QP/model problems, then guards that were
/// active, then iteration caps.
constexpr int severity(Status s) noexcept {
  switch (s) {
    case Status::kOk:
      return 0;
    case Status::kQpMaxIterations:
      return 1;
    case Status::kTiltLimit:
      return 2;
    case Status::kVirtualControlInfeasible:
      return 3;
    case Status::kTrajectoryNonFinite:
    case Status::kNoReference:  // the MPC had nothing to track: as bad as a NaN reference
      return 5;
    case Status::kNonFiniteInput:
      return 6;
    case Status::kLossOfControl:  // the vehicle itself is lost: above every data problem
      return 7;
    default:
      return 4;
  }
}
constexpr Status worse(Status a, Status b) noexcept { return severity(b) > severity(a) ? b : a; }
}  // namespace detail

/// The outer loop's held output (between outer steps).
template <typename Scalar>
struct OuterHold {
  /// The held MPC move [u_x, u_y] (Eq. (62)).
  Vec2<Scalar> u_xy = Vec2<Scalar>::Zero();
  Scalar phi_r = Scalar(0), theta_r = Scalar(0);          ///< [rad]
  Scalar phi_r_dot = Scalar(0), theta_r_dot = Scalar(0);  ///< [rad/s] (kFromPlan, kFromYaw)
  Scalar t_s = Scalar(0);                                 ///< time of the outer step [s]
  /// Yaw and altitude references at t_s (the fallback for a NaN trajectory or reference).
  InnerReference<Scalar> inner_ref{};
  bool valid = false;           ///< an outer step has run since reset()
  Status status = Status::kOk;  ///< of that outer step
  /// QP iterations of that outer step.
  int qp_iterations = 0;
  bool envelope_limited = false;                ///< u(k) lies on its bound (ControllerOutput)
  Scalar tilt_bound_rad = Scalar(0);            ///< ControllerOutput::tilt_bound_rad
  Vec2<Scalar> u_bound = Vec2<Scalar>::Zero();  ///< ControllerOutput::u_bound
  /// The envelope of the latest outer step (envelope.enabled only).
  EnvelopeBounds<Scalar> envelope{};
  /// ControllerOutput::disturbance_m_s2 and disturbance_frozen (offset_free only).
  Vec2<Scalar> disturbance_m_s2 = Vec2<Scalar>::Zero();
  Scalar disturbance_z_m_s2 = Scalar(0);  ///< ControllerOutput::disturbance_z_m_s2
  /// ControllerOutput::disturbance_attitude_rad_s2.
  Vec3<Scalar> disturbance_attitude_rad_s2 = Vec3<Scalar>::Zero();
  bool disturbance_frozen = false;  ///< ControllerOutput::disturbance_frozen
};
/// @var OuterHold::phi_r
/// Held roll reference [rad].
/// @var OuterHold::phi_r_dot
/// Its rate [rad/s] (kFromPlan, kFromYaw).

/// The cascade of Fig. 2.
template <typename Scalar, int N = 10>
class Controller {
 public:
  /// The outer MPC.
  using MpcType = Mpc<Scalar, N>;
  /// What step(t, x, ref, out) reads (reference.hpp).
  using Reference = ReferenceInput<Scalar, N>;

  /// Validates the whole configuration (throws ConfigError listing every bad field, named
  /// "controller.<member>.<field>"), then builds the SMC, the mixer and the MPC (Q_f from
  /// Eq. (60), QP Hessian factorised).
  explicit Controller(const ControllerConfig<Scalar>& config)
      : config_(validated(config)),
        smc_(config.quad, config.smc, config.smc_options),
        mixer_(config.make_mixer()),
        mpc_(config.quad, config.mpc, config.mpc_options),
        ratio_(config.rate_ratio()),
        filter_(config.measurement_filter, Scalar(1) / config.inner_rate_hz),
        observer_(config.offset_free),
        tick_sums_(config.quad, config.offset_free.enabled && config.offset_free.attitude) {
    tick_s_ = Scalar(1) / config_.inner_rate_hz;
    // The loss-of-control times as whole ticks: "held longer than hold_s" is "more than
    // hold_s / T ticks" (the 1e-9 absorbs the rounding of a hold that is a whole number of
    // ticks, so 0.2 s at 1 kHz is 200 ticks, reported on the 201st).
    attitude_hold_ticks_ = hold_ticks(config_.loss_of_control.attitude_hold_s);
    position_hold_ticks_ = hold_ticks(config_.loss_of_control.position_hold_s);
    set_attitude_bound();
    reset();
  }

  /// Every problem with `config`, as the constructor would report it, without throwing (also
  /// with -fno-exceptions). Allocates.
  static ConfigIssues check(const ControllerConfig<Scalar>& config) {
    const std::string p = "controller";
    ConfigIssues issues = config.check_wiring(p);
    auto add = [&issues](const ConfigIssues& more) {
      issues.insert(issues.end(), more.begin(), more.end());
    };
    add(config.quad.check(p + ".quad"));
    add(config.smc.check(p + ".smc"));
    add(config.smc_options.check(p + ".smc_options"));
    add(MpcType::Model::with_horizon(config.mpc).check(p + ".mpc"));  // horizon 0: N
    add(config.mpc_options.check(p + ".mpc_options"));
    add(config.measurement_filter.check(p + ".measurement_filter"));
    if (config.rotor_layout == RotorLayout::kAirframe) {
      // The laws' model and the airframe the mixer uses must be one vehicle.
      const QuadParams<Scalar> m = config.airframe.model();
      if (!(value_of(config.quad.mass_kg) == value_of(m.mass_kg))) {
        issues.push_back({p + ".quad.mass_kg", value_of(config.quad.mass_kg),
                          "must equal " + p +
                              ".airframe.mass_kg = " + detail::fmt(value_of(m.mass_kg), 6) +
                              " with rotor_layout airframe (set_airframe() sets both)"});
      }
    }
    if (!issues.empty()) return issues;
    // The members' own construction-time checks (the SMC's sampled-data check of ERRATA E9,
    // the MPC's horizon and DARE), renamed into the controller's namespace.
    add(Smc<Scalar>::check(config.quad, config.smc, config.smc_options, p + "."));
    add(MpcType::check(config.quad, config.mpc, config.mpc_options, p + "."));
    return issues;
  }

  // ---------------------------------------------------------------- real-time interface

  /// One inner tick (call at inner_rate_hz). On ticks 0, r, 2r, ... the outer MPC runs first.
  /// NaN/Inf in t or x: nothing runs, `out` is the last safe command (rotor speeds and signals
  /// of the last good tick; hover before the first) with status kNonFiniteInput, and a due outer
  /// step runs on the next good tick.
  Status step(const Scalar& t_s, const State<Scalar>& x, const Trajectory<Scalar>& traj,
              ControllerOutput<Scalar>& out) noexcept {
    return step_impl(t_s, x, traj, out);
  }

  /// The same tick on references the caller gives directly: `ref.window` (read only when the
  /// MPC runs on this tick, see outer_due()) and `ref.inner` (every tick). A non-finite window
  /// keeps the MPC's last good one (or holds the current position before the first), a
  /// non-finite `ref.inner` falls back to the one of the last outer step; both report
  /// kTrajectoryNonFinite, exactly as a trajectory giving NaN.
  Status step(const Scalar& t_s, const State<Scalar>& x, const Reference& ref,
              ControllerOutput<Scalar>& out) noexcept {
    return step_impl(t_s, x, ref, out);
  }

  /// True if the next step() runs the outer MPC (and so reads ReferenceInput::window).
  bool outer_due() const noexcept { return outer_pending_ || (tick_ % ratio_ == 0); }

  /// The outer half: samples the reference window (ERRATA E11), runs the MPC (with the thrust
  /// fed back only under ThrustModel::kScheduled), turns u(k) into (phi_r, theta_r) and holds
  /// them. NaN/Inf state: kNonFiniteInput, hold unchanged.
  Status outer_step(const Scalar& t_s, const State<Scalar>& x,
                    const Trajectory<Scalar>& traj) noexcept {
    if (!is_finite(t_s) || !all_finite(x)) return Status::kNonFiniteInput;
    typename MpcType::ReferenceWindow w;
    const Status sw = MpcType::sample_reference(traj, t_s, config_.mpc.dt_s, w);  // ERRATA E11
    TrajectoryPoint<Scalar> p;
    if (config_.acceleration_feedforward) {
      Eigen::Matrix<Scalar, 2, N> acc;
      for (int i = 0; i < N; ++i) {
        traj.evaluate(t_s + Scalar(i) * config_.mpc.dt_s + config_.feedforward_lead_s, p);
        acc.col(i) << p.acc_m_s2(0), p.acc_m_s2(1);
      }
      feed_forward(acc);
    }
    traj.evaluate(t_s, p);
    return outer_core(t_s, x, w, sw, InnerReference<Scalar>::from(p), point_finite(p));
  }

  /// The outer half on a window the caller gives (ref.window; ref.inner is the fallback held
  /// for the inner loop). NaN/Inf state: kNonFiniteInput, hold unchanged.
  Status outer_step(const Scalar& t_s, const State<Scalar>& x, const Reference& ref) noexcept {
    if (!is_finite(t_s) || !all_finite(x)) return Status::kNonFiniteInput;
    const Status sw = all_finite(ref.window) ? Status::kOk : Status::kTrajectoryNonFinite;
    if (config_.acceleration_feedforward) feed_forward(ref.acceleration);
    return outer_core(t_s, x, ref.window, sw, ref.inner, ref.inner.finite());
  }

  /// The inner half: SMC (Eqs. (20)-(35)) on the held roll/pitch references and the path's
  /// yaw and altitude at t, then the mixer (Eqs. (36)-(37)). const: changes nothing, so it can
  /// be evaluated inside an ODE right-hand side. A NaN trajectory falls back to the yaw and
  /// altitude references held at the last outer step (kTrajectoryNonFinite); a NaN state gives
  /// the SMC's safe hover wrench (kNonFiniteInput). Leaves outer_updated, qp_iterations and
  /// outer_status at false / 0 / kOk.
  Status inner(const Scalar& t_s, const State<Scalar>& x, const Trajectory<Scalar>& traj,
               ControllerOutput<Scalar>& out) const noexcept {
    TrajectoryPoint<Scalar> p;
    traj.evaluate(t_s, p);
    return inner_core(t_s, x, InnerReference<Scalar>::from(p), point_finite(p), out);
  }

  /// The inner half on yaw and altitude references the caller gives (same fallbacks).
  Status inner(const Scalar& t_s, const State<Scalar>& x, const InnerReference<Scalar>& ref,
               ControllerOutput<Scalar>& out) const noexcept {
    return inner_core(t_s, x, ref, ref.finite(), out);
  }
  /// The inner half on the `inner` part of a ReferenceInput (same fallbacks).
  Status inner(const Scalar& t_s, const State<Scalar>& x, const Reference& ref,
               ControllerOutput<Scalar>& out) const noexcept {
    return inner(t_s, x, ref.inner, out);
  }

  /// Back to the state after construction: tick 0, level references, no warm start, hover as
  /// the last safe command. The model (Q_f, H) is kept, also a rescheduled one.
  void reset() noexcept {
    tick_ = 0;
    outer_pending_ = false;
    filter_.reset();
    hold_ = OuterHold<Scalar>{};
    attitude_lost_ticks_ = 0;
    position_lost_ticks_ = 0;
    observer_.reset();
    rotor_limited_ = false;
    tick_sums_.reset();
    accel_model_ = accel_now_ = vert_accel_ = config_.quad.g_m_s2;
    mpc_.reset();
    mpc_.clear_input_bounds();
    mpc_.clear_input_reference();
    last_safe_ = ControllerOutput<Scalar>{};
    const Vec4<Scalar> hover(Scalar(0), Scalar(0), Scalar(0), config_.quad.hover_thrust_N());
    MixerOutput<Scalar> mo;
    (void)mixer_.mix(hover, mo);
    last_safe_.omega_rad_s = mo.omega_rad_s;
    last_safe_.wrench_cmd = hover;
    last_safe_.wrench_achieved = mo.wrench_achieved;
    last_safe_.saturated_low = mo.saturated_low;
    last_safe_.saturated_high = mo.saturated_high;
  }

  // ---------------------------------------------------------------- inspection

  /// The configuration, as validated by the constructor.
  const ControllerConfig<Scalar>& config() const noexcept { return config_; }
  /// The outer loop's held output.
  const OuterHold<Scalar>& hold() const noexcept { return hold_; }
  /// The output of the last tick with finite rotor speeds (hover before the first).
  const ControllerOutput<Scalar>& last_safe_output() const noexcept { return last_safe_; }
  /// The outer MPC.
  const MpcType& mpc() const noexcept { return mpc_; }
  /// The inner sliding-mode law.
  const Smc<Scalar>& smc() const noexcept { return smc_; }
  /// The mixer.
  const Mixer<Scalar>& mixer() const noexcept { return mixer_; }
  /// Inner ticks per outer step.
  int rate_ratio() const noexcept { return ratio_; }
  /// Number of step() calls since reset().
  std::int64_t tick() const noexcept { return tick_; }

 private:
  static const ControllerConfig<Scalar>& validated(const ControllerConfig<Scalar>& c) {
    throw_if_invalid(check(c));
    return c;
  }

  /// step() for either source of references (Trajectory or Reference).
  template <typename Source>
  Status step_impl(const Scalar& t_s, const State<Scalar>& x, const Source& src,
                   ControllerOutput<Scalar>& out) noexcept {
    const bool due = outer_due();
    ++tick_;
    if (!is_finite(t_s) || !all_finite(x)) {
      outer_pending_ = due;
      out = last_safe_;
      out.outer_updated = false;
      out.qp_iterations = 0;
      out.outer_status = Status::kOk;
      out.status = Status::kNonFiniteInput;
      return out.status;
    }
    const State<Scalar>& xm = filter_.apply(x);  // measurement_filter (off: x itself)
    if (config_.offset_free.enabled) tick_sums_.add_tick(xm, tick_ > 1);
    Status so = Status::kOk;
    if (due) {
      so = outer_step(t_s, xm, src);
      outer_pending_ = false;
    }
    const Status si = inner(t_s, xm, src, out);
    if ((out.saturated_low | out.saturated_high) != 0) rotor_limited_ = true;
    tick_sums_.record(out.wrench_achieved,
                      config_.offset_free.enabled && config_.offset_free.attitude
                          ? mixer_.rotor_momentum_Nms(out.omega_rad_s)
                          : Scalar(0));
    out.outer_updated = due;
    out.qp_iterations = due ? hold_.qp_iterations : 0;
    out.outer_status = so;
    out.status = detail::worse(si, so);
    watch_loss_of_control(xm, out);
    if (all_finite(out.omega_rad_s)) last_safe_ = out;
    return out.status;
  }

  /// A loss-of-control hold [s] in whole ticks of tick_s_ (construction only; the hold is
  /// finite and non-negative, checked).
  std::int64_t hold_ticks(const Scalar& hold_s) const noexcept {
    const double n = std::floor(value_of(hold_s) / value_of(tick_s_) + 1e-9);
    return n < 1e15 ? std::int64_t(n) : std::int64_t(1e15);
  }
  /// One more tick of a criterion's timer (bounded: it stops counting at 2^62).
  static std::int64_t count(std::int64_t ticks) noexcept {
    return ticks < (std::int64_t(1) << 62) ? ticks + 1 : ticks;
  }

  /// ControllerConfig::loss_of_control on this tick's (filtered) state: the criteria's timers
  /// run while they hold and restart when they break; past its time either one sets
  /// kLossOfControl.
  void watch_loss_of_control(const State<Scalar>& x, ControllerOutput<Scalar>& out) noexcept {
    using namespace state_index;
    using std::abs;
    using std::sqrt;
    const LossOfControlSettings<Scalar>& l = config_.loss_of_control;
    if (!l.enabled) return;
    const double e_att = std::max(std::abs(value_of(x(kPhi)) - value_of(out.phi_r)),
                                  std::abs(value_of(x(kTheta)) - value_of(out.theta_r)));
    attitude_lost_ticks_ = e_att > value_of(l.attitude_error_rad) ? count(attitude_lost_ticks_) : 0;
    const auto& w = mpc_.reference();  // the window of the latest outer step: column 0 is now
    const double ex = value_of(x(kX)) - value_of(w(0, 0)), ey = value_of(x(kY)) - value_of(w(2, 0));
    const bool far = std::sqrt(ex * ex + ey * ey) > value_of(l.position_error_m);
    position_lost_ticks_ =
        far && hold_.envelope_limited && mpc_.has_reference() ? count(position_lost_ticks_) : 0;
    out.attitude_lost_s = Scalar(double(attitude_lost_ticks_)) * tick_s_;
    out.position_lost_s = Scalar(double(position_lost_ticks_)) * tick_s_;
    out.loss_of_control =
        attitude_lost_ticks_ > attitude_hold_ticks_ || position_lost_ticks_ > position_hold_ticks_;
    if (out.loss_of_control) out.status = detail::worse(out.status, Status::kLossOfControl);
  }

  /// The outer step on a window `w` (status `sw` of its sampling) and the inner references at
  /// t_s (`inner_now`, finite if `inner_ok`). t_s and x are finite.
  Status outer_core(const Scalar& t_s, const State<Scalar>& x,
                    const typename MpcType::ReferenceWindow& w, Status sw,
                    const InnerReference<Scalar>& inner_now, bool inner_ok) noexcept {
    using namespace state_index;
    Status st = Status::kOk;
    const bool scheduled = config_.mpc_options.thrust_model == ThrustModel::kScheduled;
    ControllerOutput<Scalar> now;
    if (scheduled || config_.envelope.enabled) {
      // What the inner loop and the mixer would do now with the held references.
      (void)inner_core(t_s, x, inner_now, inner_ok, now);
    }
    // The latest achieved thrust (ERRATA E7).
    if (scheduled) st = detail::worse(st, mpc_.update_thrust(now.wrench_achieved(3)));
    const typename MpcType::Xi xi = MpcType::xi_from_state(x);  // Eq. (43)
    // ERRATA E11: a non-finite window keeps the last good one.
    const Status sr = sw == Status::kOk ? mpc_.set_reference(w) : sw;
    if (sr != Status::kOk && !mpc_.has_reference()) {
      // No good window yet: hold the current position, zero velocity.
      typename MpcType::ReferenceWindow here;
      for (int i = 0; i <= N; ++i) here.col(i) << xi(0), Scalar(0), xi(2), Scalar(0);
      (void)mpc_.set_reference(here);
    }
    st = detail::worse(st, sr);
    if (config_.envelope.enabled) set_envelope(x, now);
    // The move's box: the envelope's (set_envelope) or that of Eq. (62).
    const Vec2<Scalar> lo = config_.envelope.enabled
                                ? Vec2<Scalar>(-hold_.envelope.half_width)
                                : mpc_.model().lower_bounds().template head<2>();
    const Vec2<Scalar> hi = config_.envelope.enabled
                                ? Vec2<Scalar>(hold_.envelope.half_width)
                                : mpc_.model().upper_bounds().template head<2>();
    if (config_.offset_free.enabled) offset_free_bounds(t_s, x, xi, lo, hi);
    Vec2<Scalar> u;
    const Status sm = mpc_.step(xi, u);  // Eqs. (61)-(62)
    st = detail::worse(st, sm);
    {
      // The MPC's move on its bound: within a millionth of the box's width (the QP lands
      // exactly on it); with offset_free the plan w in its box (offset_free_bounds).
      const Vec2<Scalar>& blo = config_.offset_free.enabled ? plan_lo_ : lo;
      const Vec2<Scalar>& bhi = config_.offset_free.enabled ? plan_hi_ : hi;
      bool on = false;
      for (int i = 0; i < 2; ++i) {
        const double eps = 1e-6 * (value_of(bhi(i)) - value_of(blo(i))) + 1e-12;
        on = on || value_of(u(i)) <= value_of(blo(i)) + eps ||
             value_of(u(i)) >= value_of(bhi(i)) - eps;
      }
      hold_.envelope_limited = on;
    }
    if (config_.offset_free.enabled) {  // the move from w (Eq. (44)), within the move's box
      u = move_from_plan(u);
      for (int i = 0; i < 2; ++i) {
        if (value_of(u(i)) < value_of(lo(i))) u(i) = lo(i);
        if (value_of(u(i)) > value_of(hi(i))) u(i) = hi(i);
      }
    }
    rotor_limited_ = false;
    {
      using std::abs;
      using std::asin;
      using std::sqrt;
      for (int i = 0; i < 2; ++i) {
        hold_.u_bound(i) = value_of(hi(i)) > -value_of(lo(i)) ? hi(i) : Scalar(-lo(i));
      }
      Scalar r = sqrt(hold_.u_bound.squaredNorm());
      if (value_of(r) > 1.0) r = Scalar(1);
      hold_.tilt_bound_rad = config_.envelope.enabled ? hold_.envelope.tilt_bound_rad : asin(r);
    }
    AttitudeAngles<Scalar> ang;
    const Status sa = attitude_reference(u, x(kPsi), config_.attitude_mode, ang);  // (63)-(64)
    st = detail::worse(st, sa);
    if (sa == Status::kNonFiniteInput) ang = AttitudeAngles<Scalar>{};
    hold_.u_xy = u;
    hold_.phi_r = ang.phi_rad;
    hold_.theta_r = ang.theta_rad;
    hold_.phi_r_dot = Scalar(0);
    hold_.theta_r_dot = Scalar(0);
    if (config_.reference_rates == ReferenceRates::kFromPlan) plan_rates(x(kPsi), ang);
    if (config_.reference_rates == ReferenceRates::kFromYaw && inner_ok) {
      yaw_rates(u, x(kPsi), inner_now.psi_dot_rad_s, ang);
    }
    hold_.t_s = t_s;
    if (inner_ok) hold_.inner_ref = inner_now;
    hold_.valid = true;
    hold_.status = st;
    hold_.qp_iterations = mpc_.qp_iterations();
    return st;
  }

  /// The inner step on yaw and altitude references `r_in` (used only if `r_ok` and t_s finite;
  /// else the held ones, kTrajectoryNonFinite).
  Status inner_core(const Scalar& t_s, const State<Scalar>& x, const InnerReference<Scalar>& r_in,
                    bool r_ok, ControllerOutput<Scalar>& out) const noexcept {
    Status st = Status::kOk;
    const bool use_in = is_finite(t_s) && r_ok;
    const InnerReference<Scalar>& r = use_in ? r_in : hold_.inner_ref;
    if (!use_in) st = Status::kTrajectoryNonFinite;
    SmcReference<Scalar> ref;
    ref.phi = hold_.phi_r;
    ref.theta = hold_.theta_r;
    if (config_.reference_rates != ReferenceRates::kZero && is_finite(t_s)) {
      const Scalar tau = t_s - hold_.t_s;  // first-order hold between outer steps
      ref.phi = hold_.phi_r + hold_.phi_r_dot * tau;
      ref.theta = hold_.theta_r + hold_.theta_r_dot * tau;
      ref.phi_dot = hold_.phi_r_dot;
      ref.theta_dot = hold_.theta_r_dot;
    }
    ref.psi = r.psi_rad;
    ref.psi_dot = r.psi_dot_rad_s;
    ref.psi_ddot = r.psi_ddot_rad_s2;
    ref.z = r.z_m;
    ref.z_dot = r.z_dot_m_s;
    // offset_free.altitude: the estimated vertical disturbance cancelled (Eq. (29)).
    ref.z_ddot = r.z_ddot_m_s2 - hold_.disturbance_z_m_s2;
    // offset_free.attitude: the estimated torque disturbances cancelled (Eqs. (22), (27), (28)).
    ref.phi_ddot -= hold_.disturbance_attitude_rad_s2(0);
    ref.theta_ddot -= hold_.disturbance_attitude_rad_s2(1);
    ref.psi_ddot -= hold_.disturbance_attitude_rad_s2(2);
    SmcOutput<Scalar> so;
    out.smc_status = smc_.step(x, ref, so);  // Eqs. (20)-(35)
    MixerOutput<Scalar> mo;
    out.mixer_status = mixer_.mix(so.wrench, mo);  // Eqs. (36)-(37), ERRATA E8
    out.omega_rad_s = mo.omega_rad_s;
    out.u_xy = hold_.u_xy;
    out.phi_r = ref.phi;
    out.theta_r = ref.theta;
    out.phi_r_dot = ref.phi_dot;
    out.theta_r_dot = ref.theta_dot;
    out.psi_r = ref.psi;
    out.z_r = ref.z;
    out.wrench_cmd = so.wrench;
    out.wrench_achieved = mo.wrench_achieved;
    out.surface = so.surface;
    out.saturated_low = mo.saturated_low;
    out.saturated_high = mo.saturated_high;
    out.mixer_desaturated = mo.desaturated;
    out.envelope_limited = hold_.envelope_limited;
    out.tilt_bound_rad = hold_.tilt_bound_rad;
    out.u_bound = hold_.u_bound;
    out.disturbance_m_s2 = hold_.disturbance_m_s2;
    out.disturbance_z_m_s2 = hold_.disturbance_z_m_s2;
    out.disturbance_attitude_rad_s2 = hold_.disturbance_attitude_rad_s2;
    out.disturbance_frozen = hold_.disturbance_frozen;
    out.outer_updated = false;
    out.qp_iterations = 0;
    out.outer_status = Status::kOk;
    st = detail::worse(st, out.smc_status);
    st = detail::worse(st, out.mixer_status);
    out.status = st;
    return st;
  }

  static bool point_finite(const TrajectoryPoint<Scalar>& p) noexcept {
    return all_finite(p.pos_m) && all_finite(p.vel_m_s) && all_finite(p.acc_m_s2) &&
           is_finite(p.yaw_rad) && is_finite(p.yaw_rate_rad_s) && is_finite(p.yaw_acc_rad_s2);
  }

  /// The envelope bounds of docs/envelope.md (Eqs. (E1)-(E4)) from the altitude law's vertical
  /// acceleration in `now` (Eq. (29): F_z cos(phi) cos(theta) / m) and the direction of demand:
  /// the last move plus the reference's acceleration over the first model step, in units of u.
  void set_envelope(const State<Scalar>& x, const ControllerOutput<Scalar>& now) noexcept {
    using namespace state_index;
    using std::cos;
    const Scalar a_z =
        now.wrench_cmd(3) * cos(x(kPhi)) * cos(x(kTheta)) / config_.quad.mass_kg;  // Eq. (29)
    const auto& w = mpc_.reference();
    const Scalar k = Scalar(1) / (config_.mpc.dt_s * config_.quad.g_m_s2);
    const Vec2<Scalar> d(hold_.u_xy(0) + (w(1, 1) - w(1, 0)) * k,
                         hold_.u_xy(1) + (w(3, 1) - w(3, 0)) * k);
    hold_.envelope = envelope_bounds(config_.envelope, config_.quad, a_z, d);
    (void)mpc_.set_input_bounds(-hold_.envelope.half_width, hold_.envelope.half_width);
  }

  /// ControllerConfig::offset_free: the move u for the MPC's plan w. The MPC plans the total
  /// horizontal acceleration (F_z / m)_model w of Eq. (44); less the estimated disturbance a_hat
  /// that is the acceleration a the thrust must give. At the vertical acceleration G the thrust
  /// holds now (F_z cos(phi) cos(theta) / m, Eq. (29), which the altitude law keeps), the thrust
  /// direction with horizontal part u gives G u / sqrt(1 - |u|^2) (Eqs. (38)-(39)), so
  ///   u = a / sqrt(|a|^2 + G^2).
  /// Two simpler maps were measured and left (docs/offset-free.md): u = w - a_hat / (F_z / m)
  /// with the model's thrust, which is rescheduled only when 1 % off (reschedule_rel_tol), so a
  /// wind's share of the move was up to 1 % wrong and the estimate chased it; and the tangent
  /// u = a / (F_z / m)_now, which at a tilt held against 0.3 g of wind is 10 % short of the
  /// acceleration a change of u gives (1 / (1 - u^2): the thrust grows with the tilt to hold
  /// the altitude): 0.63 against 0.40 mm calm on the 10 s eight with that wind across it.
  Vec2<Scalar> move_from_plan(const Vec2<Scalar>& w) const noexcept {
    using std::sqrt;
    const Vec2<Scalar> a = w * accel_model_ - observer_.estimate_m_s2();  // [m/s^2]
    return a / sqrt(a.squaredNorm() + vert_accel_ * vert_accel_);
  }

  /// offset_free.attitude, at construction: the estimate's bound per axis [rad/s^2],
  /// bound_fraction of the torque the rotors can give from hover in both directions without
  /// one leaving [w_min^2, w_max^2] (Eq. (36)), over the inertia.
  void set_attitude_bound() noexcept {
    const QuadParams<Scalar>& q = config_.quad;
    const auto& Minv = mixer_.M_inv();
    const auto& wsq_max = mixer_.omega_sq_max_per_rotor();
    const auto& wsq_min = mixer_.omega_sq_min_per_rotor();
    const double hover_N = value_of(q.hover_thrust_N());
    for (int i = 0; i < 3; ++i) {
      double t = -1.0;  // [N m]; none found: 0
      for (int j = 0; j < 4; ++j) {
        const double d = value_of(Minv(j, i)), h = value_of(Minv(j, 3)) * hover_N;  // (36)
        if (d == 0.0) continue;
        const double up = (value_of(wsq_max(j)) - h) / std::abs(d);
        const double down = (h - value_of(wsq_min(j))) / std::abs(d);
        const double m = std::max(0.0, std::min(up, down));
        t = t < 0.0 ? m : std::min(t, m);
      }
      attitude_bound_[i] = config_.offset_free.bound_fraction * Scalar(std::max(t, 0.0)) *
                           tick_sums_.inv_inertia()[i];
    }
  }

  /// ControllerConfig::offset_free (disturbance_observer.hpp): updates the estimate from the
  /// velocity change since the last outer step and the thrust's acceleration meanwhile (the
  /// ticks' sums, OffsetFreeTicks: what the inner loop achieved, not what the MPC
  /// asked, so its lag is not read as a disturbance; frozen if a rotor was at a limit), and
  /// sets the plan's box: the MPC plans the total acceleration of Eq. (44) with the disturbance
  /// matched, and move_from_plan turns it into the move.
  void offset_free_bounds(const Scalar& t_s, const State<Scalar>& x, const typename MpcType::Xi& xi,
                          const Vec2<Scalar>& lo, const Vec2<Scalar>& hi) noexcept {
    using namespace state_index;
    accel_model_ = mpc_.model_thrust_N() / config_.quad.mass_kg;  // Eq. (44) as planned
    accel_now_ = accel_model_;
    if (tick_ > 1) {  // the thrust of the last tick, within the model's band (ERRATA E7)
      const MpcOptions<Scalar>& o = config_.mpc_options;
      const Scalar g = config_.quad.g_m_s2;
      accel_now_ = tick_sums_.thrust_N() / config_.quad.mass_kg;
      const Scalar a_min = o.thrust_band_min * g, a_max = o.thrust_band_max * g;
      if (value_of(accel_now_) < value_of(a_min)) accel_now_ = a_min;
      if (value_of(accel_now_) > value_of(a_max)) accel_now_ = a_max;
    }
    {
      using std::cos;
      vert_accel_ = accel_now_ * cos(x(kPhi)) * cos(x(kTheta));  // Eq. (29) [m/s^2]
      if (!(value_of(vert_accel_) > 0.0)) vert_accel_ = config_.quad.g_m_s2;
    }
    // The thrust's mean horizontal acceleration since the last outer step (the ticks' sum of
    // OffsetFreeTicks); none yet (the first step): the model's at this attitude.
    const Vec2<Scalar> a_thrust = tick_sums_.mean_horizontal(accel_now_);
    if (config_.offset_free.altitude) {
      // The vertical estimate, bounded by what the thrust band of ERRATA E7 can hold.
      const MpcOptions<Scalar>& o = config_.mpc_options;
      const Scalar g = config_.quad.g_m_s2;
      const Scalar a_z = tick_sums_.mean_vertical(vert_accel_);
      (void)observer_.update_vertical(t_s, x(kZd), a_z, g, -(o.thrust_band_max - Scalar(1)) * g,
                                      (Scalar(1) - o.thrust_band_min) * g, config_.mpc.dt_s,
                                      rotor_limited_);
      hold_.disturbance_z_m_s2 = observer_.estimate_z_m_s2();
    }
    if (config_.offset_free.attitude) {
      // The model's mean angular acceleration since the last step; none yet: the torques of
      // the last tick at these rates.
      const Scalar rates[3] = {x(kPhid), x(kThetad), x(kPsid)};
      Scalar model[3];
      tick_sums_.mean_angular(x, model);
      (void)observer_.update_attitude(t_s, rates, model, attitude_bound_, config_.mpc.dt_s);
      for (int k = 0; k < 3; ++k) {
        hold_.disturbance_attitude_rad_s2(k) = observer_.estimate_attitude_rad_s2()(k);
      }
    }
    tick_sums_.clear();
    (void)observer_.update(t_s, Vec2<Scalar>(xi(1), xi(3)), a_thrust, accel_now_, lo, hi,
                           config_.mpc.dt_s, rotor_limited_);
    // The plan's box: (F_z / m)_model w - a_hat = (F_z / m)_now u for u in [lo, hi], the
    // move's box at the thrust of now (move_from_plan is that map at the current tilt).
    const Vec2<Scalar>& a_hat = observer_.estimate_m_s2();
    plan_lo_ = (lo * accel_now_ + a_hat) / accel_model_;
    plan_hi_ = (hi * accel_now_ + a_hat) / accel_model_;
    (void)mpc_.set_input_bounds(plan_lo_, plan_hi_);
    hold_.disturbance_m_s2 = observer_.estimate_m_s2();
    hold_.disturbance_frozen = observer_.frozen();
  }

  /// ControllerConfig::acceleration_feedforward: the path's acceleration over the horizon as
  /// the MPC's input reference, in units of u (over F_z / m, Eq. (44)). A non-finite sample is
  /// refused by the MPC and the last good reference kept.
  void feed_forward(const Eigen::Matrix<Scalar, 2, N>& acc_m_s2) noexcept {
    typename MpcType::InputSeq ur;
    const Scalar k = config_.quad.mass_kg / mpc_.model_thrust_N();  // 1 / (F_z / m)
    for (int i = 0; i < N; ++i) ur.template segment<2>(2 * i) = acc_m_s2.col(i) * k;
    (void)mpc_.set_input_reference(ur);
  }

  /// ReferenceRates::kFromYaw: the rates of the held move's angles as the yaw turns at the
  /// path's rate (Eqs. (63)-(64) at psi and at psi + psi_r_dot dt).
  void yaw_rates(const Vec2<Scalar>& u, const Scalar& psi, const Scalar& psi_dot,
                 const AttitudeAngles<Scalar>& now) noexcept {
    const Scalar dt = config_.mpc.dt_s;
    AttitudeAngles<Scalar> next;
    if (attitude_reference(u, psi + psi_dot * dt, config_.attitude_mode, next) ==
        Status::kNonFiniteInput) {
      return;
    }
    hold_.phi_r_dot = (next.phi_rad - now.phi_rad) / dt;
    hold_.theta_r_dot = (next.theta_rad - now.theta_rad) / dt;
  }

  /// ReferenceRates::kFromPlan: the angle rates implied by the planned u(k+1) at the same yaw.
  void plan_rates(const Scalar& psi, const AttitudeAngles<Scalar>& now) noexcept {
    if (N < 2) return;
    Vec2<Scalar> u1 = mpc_.solution().template segment<2>(N >= 2 ? 2 : 0);
    if (config_.offset_free.enabled) u1 = move_from_plan(u1);
    AttitudeAngles<Scalar> next;
    if (attitude_reference(u1, psi, config_.attitude_mode, next) == Status::kNonFiniteInput) {
      return;
    }
    const Scalar dt = config_.mpc.dt_s;
    hold_.phi_r_dot = (next.phi_rad - now.phi_rad) / dt;
    hold_.theta_r_dot = (next.theta_rad - now.theta_rad) / dt;
  }

  ControllerConfig<Scalar> config_;
  Smc<Scalar> smc_;
  Mixer<Scalar> mixer_;
  MpcType mpc_;
  int ratio_;
  std::int64_t tick_ = 0;
  bool outer_pending_ = false;
  OuterHold<Scalar> hold_{};
  Scalar tick_s_ = Scalar(0);  ///< 1 / inner_rate_hz [s]
  /// offset_free: a rotor was at a limit on some tick since the last outer step.
  bool rotor_limited_ = false;
  /// offset_free: F_z / m of the MPC's model and of the last tick's thrust, at the latest outer
  /// step [m/s^2] (move_from_plan).
  Scalar accel_model_ = Scalar(1), accel_now_ = Scalar(1);
  /// offset_free: the plan's box at the latest outer step (offset_free_bounds).
  Vec2<Scalar> plan_lo_ = Vec2<Scalar>::Zero(), plan_hi_ = Vec2<Scalar>::Zero();
  Scalar vert_accel_ = Scalar(1);  ///< offset_free: the thrust's vertical acceleration then
  /// offset_free.attitude: the estimate's bound [rad/s^2] (set_attitude_bound).
  Scalar attitude_bound_[3] = {};
  std::int64_t attitude_lost_ticks_ = 0;  ///< loss_of_control: ticks the attitude criterion held
  std::int64_t position_lost_ticks_ = 0;  ///< loss_of_control: ticks the position criterion held
  std::int64_t attitude_hold_ticks_ = 0;  ///< attitude_hold_s in whole ticks
  std::int64_t position_hold_ticks_ = 0;  ///< position_hold_s in whole ticks
  ControllerOutput<Scalar> last_safe_{};
  MeasurementFilter<Scalar> filter_;
  DisturbanceObserver<Scalar> observer_;  ///< offset_free: the disturbance estimate
  OffsetFreeTicks<Scalar> tick_sums_;     ///< offset_free: the ticks' sums for it
};

/// The controller in double at the paper's horizon N = 10.
using ControllerD = Controller<double, 10>;

#ifdef SMCMPC_EXTERN_TEMPLATES  // see mpc.hpp
extern template class Controller<double, 10>;
#endif

}  // namespace smcmpc
