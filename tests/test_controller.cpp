// Tests for include/smcmpc/controller.hpp: the cascade of Fig. 2 (outer MPC, inner SMC, mixer).
#include "smcmpc/controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "smcmpc/dynamics.hpp"  // the plant, for the closed-loop tests
#include "test_support.hpp"

// Every member compiled for float too (double is instantiated once, in src/instances.cpp).
namespace smcmpc {
template class Controller<float, 10>;
template struct ControllerConfig<test::AD>;
}  // namespace smcmpc

namespace {

using smcmpc::AttitudeAngles;
using smcmpc::AttitudeMode;
using smcmpc::Controller;
using smcmpc::ControllerConfig;
using smcmpc::ControllerOutput;
using smcmpc::MixerOutput;
using smcmpc::QuadDynamics;
using smcmpc::RotorLayout;
using smcmpc::State;
using smcmpc::Status;
using smcmpc::ThrustModel;
using smcmpc::TrajectoryPoint;
namespace si = smcmpc::state_index;

/// A fixed point in space (a set-point "trajectory").
template <typename S>
class SetPoint final : public smcmpc::Trajectory<S> {
 public:
  SetPoint(S x, S y, S z, S yaw = S(0)) : x_(x), y_(y), z_(z), yaw_(yaw) {}
  void evaluate(const S& t_s, TrajectoryPoint<S>& out) const noexcept override {
    (void)t_s;
    out = TrajectoryPoint<S>{};
    out.pos_m << x_, y_, z_;
    out.yaw_rad = yaw_;
  }

 private:
  S x_, y_, z_, yaw_;
};

/// Fixed-step RK4 of the plant with the rotor speeds held over the step.
template <typename S>
State<S> rk4(const QuadDynamics<S>& plant, const State<S>& x, const smcmpc::Vec4<S>& omega, S h) {
  const smcmpc::DisturbanceAccel<S> d = smcmpc::DisturbanceAccel<S>::Zero();
  const State<S> k1 = plant.derivative(x, omega, d);
  const State<S> k2 = plant.derivative(State<S>(x + h / 2 * k1), omega, d);
  const State<S> k3 = plant.derivative(State<S>(x + h / 2 * k2), omega, d);
  const State<S> k4 = plant.derivative(State<S>(x + h * k3), omega, d);
  return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
}

struct LoopStats {
  double max_abs_u = 0;      // largest |u_x|, |u_y| applied
  double max_u_norm_sq = 0;  // largest u_x^2 + u_y^2 (Eq. (40))
  double max_omega = 0;      // largest rotor speed [rad/s]
  double min_omega = 1e300;  // smallest rotor speed
  double max_tilt = 0;       // largest |phi|, |theta| [rad]
  int bad_status = 0;        // ticks with a data/model error status
  int outer_steps = 0;
  State<double> final_state;
  double settle_time = -1;  // last time the position error exceeded 2 cm
};

/// Flies `ctrl` for `duration` s at 1 kHz with the rotor speeds held between ticks (a digital
/// controller), RK4 with 4 sub-steps per tick.
LoopStats fly_sampled(Controller<double>& ctrl, const smcmpc::Trajectory<double>& traj,
                      State<double> x, double duration) {
  QuadDynamics<double> plant(ctrl.config().quad);
  LoopStats st;
  const double T = 1.0 / smcmpc::value_of(ctrl.config().inner_rate_hz);
  const int n = int(std::lround(duration / T));
  ControllerOutput<double> out;
  for (int k = 0; k < n; ++k) {
    const double t = k * T;
    const Status s = ctrl.step(t, x, traj, out);
    if (s == Status::kNonFiniteInput || s == Status::kTrajectoryNonFinite ||
        s == Status::kQpNotPositiveDefinite || s == Status::kQpInfeasibleBounds) {
      ++st.bad_status;
    }
    st.outer_steps += out.outer_updated;
    st.max_abs_u = std::max(st.max_abs_u, out.u_xy.cwiseAbs().maxCoeff());
    st.max_u_norm_sq = std::max(st.max_u_norm_sq, out.u_xy.squaredNorm());
    st.max_omega = std::max(st.max_omega, out.omega_rad_s.maxCoeff());
    st.min_omega = std::min(st.min_omega, out.omega_rad_s.minCoeff());
    for (int j = 0; j < 4; ++j) x = rk4(plant, x, out.omega_rad_s, T / 4);
    st.max_tilt = std::max({st.max_tilt, std::abs(x(si::kPhi)), std::abs(x(si::kTheta))});
    TrajectoryPoint<double> p;
    traj.evaluate(t + T, p);
    if ((x.head<3>() - p.pos_m).norm() > 0.02) st.settle_time = t + T;
  }
  st.final_state = x;
  return st;
}

/// The paper's continuous inner loop (ERRATA E9): outer_step() every 10 ms, inner() evaluated
/// inside every RK4 stage (fixed step h).
LoopStats fly_continuous(Controller<double>& ctrl, const smcmpc::Trajectory<double>& traj,
                         State<double> x, double duration, double h) {
  QuadDynamics<double> plant(ctrl.config().quad);
  LoopStats st;
  const double To = 1.0 / smcmpc::value_of(ctrl.config().outer_rate_hz);
  const int n_outer = int(std::lround(duration / To));
  const int sub = int(std::lround(To / h));
  const smcmpc::DisturbanceAccel<double> d = smcmpc::DisturbanceAccel<double>::Zero();
  auto f = [&](double t, const State<double>& s) {
    ControllerOutput<double> out;
    (void)ctrl.inner(t, s, traj, out);
    st.max_omega = std::max(st.max_omega, out.omega_rad_s.maxCoeff());
    st.min_omega = std::min(st.min_omega, out.omega_rad_s.minCoeff());
    return State<double>(plant.derivative(s, out.omega_rad_s, d));
  };
  for (int k = 0; k < n_outer; ++k) {
    const double t0 = k * To;
    const Status s = ctrl.outer_step(t0, x, traj);
    if (s != Status::kOk && s != Status::kQpMaxIterations) ++st.bad_status;
    ++st.outer_steps;
    st.max_abs_u = std::max(st.max_abs_u, ctrl.hold().u_xy.cwiseAbs().maxCoeff());
    st.max_u_norm_sq = std::max(st.max_u_norm_sq, ctrl.hold().u_xy.squaredNorm());
    for (int j = 0; j < sub; ++j) {
      const double t = t0 + j * h;
      const State<double> k1 = f(t, x);
      const State<double> k2 = f(t + h / 2, x + h / 2 * k1);
      const State<double> k3 = f(t + h / 2, x + h / 2 * k2);
      const State<double> k4 = f(t + h, x + h * k3);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    st.max_tilt = std::max({st.max_tilt, std::abs(x(si::kPhi)), std::abs(x(si::kTheta))});
    TrajectoryPoint<double> p;
    traj.evaluate(t0 + To, p);
    if ((x.head<3>() - p.pos_m).norm() > 0.02) st.settle_time = t0 + To;
  }
  st.final_state = x;
  return st;
}

State<double> at(double x, double y, double z) {
  State<double> s = State<double>::Zero();
  s(si::kX) = x;
  s(si::kY) = y;
  s(si::kZ) = z;
  return s;
}

void expect_within_bounds(const LoopStats& st, const ControllerConfig<double>& cfg) {
  const double w_max = cfg.quad.omega_max_rad_s();
  EXPECT_EQ(st.bad_status, 0);
  EXPECT_LE(st.max_abs_u, cfg.mpc.u_max + 1e-15);  // Eq. (62)
  EXPECT_LT(st.max_u_norm_sq, 1.0);                // Eq. (40)
  EXPECT_LE(st.max_omega, w_max * (1 + 1e-12));    // Eq. (37)
  EXPECT_GE(st.min_omega, 0.0);
}

// ---------------------------------------------------------------- closed loop

TEST(ControllerClosedLoop, HoverHolds) {
  const auto cfg = ControllerConfig<double>::digital();
  Controller<double> ctrl(cfg);
  SetPoint<double> hover(0.3, -0.2, 1.0);
  const LoopStats st = fly_sampled(ctrl, hover, at(0.3, -0.2, 1.0), 2.0);
  expect_within_bounds(st, cfg);
  EXPECT_EQ(st.outer_steps, 200);
  EXPECT_LT((st.final_state.head<3>() - Eigen::Vector3d(0.3, -0.2, 1.0)).norm(), 1e-6);
  EXPECT_LT(st.max_tilt, 1e-6);
  EXPECT_EQ(st.settle_time, -1.0);
}

TEST(ControllerClosedLoop, StepInXSettlesWithinBounds) {
  const auto cfg = ControllerConfig<double>::digital();
  Controller<double> ctrl(cfg);
  SetPoint<double> target(1.0, 0.0, 0.0);
  const LoopStats st = fly_sampled(ctrl, target, at(0, 0, 0), 7.0);
  expect_within_bounds(st, cfg);
  EXPECT_NEAR(st.max_abs_u, 0.2, 1e-12) << "a 1 m step must saturate the box";
  EXPECT_GT(st.settle_time, 0.5);
  EXPECT_LT(st.settle_time, 5.0);
  EXPECT_LT(std::abs(st.final_state(si::kX) - 1.0), 5e-3);
  EXPECT_LT(std::abs(st.final_state(si::kY)), 5e-3);
  EXPECT_LT(st.final_state.segment<3>(si::kVel).norm(), 1e-2);
  std::printf("x step (digital, 1 kHz sampled): 2 cm settle %.3f s, max tilt %.3f rad\n",
              st.settle_time, st.max_tilt);
}

TEST(ControllerClosedLoop, StepInYSettlesWithinBounds) {
  const auto cfg = ControllerConfig<double>::digital();
  Controller<double> ctrl(cfg);
  SetPoint<double> target(0.0, 1.0, 0.0);
  const LoopStats st = fly_sampled(ctrl, target, at(0, 0, 0), 7.0);
  expect_within_bounds(st, cfg);
  EXPECT_GT(st.settle_time, 0.5);
  EXPECT_LT(st.settle_time, 5.0);
  EXPECT_LT(std::abs(st.final_state(si::kY) - 1.0), 5e-3);
  EXPECT_LT(std::abs(st.final_state(si::kX)), 5e-3);
  EXPECT_LT(st.final_state.segment<3>(si::kVel).norm(), 1e-2);
}

// The paper's configuration with the inner law evaluated inside the integrator (ERRATA E9):
// the same step settles, through outer_step() + inner().
TEST(ControllerClosedLoop, PaperConfigContinuousInnerLoopSettles) {
  const auto cfg = ControllerConfig<double>::paper();
  Controller<double> ctrl(cfg);
  SetPoint<double> target(1.0, 1.0, 0.5);
  const LoopStats st = fly_continuous(ctrl, target, at(0, 0, 0), 7.0, 2.5e-4);
  expect_within_bounds(st, cfg);
  EXPECT_GT(st.settle_time, 0.5);
  EXPECT_LT(st.settle_time, 5.5);
  std::printf("x-y-z step (paper, continuous inner loop): 2 cm settle %.3f s\n", st.settle_time);
  EXPECT_LT((st.final_state.head<3>() - Eigen::Vector3d(1, 1, 0.5)).norm(), 1e-2);
}

// With a yawed start (psi = 0.5 rad, the paper's initial attitude, ERRATA E14) the exact
// inversion still flies straight to the target.
TEST(ControllerClosedLoop, YawedStartExactInversion) {
  const auto cfg = ControllerConfig<double>::digital();
  Controller<double> ctrl(cfg);
  SetPoint<double> target(1.0, 0.5, 0.0);
  State<double> x0 = at(0, 0, 0);
  x0(si::kPsi) = 0.5;
  const LoopStats st = fly_sampled(ctrl, target, x0, 7.0);
  expect_within_bounds(st, cfg);
  EXPECT_LT((st.final_state.head<3>() - Eigen::Vector3d(1, 0.5, 0)).norm(), 1e-2);
}

// ---------------------------------------------------------------- timing and wiring

TEST(ControllerTiming, OuterRunsEveryRatioTicksAndIsHeldBetween) {
  auto cfg = ControllerConfig<double>::digital();
  Controller<double> ctrl(cfg);
  EXPECT_EQ(ctrl.rate_ratio(), 10);
  SetPoint<double> target(1.0, -1.0, 0.0);
  State<double> x = at(0, 0, 0);
  ControllerOutput<double> out;
  double phi_held = 0, theta_held = 0;
  for (int k = 0; k < 35; ++k) {
    x(si::kXd) = 0.01 * k;  // the state changes every tick
    ASSERT_EQ(ctrl.step(k * 1e-3, x, target, out), Status::kOk);
    EXPECT_EQ(out.outer_updated, k % 10 == 0) << "tick " << k;
    if (out.outer_updated) {
      phi_held = out.phi_r;
      theta_held = out.theta_r;
      EXPECT_GT(out.qp_iterations, 0);
    } else {
      EXPECT_EQ(out.phi_r, phi_held);
      EXPECT_EQ(out.theta_r, theta_held);
      EXPECT_EQ(out.qp_iterations, 0);
    }
    EXPECT_EQ(out.phi_r_dot, 0.0);  // the paper: zero reference rates
    EXPECT_EQ(out.theta_r_dot, 0.0);
  }
  EXPECT_EQ(ctrl.tick(), 35);
  // Other rates: 2 kHz inner, 200 Hz outer -> ratio 10 again; 1 kHz / 250 Hz -> 4.
  cfg.inner_rate_hz = 2000;
  cfg.outer_rate_hz = 250;
  cfg.mpc.dt_s = 0.004;
  cfg.smc_options = smcmpc::SmcOptions<double>::sampled(1.0 / 2000);
  Controller<double> c2(cfg);
  EXPECT_EQ(c2.rate_ratio(), 8);
  for (int k = 0; k < 17; ++k) {
    ASSERT_EQ(c2.step(k / 2000.0, x, target, out), Status::kOk);
    EXPECT_EQ(out.outer_updated, k % 8 == 0);
  }
}

TEST(ControllerTiming, InnerIsAPureFunctionOfTheHeldOutput) {
  Controller<double> ctrl(ControllerConfig<double>::digital());
  SetPoint<double> target(1.0, 0.5, 0.2, 0.1);
  State<double> x = at(0.1, 0.2, 0.0);
  x(si::kPhi) = 0.05;
  x(si::kThetad) = -0.3;
  ASSERT_EQ(ctrl.outer_step(0.0, x, target), Status::kOk);
  const auto hold_before = ctrl.hold();
  ControllerOutput<double> a, b, c;
  ASSERT_EQ(ctrl.inner(0.003, x, target, a), Status::kOk);
  ASSERT_EQ(ctrl.inner(0.001, at(0, 0, 0), target, c), Status::kOk);  // something else between
  ASSERT_EQ(ctrl.inner(0.003, x, target, b), Status::kOk);
  EXPECT_EQ(a.omega_rad_s, b.omega_rad_s);
  EXPECT_EQ(a.wrench_cmd, b.wrench_cmd);
  EXPECT_EQ(ctrl.tick(), 0);
  EXPECT_EQ(ctrl.hold().phi_r, hold_before.phi_r);
  EXPECT_EQ(ctrl.hold().theta_r, hold_before.theta_r);
  EXPECT_EQ(a.phi_r, hold_before.phi_r);
  EXPECT_EQ(a.psi_r, 0.1);
  EXPECT_EQ(a.z_r, 0.2);
  // step() gives the same as outer_step() + inner() on an outer tick.
  Controller<double> other(ControllerConfig<double>::digital());
  ControllerOutput<double> s;
  ASSERT_EQ(other.step(0.0, x, target, s), Status::kOk);
  ControllerOutput<double> i0;
  ASSERT_EQ(ctrl.inner(0.0, x, target, i0), Status::kOk);
  EXPECT_EQ(s.omega_rad_s, i0.omega_rad_s);
  EXPECT_TRUE(s.outer_updated);
}

// The thrust feeds back to the MPC only with ThrustModel::kScheduled.
TEST(ControllerWiring, ThrustFeedsBackOnlyWhenScheduled) {
  for (ThrustModel tm : {ThrustModel::kFixed, ThrustModel::kScheduled}) {
    auto cfg = ControllerConfig<double>::digital();
    cfg.mpc_options.thrust_model = tm;
    Controller<double> ctrl(cfg);
    SetPoint<double> climb(0.5, 0.0, 2.0);  // climbing needs more than m g
    const LoopStats st = fly_sampled(ctrl, climb, at(0, 0, 0), 1.0);
    EXPECT_EQ(st.bad_status, 0);
    if (tm == ThrustModel::kFixed) {
      EXPECT_EQ(ctrl.mpc().rebuild_count(), 1);
      EXPECT_DOUBLE_EQ(ctrl.mpc().model_thrust_N(), cfg.quad.hover_thrust_N());
    } else {
      EXPECT_GT(ctrl.mpc().rebuild_count(), 1);
      EXPECT_GT(std::abs(ctrl.mpc().model_thrust_N() / cfg.quad.hover_thrust_N() - 1), 0.01);
      EXPECT_GE(ctrl.mpc().model_thrust_N(), 0.5 * cfg.quad.hover_thrust_N());
      EXPECT_LE(ctrl.mpc().model_thrust_N(), 1.5 * cfg.quad.hover_thrust_N());
    }
  }
}

bool has_field(const smcmpc::ConfigIssues& issues, const std::string& field) {
  for (const auto& i : issues)
    if (i.field == field) return true;
  return false;
}

TEST(ControllerWiring, RotorLayoutSelectsTheMixer) {
  // The X frame's rotor speeds are the X mixer's image of the same SMC wrench, and differ from
  // the + frame's: the controller mixes with the layout it is configured for.
  auto cfg = ControllerConfig<double>::digital();
  cfg.rotor_layout = RotorLayout::kX;
  Controller<double> x_ctrl(cfg);
  Controller<double> plus_ctrl(ControllerConfig<double>::digital());
  EXPECT_EQ(x_ctrl.mixer().layout(), RotorLayout::kX);
  EXPECT_EQ(plus_ctrl.mixer().layout(), RotorLayout::kPlus);
  SetPoint<double> target(0.0, 0.0, 0.0);  // at the set point: near-hover thrust
  State<double> x = at(0, 0, 0);
  x(smcmpc::state_index::kPhi) = 0.002;  // a small roll error: a roll torque inside the limits
  ControllerOutput<double> ox, op;
  ASSERT_EQ(x_ctrl.step(0.0, x, target, ox), Status::kOk);
  ASSERT_EQ(plus_ctrl.step(0.0, x, target, op), Status::kOk);
  EXPECT_MATRIX_NEAR(ox.wrench_cmd, op.wrench_cmd, 0.0);
  MixerOutput<double> mx;
  ASSERT_EQ(smcmpc::Mixer<double>(cfg.quad, RotorLayout::kX).mix(ox.wrench_cmd, mx), Status::kOk);
  EXPECT_MATRIX_NEAR(ox.omega_rad_s, mx.omega_rad_s, 0.0);
  EXPECT_EQ(ox.saturated_low | ox.saturated_high, 0) << ox.omega_rad_s.transpose();
  EXPECT_GT((ox.omega_rad_s - op.omega_rad_s).cwiseAbs().maxCoeff(), 1.0)
      << ox.omega_rad_s.transpose() << " / " << op.omega_rad_s.transpose();
  auto bad = ControllerConfig<double>::digital();
  bad.rotor_layout = static_cast<RotorLayout>(7);
  EXPECT_TRUE(has_field(Controller<double>::check(bad), "controller.rotor_layout"));
}

TEST(ControllerWiring, ReferenceRatesFromPlanAreNonzeroAndRampTheAngle) {
  auto cfg = ControllerConfig<double>::digital();
  cfg.reference_rates = smcmpc::ReferenceRates::kFromPlan;
  Controller<double> ctrl(cfg);
  SetPoint<double> target(0.01, 0.0, 0.0);  // small step: bounds inactive, u moves each step
  State<double> x = at(0, 0, 0);
  x(si::kXd) = 0.01;
  ControllerOutput<double> o0, o5;
  ASSERT_EQ(ctrl.step(0.0, x, target, o0), Status::kOk);
  ASSERT_NE(o0.theta_r_dot, 0.0);
  for (int k = 1; k <= 5; ++k) ASSERT_EQ(ctrl.step(k * 1e-3, x, target, o5), Status::kOk);
  EXPECT_NEAR(o5.theta_r, o0.theta_r + 5e-3 * o0.theta_r_dot, 1e-15);
  EXPECT_EQ(o5.theta_r_dot, o0.theta_r_dot);
  // A 1 m step stays within every bound. (With the paper's tuning it does not settle better
  // than the paper's zero rates: the plan flips between the box corners, see docs/mpc.md.)
  Controller<double> c2(cfg);
  SetPoint<double> t2(1.0, -1.0, 0.0);
  const LoopStats st = fly_sampled(c2, t2, at(0, 0, 0), 3.0);
  expect_within_bounds(st, cfg);
  EXPECT_LT((st.final_state.head<3>() - Eigen::Vector3d(1, -1, 0)).norm(), 0.5);
}

/// A point to hold while the yaw turns at a constant rate [rad/s].
class YawRamp final : public smcmpc::Trajectory<double> {
 public:
  explicit YawRamp(double rate_rad_s) : rate_(rate_rad_s) {}
  void evaluate(const double& t_s, TrajectoryPoint<double>& out) const noexcept override {
    out = TrajectoryPoint<double>{};
    out.yaw_rad = rate_ * t_s;
    out.yaw_rate_rad_s = rate_;
  }

 private:
  double rate_;
};

// kFromYaw: the held move's angles turn as the yaw does, at the rate Eqs. (63)-(64) give for
// psi and psi + psi_r_dot dt (computed here from attitude_reference alone), ramped between
// outer steps; with the yaw still, the rates are zero (the paper's).
TEST(ControllerWiring, ReferenceRatesFromYawTurnTheHeldTilt) {
  auto cfg = ControllerConfig<double>::digital();
  cfg.reference_rates = smcmpc::ReferenceRates::kFromYaw;
  State<double> x = at(0.3, -0.2, 0);  // off the point: a tilted move
  x(si::kPsi) = 0.4;
  for (const double rate : {0.8, 0.0}) {
    Controller<double> ctrl(cfg);
    const YawRamp path(rate);
    ControllerOutput<double> o0, o5;
    ASSERT_EQ(ctrl.step(0.0, x, path, o0), Status::kOk);
    ASSERT_GT(o0.u_xy.norm(), 0.01);
    AttitudeAngles<double> now, next;
    ASSERT_EQ(smcmpc::attitude_reference(o0.u_xy, 0.4, cfg.attitude_mode, now), Status::kOk);
    ASSERT_EQ(
        smcmpc::attitude_reference(o0.u_xy, 0.4 + rate * cfg.mpc.dt_s, cfg.attitude_mode, next),
        Status::kOk);
    EXPECT_NEAR(o0.phi_r, now.phi_rad, 1e-15);
    EXPECT_NEAR(o0.phi_r_dot, (next.phi_rad - now.phi_rad) / cfg.mpc.dt_s, 1e-12);
    EXPECT_NEAR(o0.theta_r_dot, (next.theta_rad - now.theta_rad) / cfg.mpc.dt_s, 1e-12);
    if (rate > 0.0) {
      EXPECT_GT(std::abs(o0.phi_r_dot) + std::abs(o0.theta_r_dot), 1e-3);
    } else {
      EXPECT_EQ(o0.phi_r_dot, 0.0);
      EXPECT_EQ(o0.theta_r_dot, 0.0);
    }
    for (int k = 1; k <= 5; ++k) ASSERT_EQ(ctrl.step(k * 1e-3, x, path, o5), Status::kOk);
    EXPECT_NEAR(o5.phi_r, o0.phi_r + 5e-3 * o0.phi_r_dot, 1e-15);
  }
}

// feedforward_lead_s: the input reference reads the path that far ahead. On a path whose
// acceleration steps at t = 0.05 s, a lead of 0.06 s puts the step into the first outer step's
// reference, so its move differs from the unled controller's; a negative or > 1 s lead is
// refused by name.
TEST(ControllerWiring, FeedforwardLeadReadsThePathAhead) {
  class AccStep final : public smcmpc::Trajectory<double> {
   public:
    void evaluate(const double& t_s, TrajectoryPoint<double>& out) const noexcept override {
      out = TrajectoryPoint<double>{};
      if (t_s >= 0.05) out.acc_m_s2 << 1.0, 0.0, 0.0;
    }
  } path;
  auto cfg = ControllerConfig<double>::digital();
  cfg.acceleration_feedforward = true;
  Controller<double> plain(cfg);
  cfg.feedforward_lead_s = 0.06;
  Controller<double> led(cfg);
  ControllerOutput<double> a, b;
  const State<double> x = at(0, 0, 0);
  ASSERT_EQ(plain.step(0.0, x, path, a), Status::kOk);
  ASSERT_EQ(led.step(0.0, x, path, b), Status::kOk);
  EXPECT_GT(b.u_xy(0), a.u_xy(0) + 1e-4);
  for (const double bad : {-0.01, 1.5}) {
    cfg.feedforward_lead_s = bad;
    EXPECT_TRUE(has_field(Controller<double>::check(cfg), "controller.feedforward_lead_s"));
  }
}

// ---------------------------------------------------------------- bad input

TEST(ControllerBadInput, NanStateHoldsTheLastSafeCommand) {
  Controller<double> ctrl(ControllerConfig<double>::digital());
  SetPoint<double> target(1.0, 0.0, 0.5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  State<double> bad = at(0, 0, 0);
  bad(si::kTheta) = nan;
  ControllerOutput<double> out;
  // Before any good tick: hover.
  EXPECT_EQ(ctrl.step(0.0, bad, target, out), Status::kNonFiniteInput);
  const double w_hover =
      std::sqrt(ctrl.config().quad.hover_thrust_N() / (4 * ctrl.config().quad.b_Ns2));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(out.omega_rad_s(i), w_hover, 1e-9);
  EXPECT_FALSE(out.outer_updated);
  // The outer step that was due runs on the next good tick.
  State<double> x = at(0, 0, 0);
  x(si::kPhi) = 0.02;
  ASSERT_EQ(ctrl.step(0.001, x, target, out), Status::kOk);
  EXPECT_TRUE(out.outer_updated);
  ControllerOutput<double> good = out;
  for (int k = 2; k < 25; ++k) {
    EXPECT_EQ(ctrl.step(k * 1e-3, bad, target, out), Status::kNonFiniteInput);
    EXPECT_EQ(out.status, Status::kNonFiniteInput);
    EXPECT_EQ(out.omega_rad_s, good.omega_rad_s) << "tick " << k;
    EXPECT_EQ(out.phi_r, good.phi_r);
    EXPECT_TRUE(smcmpc::all_finite(out.omega_rad_s));
  }
  // NaN time too.
  EXPECT_EQ(ctrl.step(nan, x, target, out), Status::kNonFiniteInput);
  EXPECT_EQ(out.omega_rad_s, good.omega_rad_s);
  EXPECT_EQ(ctrl.outer_step(0.0, bad, target), Status::kNonFiniteInput);
  // Recovers.
  EXPECT_EQ(ctrl.step(0.030, x, target, out), Status::kOk);
  EXPECT_TRUE(out.outer_updated);
}

class NanTrajectory final : public smcmpc::Trajectory<double> {
 public:
  void evaluate(const double&, TrajectoryPoint<double>& out) const noexcept override {
    out = TrajectoryPoint<double>{};
    out.pos_m(0) = std::numeric_limits<double>::quiet_NaN();
  }
};

TEST(ControllerBadInput, NanTrajectoryHoldsPositionAndReportsIt) {
  Controller<double> ctrl(ControllerConfig<double>::digital());
  NanTrajectory bad;
  const State<double> x = at(0.5, -0.5, 1.0);
  ControllerOutput<double> out;
  EXPECT_EQ(ctrl.step(0.0, x, bad, out), Status::kTrajectoryNonFinite);
  EXPECT_TRUE(smcmpc::all_finite(out.omega_rad_s));
  EXPECT_NEAR(out.u_xy.norm(), 0.0, 1e-12);  // holds the current position
  EXPECT_EQ(ctrl.mpc().reference()(0, 3), 0.5);
}

// ---------------------------------------------------------------- configuration

std::string expect_throw_naming(const ControllerConfig<double>& cfg, const std::string& field) {
  try {
    Controller<double> c(cfg);
    ADD_FAILURE() << "expected ConfigError naming " << field;
  } catch (const smcmpc::ConfigError& e) {
    EXPECT_TRUE(has_field(e.issues(), field)) << e.what();
    return e.what();
  }
  return "";
}

TEST(ControllerConfig, PresetsBuildAndBadFieldsAreNamed) {
  EXPECT_TRUE(Controller<double>::check(ControllerConfig<double>::paper()).empty());
  EXPECT_TRUE(Controller<double>::check(ControllerConfig<double>::digital()).empty());
  EXPECT_EQ(ControllerConfig<double>::paper().attitude_mode, AttitudeMode::kPaperSignRule);
  EXPECT_EQ(ControllerConfig<double>::digital().attitude_mode, AttitudeMode::kExact);
  EXPECT_DOUBLE_EQ(ControllerConfig<double>::digital().smc_options.period_s, 1e-3);
  {
    auto c = ControllerConfig<double>::digital();
    c.mpc.R(0, 0) = 0;
    expect_throw_naming(c, "controller.mpc.R");
  }
  {
    auto c = ControllerConfig<double>::digital();
    c.quad.mass_kg = std::numeric_limits<double>::quiet_NaN();
    c.smc.lambda_z = -1;
    const auto issues = Controller<double>::check(c);
    EXPECT_TRUE(has_field(issues, "controller.quad.mass_kg"));
    EXPECT_TRUE(has_field(issues, "controller.smc.lambda_z"));
  }
  {
    auto c = ControllerConfig<double>::digital();
    c.outer_rate_hz = 300;  // 1000 / 300 is not an integer
    c.allow_mpc_dt_mismatch = true;
    expect_throw_naming(c, "controller.outer_rate_hz");
  }
  {
    auto c = ControllerConfig<double>::digital();
    c.inner_rate_hz = 0;
    expect_throw_naming(c, "controller.inner_rate_hz");
  }
  {
    auto c = ControllerConfig<double>::digital();
    c.inner_rate_hz = 500;  // the SMC is still sized for 1 ms
    expect_throw_naming(c, "controller.smc_options.period_s");
  }
  {
    auto c = ControllerConfig<double>::digital();
    c.outer_rate_hz = 50;  // mpc.dt_s is still 10 ms
    expect_throw_naming(c, "controller.mpc.dt_s");
    c.allow_mpc_dt_mismatch = true;
    EXPECT_TRUE(Controller<double>::check(c).empty());
  }
  {
    // The paper's gains sampled at 1 kHz without the band sizing chatter (ERRATA E9): the SMC's
    // own check, renamed into the controller's namespace.
    auto c = ControllerConfig<double>::paper();
    c.smc_options.period_s = 1e-3;
    const std::string what = expect_throw_naming(c, "controller.smc_options.period_s");
    EXPECT_NE(what.find("UNSTABLE"), std::string::npos) << what;
  }
  {
    auto c = ControllerConfig<double>::digital();
    c.mpc.horizon = 8;
    expect_throw_naming(c, "controller.mpc.horizon");
  }
  {
    auto c = ControllerConfig<double>::digital();
    c.mpc_options.thrust_band_min = -1;
    expect_throw_naming(c, "controller.mpc_options.thrust_band_min");
  }
}

// ---------------------------------------------------------------- real time

TEST(ControllerRealTime, StepDoesNotAllocate) {
  auto cfg = ControllerConfig<double>::digital();
  cfg.mpc_options.thrust_model = ThrustModel::kScheduled;  // the heaviest path (rebuilds)
  cfg.mpc_options.reschedule_rel_tol = 0.0;
  Controller<double> ctrl(cfg);
  SetPoint<double> target(1.0, -1.0, 1.0);
  State<double> x = at(0, 0, 0);
  ControllerOutput<double> out;
  Status s = Status::kInvalidArgument;
  int outer = 0;
  for (int k = 0; k < 25; ++k) {
    x(si::kZd) = 0.01 * k;
    EXPECT_NO_ALLOCATION(s = ctrl.step(k * 1e-3, x, target, out));
    EXPECT_EQ(s, Status::kOk);
    outer += out.outer_updated;
  }
  EXPECT_EQ(outer, 3);
  State<double> bad = x;
  bad(0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NO_ALLOCATION(s = ctrl.step(0.03, bad, target, out));
  EXPECT_EQ(s, Status::kNonFiniteInput);
  EXPECT_NO_ALLOCATION(s = ctrl.inner(0.03, x, target, out));
}

// float: the same cascade in single precision hovers and steps.
TEST(ControllerFloat, FloatControllerFliesAStep) {
  auto cfg = ControllerConfig<float>::digital();
  Controller<float> ctrl(cfg);
  QuadDynamics<float> plant(cfg.quad);
  SetPoint<float> target(1.0f, 0.0f, 0.0f);
  State<float> x = State<float>::Zero();
  ControllerOutput<float> out;
  for (int k = 0; k < 5000; ++k) {
    const Status s = ctrl.step(k * 1e-3f, x, target, out);
    ASSERT_TRUE(s == Status::kOk || s == Status::kQpMaxIterations) << smcmpc::to_string(s);
    for (int j = 0; j < 4; ++j) x = rk4<float>(plant, x, out.omega_rad_s, 2.5e-4f);
  }
  EXPECT_NEAR(x(si::kX), 1.0f, 1e-2f);
  EXPECT_NEAR(x(si::kY), 0.0f, 1e-2f);
}

// ---------------------------------------------------------------- references given directly

/// A paper trajectory that returns NaN in [nan_from, nan_until) (to compare the fallbacks).
class Gap final : public smcmpc::Trajectory<double> {
 public:
  Gap(const smcmpc::Trajectory<double>& base, double from, double until)
      : base_(base), from_(from), until_(until) {}
  void evaluate(const double& t, TrajectoryPoint<double>& out) const noexcept override {
    base_.evaluate(t, out);
    if (from_ <= t && t < until_) out.pos_m(2) = out.vel_m_s(0) = std::nan("");
  }
  int breakpoint_count() const noexcept override { return base_.breakpoint_count(); }
  double breakpoint(int i) const noexcept override { return base_.breakpoint(i); }

 private:
  const smcmpc::Trajectory<double>& base_;
  double from_, until_;
};

/// Flies `cfg` on `traj` from `x0` over [t0, t0 + duration) with the Trajectory overload, and
/// steps a second controller on the same states with the ReferenceInput overload, its window
/// filled only when outer_due() (NaN otherwise, so a read of it would show). Every output field
/// must be identical. Returns the number of outer steps compared.
int expect_overloads_identical(const ControllerConfig<double>& cfg,
                               const smcmpc::Trajectory<double>& traj, State<double> x, double t0,
                               double duration) {
  Controller<double> a(cfg), b(cfg);
  QuadDynamics<double> plant(cfg.quad);
  const double T = 1.0 / cfg.inner_rate_hz;
  const int n = int(std::lround(duration / T));
  smcmpc::ReferenceInput<double, 10> ref;
  ControllerOutput<double> oa, ob;
  int outer = 0;
  for (int k = 0; k < n; ++k) {
    const double t = t0 + k * T;
    if (b.outer_due()) {
      (void)smcmpc::sample_reference_input(traj, t, cfg.mpc.dt_s, ref);
    } else {
      ref.window.setConstant(std::nan(""));
      ref.acceleration.setConstant(std::nan(""));  // read only on outer ticks too
      TrajectoryPoint<double> p;
      traj.evaluate(t, p);
      ref.inner = smcmpc::InnerReference<double>::from(p);
    }
    const Status sa = a.step(t, x, traj, oa);
    const Status sb = b.step(t, x, ref, ob);
    EXPECT_EQ(sa, sb) << "t = " << t;
    EXPECT_EQ(oa.omega_rad_s, ob.omega_rad_s) << "t = " << t;
    EXPECT_EQ(oa.u_xy, ob.u_xy) << "t = " << t;
    EXPECT_EQ(oa.phi_r, ob.phi_r);
    EXPECT_EQ(oa.theta_r, ob.theta_r);
    EXPECT_EQ(oa.phi_r_dot, ob.phi_r_dot);
    EXPECT_EQ(oa.theta_r_dot, ob.theta_r_dot);
    EXPECT_EQ(oa.psi_r, ob.psi_r);
    EXPECT_EQ(oa.z_r, ob.z_r);
    EXPECT_EQ(oa.wrench_cmd, ob.wrench_cmd);
    EXPECT_EQ(oa.surface, ob.surface);
    EXPECT_EQ(oa.outer_updated, ob.outer_updated);
    EXPECT_EQ(oa.qp_iterations, ob.qp_iterations);
    EXPECT_EQ(oa.outer_status, ob.outer_status);
    EXPECT_EQ(oa.disturbance_m_s2, ob.disturbance_m_s2);
    EXPECT_EQ(a.mpc().rebuild_count(), b.mpc().rebuild_count());
    if (::testing::Test::HasFailure()) return outer;  // the first difference is enough
    outer += oa.outer_updated;
    for (int j = 0; j < 4; ++j) x = rk4(plant, x, oa.omega_rad_s, T / 4);
  }
  return outer;
}

// The property: on the same samples, step(t, x, ReferenceInput) and step(t, x, Trajectory) give
// bit-identical outputs, over paper-case segments (Case II across its 4 pi s breakpoint), with
// every configuration that changes the outer step (paper sign rule, scheduled thrust, rates
// from the plan), and through a stretch where the trajectory gives NaN.
TEST(ControllerReference, ReferenceInputAndTrajectoryOverloadsAreIdentical) {
  const smcmpc::HelixTrajectory<double> helix;
  const smcmpc::WaypointTrajectory<double> wp;
  State<double> x0 = at(-1, 0.5, 0);  // ERRATA E14
  x0(si::kPsi) = 0.5;
  std::vector<ControllerConfig<double>> cfgs = {ControllerConfig<double>::digital(),
                                                ControllerConfig<double>::paper()};
  cfgs.push_back(ControllerConfig<double>::digital());
  cfgs.back().mpc_options.thrust_model = ThrustModel::kScheduled;
  cfgs.push_back(ControllerConfig<double>::digital());
  cfgs.back().reference_rates = smcmpc::ReferenceRates::kFromPlan;
  // The offset-free loop and the input reference (ReferenceInput::acceleration).
  cfgs.push_back(ControllerConfig<double>::agile());
  cfgs.back().acceleration_feedforward = true;
  cfgs.back().offset_free.enabled = true;
  for (std::size_t c = 0; c < cfgs.size(); ++c) {
    SCOPED_TRACE("config " + std::to_string(c));
    EXPECT_EQ(expect_overloads_identical(cfgs[c], helix, x0, 0.0, 2.0), 200);
    TrajectoryPoint<double> p;
    wp.evaluate(11.5, p);
    State<double> x1 = at(p.pos_m(0) + 0.1, p.pos_m(1) - 0.1, p.pos_m(2));
    EXPECT_EQ(expect_overloads_identical(cfgs[c], wp, x1, 11.5, 2.0), 200);  // 4 pi = 12.57 s
    const Gap gap(helix, 0.5051, 0.7203);
    EXPECT_EQ(expect_overloads_identical(cfgs[c], gap, x0, 0.0, 1.0), 100);
  }
}

// A window with NaN on an outer tick keeps the last good one, reported as a NaN trajectory.
TEST(ControllerReference, NonFiniteWindowKeepsTheLastGoodOne) {
  Controller<double> ctrl(ControllerConfig<double>::digital());
  const SetPoint<double> target(0.5, 0.0, 1.0);
  smcmpc::ReferenceInput<double, 10> ref;
  ASSERT_TRUE(ctrl.outer_due());
  EXPECT_EQ(smcmpc::sample_reference_input(target, 0.0, 0.01, ref), Status::kOk);
  ControllerOutput<double> out;
  const State<double> x = at(0, 0, 1);
  (void)ctrl.step(0.0, x, ref, out);
  EXPECT_TRUE(out.outer_updated);
  const auto good = ctrl.mpc().reference();
  for (int k = 1; k < 10; ++k) {
    EXPECT_FALSE(ctrl.outer_due());
    (void)ctrl.step(k * 1e-3, x, ref, out);
  }
  ASSERT_TRUE(ctrl.outer_due());
  ref.window(1, 3) = std::nan("");
  EXPECT_EQ(ctrl.step(0.01, x, ref, out), Status::kTrajectoryNonFinite);
  EXPECT_EQ(out.outer_status, Status::kTrajectoryNonFinite);
  EXPECT_EQ(ctrl.mpc().reference(), good);
  EXPECT_TRUE(out.omega_rad_s.allFinite());
  ref.inner.z_m = std::nan("");  // the inner loop falls back to the held z_r = 1
  EXPECT_EQ(ctrl.step(0.011, x, ref, out), Status::kTrajectoryNonFinite);
  EXPECT_EQ(out.z_r, 1.0);
}

// kNoReference (an MPC stepped with no window) ranks with the other missing/NaN-reference data
// errors: above model/QP failures and guards, below a non-finite state.
TEST(ControllerStatus, NoReferenceRanksAsADataError) {
  using smcmpc::detail::severity;
  EXPECT_EQ(severity(Status::kNoReference), severity(Status::kTrajectoryNonFinite));
  EXPECT_GT(severity(Status::kNoReference), severity(Status::kQpNotPositiveDefinite));
  EXPECT_GT(severity(Status::kNoReference), severity(Status::kTiltLimit));
  EXPECT_LT(severity(Status::kNoReference), severity(Status::kNonFiniteInput));
  EXPECT_EQ(smcmpc::detail::worse(Status::kQpMaxIterations, Status::kNoReference),
            Status::kNoReference);
}

// ControllerConfig::set_inner_rate: the sampled SMC follows the rate (its band is re-sized for
// the new period at construction); a continuous law stays continuous.
TEST(ControllerConfig, SetInnerRateResizesTheSampledSmc) {
  auto cfg = ControllerConfig<double>::digital();
  auto stale = cfg;
  stale.inner_rate_hz = 2000;  // without the library's rule: the period no longer matches
  bool named = false;
  for (const auto& i : Controller<double>::check(stale)) {
    named = named || i.field == "controller.smc_options.period_s";
  }
  EXPECT_TRUE(named);
  cfg.set_inner_rate(2000);
  EXPECT_TRUE(Controller<double>::check(cfg).empty());
  const Controller<double> fast(cfg);
  EXPECT_DOUBLE_EQ(fast.smc().options().period_s, 5e-4);
  EXPECT_DOUBLE_EQ(fast.smc().stability().period_s, 5e-4);
  EXPECT_EQ(fast.rate_ratio(), 20);
  // The band sized at 1 kHz and at 2 kHz differ (SmcOptions::sampled(T) sizes from T).
  const Controller<double> slow(ControllerConfig<double>::digital());
  EXPECT_NE(fast.smc().stability().axes[0].slope_limit, slow.smc().stability().axes[0].slope_limit);
  auto paper = ControllerConfig<double>::paper();
  paper.set_inner_rate(500);
  EXPECT_EQ(paper.smc_options.period_s, 0.0);
  EXPECT_EQ(paper.inner_rate_hz, 500.0);
  EXPECT_TRUE(Controller<double>::check(paper).empty());
}

// The horizon is given once: mpc.horizon 0 means the compiled N.
TEST(ControllerConfig, HorizonZeroMeansTheTemplateN) {
  auto cfg = ControllerConfig<double>::digital();
  cfg.mpc.horizon = 0;
  EXPECT_TRUE(Controller<double>::check(cfg).empty());
  const Controller<double> ctrl(cfg);
  EXPECT_EQ(ctrl.mpc().settings().horizon, 10);
}

// ---------------------------------------------------------------- the envelope (issue 15)

// A 1 m step flown by agile(): the move lies inside the envelope's box (not the paper's 0.2),
// which replaces the MPC's bounds each outer step; envelope_limited says when the move is on
// its bound and is held between outer steps; the tilt bound is reported.
TEST(ControllerEnvelope, AgileStepUsesTheEnvelopeAndFlagsItsBound) {
  const auto cfg = ControllerConfig<double>::agile();
  Controller<double> ctrl(cfg);
  SetPoint<double> target(1.0, 0.0, 0.0);
  QuadDynamics<double> plant(cfg.quad);
  State<double> x = at(0, 0, 0);
  ControllerOutput<double> out;
  int limited = 0, outer = 0;
  bool held = true, prev = false;
  double max_u = 0.0;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(ctrl.step(k * 1e-3, x, target, out), Status::kOk) << k;
    if (out.outer_updated) {
      ++outer;
      limited += out.envelope_limited;
      prev = out.envelope_limited;
      const Eigen::Vector2d lo = ctrl.mpc().input_lower(), hi = ctrl.mpc().input_upper();
      EXPECT_TRUE(ctrl.mpc().data().has_input_bounds());
      EXPECT_EQ(hi(0), ctrl.hold().envelope.half_width(0));
      EXPECT_EQ(lo(1), -ctrl.hold().envelope.half_width(1));
      EXPECT_LT(hi.squaredNorm(), 1.0);  // inside the disc of Eq. (40)
      EXPECT_GE(out.u_xy(0), lo(0));
      EXPECT_LE(out.u_xy(0), hi(0));
      EXPECT_EQ(out.tilt_bound_rad, ctrl.hold().envelope.tilt_bound_rad);
    } else {
      held = held && out.envelope_limited == prev;
    }
    max_u = std::max(max_u, std::abs(out.u_xy(0)));
    for (int j = 0; j < 4; ++j) x = rk4(plant, x, out.omega_rad_s, 1e-3 / 4);
  }
  EXPECT_TRUE(held);
  EXPECT_GT(max_u, 0.3) << "the envelope allows more than the paper's 0.2";
  EXPECT_GT(limited, 3) << "a 1 m step starts on the bound";
  EXPECT_LT(limited, outer / 2);
  EXPECT_LT(std::abs(x(si::kX) - 1.0), 0.02);
}

// The paper's box: envelope_limited is set exactly when the move is at +-u_max, and the bounds
// in force are the box of Eq. (62).
TEST(ControllerEnvelope, DigitalFlagsThePapersBox) {
  const auto cfg = ControllerConfig<double>::digital();
  Controller<double> ctrl(cfg);
  SetPoint<double> target(1.0, 0.0, 0.0);
  QuadDynamics<double> plant(cfg.quad);
  State<double> x = at(0, 0, 0);
  ControllerOutput<double> out;
  int limited = 0;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(ctrl.step(k * 1e-3, x, target, out), Status::kOk);
    if (out.outer_updated) {
      const bool at_box =
          std::abs(out.u_xy(0)) >= 0.2 - 1e-9 || std::abs(out.u_xy(1)) >= 0.2 - 1e-9;
      EXPECT_EQ(out.envelope_limited, at_box) << k;
      limited += out.envelope_limited;
    }
    for (int j = 0; j < 4; ++j) x = rk4(plant, x, out.omega_rad_s, 1e-3 / 4);
  }
  EXPECT_GT(limited, 10);
  EXPECT_FALSE(ctrl.mpc().data().has_input_bounds());
  EXPECT_EQ(ctrl.mpc().input_upper()(0), 0.2);
  EXPECT_NEAR(out.tilt_bound_rad, std::asin(0.2 * std::sqrt(2.0)), 1e-12);
}

// The controller's mixer follows mixer_mode, and mixer_desaturated is the mixer's flag.
TEST(ControllerEnvelope, MixerModeSelectsTheDesaturatingMixer) {
  auto cfg = ControllerConfig<double>::digital();
  cfg.mixer_mode = smcmpc::MixerMode::kDesaturate;
  Controller<double> ctrl(cfg);
  EXPECT_EQ(ctrl.mixer().mode(), smcmpc::MixerMode::kDesaturate);
  // A yawed start far from the yaw reference: the yaw torque saturates the rotors at once.
  State<double> x = at(0, 0, 0);
  x(si::kPsi) = 2.5;
  SetPoint<double> target(0.0, 0.0, 0.0);
  ControllerOutput<double> out;
  ASSERT_EQ(ctrl.step(0.0, x, target, out), Status::kOk);
  EXPECT_TRUE(out.mixer_desaturated);
  // thrust and roll/pitch kept whole, yaw reduced with its sign
  EXPECT_NEAR(out.wrench_achieved(3), out.wrench_cmd(3), 1e-9);
  EXPECT_NEAR(out.wrench_achieved(0), out.wrench_cmd(0), 1e-12);
  EXPECT_LT(std::abs(out.wrench_achieved(2)), std::abs(out.wrench_cmd(2)));
  EXPECT_GT(out.wrench_achieved(2) * out.wrench_cmd(2), 0.0);
  ControllerConfig<double> bad = cfg;
  bad.mixer_mode = static_cast<smcmpc::MixerMode>(3);
  EXPECT_TRUE(has_field(Controller<double>::check(bad), "controller.mixer_mode"));
}

}  // namespace

namespace {

using smcmpc::Airframe;
using smcmpc::Controller;
using smcmpc::ControllerConfig;
using smcmpc::ControllerOutput;
using smcmpc::RotorLayout;
using smcmpc::State;
using smcmpc::Status;

// The controller built for an airframe mixes on its geometry and limits, and the laws use its
// model: a rotor limit of thrust/weight 4 is the limit the mixer clips at.
TEST(ControllerAirframe, MixesOnTheAirframesGeometryAndLimits) {
  const Airframe<double> af =
      Airframe<double>::symmetric_x(1.3, 0.015, 0.015, 0.025, 0.2, 1.0e-5, 1.6e-7, 3e-5, 1130.0);
  const auto cfg = ControllerConfig<double>::digital(af);
  EXPECT_EQ(cfg.rotor_layout, RotorLayout::kAirframe);
  EXPECT_EQ(cfg.quad.omega_sq_max(), 1130.0 * 1130.0);
  Controller<double> ctrl(cfg);
  EXPECT_EQ(ctrl.mixer().layout(), RotorLayout::kAirframe);
  EXPECT_EQ(ctrl.mixer().omega_sq_max(), 1130.0 * 1130.0);
  EXPECT_MATRIX_NEAR(ctrl.mixer().M(), af.effectiveness(), 0.0);
  // The agile design follows the airframe's authority: an X frame's torque arm is sqrt 2 l.
  const auto agile = ControllerConfig<double>::agile(af);
  const auto d =
      smcmpc::AgileDesign<double>::from(cfg.quad, std::sqrt(2.0) * 0.2, std::sqrt(2.0) * 0.2);
  EXPECT_NEAR(agile.smc.lambda_phi, d.lambda_att, 1e-9 * d.lambda_att);
  // ... and its own thrust limit: far faster than E8's thrust/weight 2 would allow.
  auto e8 = cfg.quad;
  e8.omega_sq_max_rad2_s2 = 0.0;
  const auto d8 = smcmpc::AgileDesign<double>::from(e8, std::sqrt(2.0) * 0.2, std::sqrt(2.0) * 0.2);
  EXPECT_GT(d.lambda_att, 1.3 * d8.lambda_att);
  // The laws' model must be the airframe's: a mass that differs is refused, naming it.
  auto bad = cfg;
  bad.quad.mass_kg = 2.0;
  EXPECT_TRUE(has_field(Controller<double>::check(bad), "controller.quad.mass_kg"));
  // An airframe that cannot yaw is refused, naming the field.
  auto noyaw = af;
  noyaw.rotors[2].spin = smcmpc::Spin::kClockwise;
  noyaw.rotors[1].spin = smcmpc::Spin::kCounterClockwise;
  auto c2 = cfg;
  c2.airframe = noyaw;
  EXPECT_TRUE(has_field(Controller<double>::check(c2), "controller.airframe.rotors[*].spin"));
}

// kLossOfControl: a roll error beyond 0.5 rad held for more than 0.2 s sets it (not before),
// and it clears when the attitude is back. The timer counts whole ticks: held longer than
// 0.2 s at 1 ms is 201 ticks, so the first report is on the 201st tick (k = 200), for a hold
// of 0.2 s as for 0.2005 s.
TEST(ControllerLossOfControl, AttitudeErrorHeldPastItsTimeIsReported) {
  auto cfg = ControllerConfig<double>::digital();
  Controller<double> ctrl(cfg);
  SetPoint<double> target(0.0, 0.0, 1.0);
  State<double> x = at(0, 0, 1);
  x(smcmpc::state_index::kPhi) = 0.8;  // rolled 0.8 rad, reference about 0
  ControllerOutput<double> out;
  int first_lost = -1;
  for (int k = 0; k < 400; ++k) {
    const Status s = ctrl.step(k * 1e-3, x, target, out);
    if (s == Status::kLossOfControl && first_lost < 0) first_lost = k;
    if (k < 199) {
      EXPECT_NE(s, Status::kLossOfControl) << k;
    }
  }
  EXPECT_EQ(first_lost, 200);  // 201 ticks of 1 ms held: longer than 0.2 s
  EXPECT_TRUE(out.loss_of_control);
  EXPECT_NEAR(out.attitude_lost_s, 0.4, 1e-9);
  x(smcmpc::state_index::kPhi) = 0.0;
  EXPECT_NE(ctrl.step(0.4, x, target, out), Status::kLossOfControl);
  EXPECT_FALSE(out.loss_of_control);
  EXPECT_EQ(out.attitude_lost_s, 0.0);
  {
    auto odd = cfg;
    odd.loss_of_control.attitude_hold_s = 0.2005;  // not a whole number of ticks
    Controller<double> c(odd);
    x(smcmpc::state_index::kPhi) = 0.8;
    int first = -1;
    for (int k = 0; k < 300 && first < 0; ++k)
      if (c.step(k * 1e-3, x, target, out) == Status::kLossOfControl) first = k;
    EXPECT_EQ(first, 200);
    EXPECT_NEAR(out.attitude_lost_s, 0.201, 1e-12);
  }
  // Off: never reported.
  cfg.loss_of_control.enabled = false;
  Controller<double> quiet(cfg);
  x(smcmpc::state_index::kPhi) = 0.8;
  for (int k = 0; k < 400; ++k)
    EXPECT_NE(quiet.step(k * 1e-3, x, target, out), Status::kLossOfControl);
  // Its settings are checked, naming the field.
  auto bad = ControllerConfig<double>::digital();
  bad.loss_of_control.attitude_error_rad = 0.0;
  EXPECT_TRUE(
      has_field(Controller<double>::check(bad), "controller.loss_of_control.attitude_error_rad"));
}

}  // namespace
