// Tests for include/smcmpc/disturbance_observer.hpp: the offset-free outer loop's disturbance
// estimate. On the outer loop's own model (Eq. (44) with a constant disturbance) the estimate
// follows the closed form of a first-order filter, step by step, in float, double and AutoDiff;
// the anti-windup (freeze, bound), the gap rule, non-finite inputs, the settings' checks and
// the Controller's wiring (the MPC's box moved, the move reported) are checked one by one; the
// vertical and attitude parts the same way.
// The closed-loop flights are in test_closed_loop_offset_free.cpp.
#include "smcmpc/disturbance_observer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "alloc_counter.hpp"
#include "flight_paths.hpp"
#include "smcmpc/controller.hpp"
#include "smcmpc/disturbance.hpp"
#include "smcmpc/dynamics.hpp"
#include "test_support.hpp"

namespace smcmpc {
namespace {

template <typename S>
class DisturbanceObserverTest : public ::testing::Test {};
TYPED_TEST_SUITE(DisturbanceObserverTest, test::Scalars);

/// The outer loop's model, Eq. (44) with the disturbance d on the input: over one step of dt,
/// v <- v + a dt (u + d), a = F_z / m [m/s^2 per unit u].
template <typename S>
Vec2<S> model_step(const Vec2<S>& v, const Vec2<S>& u, const Vec2<S>& d, double a, double dt) {
  return v + S(a * dt) * (u + d);
}

// A disturbance step on the exact model: after n updates the estimate is d (1 - (1 - a)^n),
// a = dt / tau (the closed form of the filter, computed independently here), for any move.
TYPED_TEST(DisturbanceObserverTest, FollowsAStepAsAFirstOrderFilter) {
  using S = TypeParam;
  OffsetFreeSettings<S> set;
  set.enabled = true;
  set.time_constant_s = S(0.5);
  DisturbanceObserver<S> obs(set);
  const double dt = 0.01, accel = 9.81, alpha = dt / 0.5;
  const Vec2<S> lo(S(-0.2), S(-0.2)), hi(S(0.2), S(0.2));
  const Vec2<S> d(S(0.05), S(-0.03));
  Vec2<S> v(S(0.3), S(-0.1));
  ASSERT_EQ(obs.update(S(0), v, Vec2<S>::Zero(), S(accel), lo, hi, S(dt), false), Status::kOk);
  EXPECT_EQ(value_of(obs.estimate()(0)), 0.0);  // the first sample only starts the difference
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-12;
  for (int k = 1; k <= 300; ++k) {
    const Vec2<S> u(S(0.1 * std::sin(0.05 * k)), S(-0.05));  // any move: it is known
    v = model_step(v, u, d, accel, dt);
    const Vec2<S> a_thrust = u * S(accel);  // the thrust's acceleration [m/s^2]
    ASSERT_EQ(obs.update(S(k * dt), v, a_thrust, S(accel), lo, hi, S(dt), false), Status::kOk);
    const double expect = 1.0 - std::pow(1.0 - alpha, k);
    ASSERT_NEAR(value_of(obs.estimate()(0)), 0.05 * expect, tol) << k;
    ASSERT_NEAR(value_of(obs.estimate()(1)), -0.03 * expect, tol) << k;
    EXPECT_FALSE(obs.frozen());
  }
  // Three seconds: within (1 - a)^300 = 2.3e-3 of the disturbance.
  EXPECT_NEAR(value_of(obs.estimate()(0)), 0.05, 0.05 * 3e-3);
}

// A constant force while the thrust changes every step (a path's climb and turns under
// ThrustModel::kScheduled): the estimate is filtered in m/s^2, so it follows the same closed
// form as at a constant thrust, and in units of u it is that over each step's F_z / m.
TYPED_TEST(DisturbanceObserverTest, AConstantForceIsConstantWhileTheThrustChanges) {
  using S = TypeParam;
  OffsetFreeSettings<S> set;
  set.enabled = true;
  set.time_constant_s = S(0.25);
  DisturbanceObserver<S> obs(set);
  const double dt = 0.01, alpha = dt / 0.25, wind = 2.5;  // [m/s^2] along x
  const Vec2<S> lo(S(-0.5), S(-0.5)), hi(S(0.5), S(0.5));
  Vec2<S> v = Vec2<S>::Zero();
  ASSERT_EQ(obs.update(S(0), v, Vec2<S>::Zero(), S(9.81), lo, hi, S(dt), false), Status::kOk);
  const double tol = std::is_same<S, float>::value ? 5e-5 : 1e-11;
  for (int k = 1; k <= 200; ++k) {
    const double accel = 9.81 * (1.0 + 0.2 * std::sin(0.3 * k));  // F_z / m of this step
    const Vec2<S> u(S(0.1 * std::cos(0.07 * k)), S(0.02));
    const Vec2<S> a_thrust = u * S(accel);
    v += S(dt) * (a_thrust + Vec2<S>(S(wind), S(0)));
    ASSERT_EQ(obs.update(S(k * dt), v, a_thrust, S(accel), lo, hi, S(dt), false), Status::kOk);
    const double expect = wind * (1.0 - std::pow(1.0 - alpha, k));
    ASSERT_NEAR(value_of(obs.estimate_m_s2()(0)), expect, tol * wind) << k;
    ASSERT_NEAR(value_of(obs.estimate_m_s2()(1)), 0.0, tol) << k;
    ASSERT_NEAR(value_of(obs.estimate()(0)), expect / accel, tol) << k;
  }
}

// The vertical estimate (OffsetFreeSettings::altitude) on the altitude's model, z_dot' =
// (a_z - g) + d_z with any thrust: the closed form of the first-order filter step by step; it is
// held within [lo, hi], frozen with `freeze`, and a non-finite input keeps it.
TYPED_TEST(DisturbanceObserverTest, TheVerticalEstimateFollowsAStepAndIsBounded) {
  using S = TypeParam;
  OffsetFreeSettings<S> set;
  set.enabled = true;
  DisturbanceObserver<S> obs(set);
  const double dt = 0.01, g = 9.81, alpha = dt / 0.5, d = -2.2;  // a payload's pull [m/s^2]
  const S lo(-4.9), hi(4.9);
  S vz(0.1);
  ASSERT_EQ(obs.update_vertical(S(0), vz, S(g), S(g), lo, hi, S(dt), false), Status::kOk);
  const double tol = std::is_same<S, float>::value ? 5e-4 : 1e-11;
  for (int k = 1; k <= 200; ++k) {
    const double a_z = g * (1.0 + 0.1 * std::sin(0.2 * k));  // the thrust's vertical accel
    vz += S(dt * ((a_z - g) + d));
    ASSERT_EQ(obs.update_vertical(S(k * dt), vz, S(a_z), S(g), lo, hi, S(dt), false), Status::kOk);
    ASSERT_NEAR(value_of(obs.estimate_z_m_s2()), d * (1.0 - std::pow(1.0 - alpha, k)),
                tol * std::abs(d))
        << k;
  }
  const S held = obs.estimate_z_m_s2();
  vz += S(dt * 30.0);  // a jump while a rotor is at a limit: not read
  ASSERT_EQ(obs.update_vertical(S(201 * dt), vz, S(g), S(g), lo, hi, S(dt), true), Status::kOk);
  EXPECT_EQ(value_of(obs.estimate_z_m_s2()), value_of(held));
  EXPECT_EQ(obs.update_vertical(S(202 * dt), S(std::numeric_limits<double>::quiet_NaN()), S(g),
                                S(g), lo, hi, S(dt), false),
            Status::kNonFiniteInput);
  EXPECT_EQ(value_of(obs.estimate_z_m_s2()), value_of(held));
  // A pull beyond what the thrust band holds: the estimate stops at lo.
  for (int k = 203; k <= 1500; ++k) {
    vz += S(dt * -20.0);
    (void)obs.update_vertical(S(k * dt), vz, S(g), S(g), lo, hi, S(dt), false);
    ASSERT_GE(value_of(obs.estimate_z_m_s2()), value_of(lo));
  }
  EXPECT_EQ(value_of(obs.estimate_z_m_s2()), value_of(lo));
  obs.reset();
  EXPECT_EQ(value_of(obs.estimate_z_m_s2()), 0.0);
}

// The attitude part on Eqs. (10)-(12) with a torque disturbance d per axis (the rates
// integrated exactly over each step from the model's mean acceleration plus d): for the first
// time constant's worth of samples (200 at dt / tau = 0.005) the estimate is the running mean
// of the disturbance (computed here), then a step of it is followed as the closed form of a
// first-order filter, whatever the model's acceleration does; a NaN keeps it; beyond its
// bound it stops there; reset() forgets it.
TYPED_TEST(DisturbanceObserverTest, TheAttitudeEstimateFollowsAStepAndIsBounded) {
  using S = TypeParam;
  OffsetFreeSettings<S> set;
  set.enabled = true;
  set.attitude_time_constant_s = S(2);
  DisturbanceObserver<S> obs(set);
  const double dt = 0.01, alpha = dt / 2.0;
  const S bound[3] = {S(50.0), S(50.0), S(5.0)};  // [rad/s^2]
  const S zero[3] = {S(0), S(0), S(0)};
  S rates[3] = {S(0.1), S(-0.2), S(0.05)};
  ASSERT_EQ(obs.update_attitude(S(0), rates, zero, bound, S(dt)), Status::kOk);
  const double tol = std::is_same<S, float>::value ? 2e-3 : 1e-11;
  double sum[3] = {0, 0, 0};
  for (int k = 1; k <= 200; ++k) {  // the start: the running mean
    const double d[3] = {9.3 + 2.0 * std::sin(0.7 * k), -4.0 + std::cos(0.3 * k), 0.7};
    const S model[3] = {S(3.0 * std::sin(0.3 * k)), S(-2.0 * std::cos(0.1 * k)), S(0.5)};
    for (int i = 0; i < 3; ++i) {
      rates[i] += S(dt) * (model[i] + S(d[i]));
      sum[i] += d[i];
    }
    ASSERT_EQ(obs.update_attitude(S(k * dt), rates, model, bound, S(dt)), Status::kOk);
    for (int i = 0; i < 3; ++i) {
      ASSERT_NEAR(value_of(obs.estimate_attitude_rad_s2()(i)), sum[i] / k, tol * 10.0)
          << k << " axis " << i;
    }
  }
  const double d1[3] = {-6.0, 2.5, -0.4};  // then a step, filtered
  double e0[3];
  for (int i = 0; i < 3; ++i) e0[i] = value_of(obs.estimate_attitude_rad_s2()(i));
  for (int n = 1; n <= 600; ++n) {
    const int k = 200 + n;
    const S model[3] = {S(3.0 * std::sin(0.3 * k)), S(-2.0 * std::cos(0.1 * k)), S(0.5)};
    for (int i = 0; i < 3; ++i) rates[i] += S(dt) * (model[i] + S(d1[i]));
    ASSERT_EQ(obs.update_attitude(S(k * dt), rates, model, bound, S(dt)), Status::kOk);
    for (int i = 0; i < 3; ++i) {
      ASSERT_NEAR(value_of(obs.estimate_attitude_rad_s2()(i)),
                  d1[i] + (e0[i] - d1[i]) * std::pow(1.0 - alpha, n), tol * 10.0)
          << n << " axis " << i;
    }
  }
  const Vec3<S> held = obs.estimate_attitude_rad_s2();
  const S bad[3] = {rates[0], S(std::numeric_limits<double>::quiet_NaN()), rates[2]};
  EXPECT_EQ(obs.update_attitude(S(802 * dt), bad, zero, bound, S(dt)), Status::kNonFiniteInput);
  EXPECT_EQ(value_of(obs.estimate_attitude_rad_s2()(1)), value_of(held(1)));
  // A yaw torque beyond the bound: the estimate stops at it.
  for (int k = 803; k <= 3000; ++k) {
    rates[2] += S(dt * 40.0);
    (void)obs.update_attitude(S(k * dt), rates, zero, bound, S(dt));
    ASSERT_LE(value_of(obs.estimate_attitude_rad_s2()(2)), value_of(bound[2]));
  }
  EXPECT_EQ(value_of(obs.estimate_attitude_rad_s2()(2)), value_of(bound[2]));
  obs.reset();
  EXPECT_EQ(value_of(obs.estimate_attitude_rad_s2().norm()), 0.0);
}

// AutoDiff: the derivative of the estimate with respect to the disturbance is that of the
// closed form, 1 - (1 - a)^n.
TEST(DisturbanceObserver, AutoDiffCarriesTheDerivativeOfTheEstimate) {
  using AD = test::AD;
  OffsetFreeSettings<AD> set;
  set.enabled = true;
  DisturbanceObserver<AD> obs(set);
  const double dt = 0.01, accel = 9.81;
  AD d0(0.04, 2, 0);  // d/d(d_x)
  const Vec2<AD> d(d0, AD(0.0));
  Vec2<AD> v = Vec2<AD>::Zero();
  const Vec2<AD> lo(AD(-0.2), AD(-0.2)), hi(AD(0.2), AD(0.2));
  (void)obs.update(AD(0), v, Vec2<AD>::Zero(), AD(accel), lo, hi, AD(dt), false);
  for (int k = 1; k <= 50; ++k) {
    v = model_step<AD>(v, Vec2<AD>::Zero(), d, accel, dt);
    (void)obs.update(AD(k * dt), v, Vec2<AD>::Zero(), AD(accel), lo, hi, AD(dt), false);
  }
  const double expect = 1.0 - std::pow(1.0 - dt / 0.5, 50);
  EXPECT_NEAR(obs.estimate()(0).derivatives()(0), expect, 1e-9);
}

// Frozen while the inner loop could not give the move (a rotor at a limit): the estimate holds,
// frozen() says so, and the next free step resumes from the held value.
TEST(DisturbanceObserver, FreezesWhileTheInnerLoopIsAtALimit) {
  OffsetFreeSettings<double> set;
  set.enabled = true;
  DisturbanceObserver<double> obs(set);
  const Vec2<double> lo(-0.2, -0.2), hi(0.2, 0.2), d(0.05, 0.0);
  Vec2<double> v = Vec2<double>::Zero();
  (void)obs.update(0.0, v, Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  for (int k = 1; k <= 20; ++k) {
    v = model_step<double>(v, Vec2<double>::Zero(), d, 9.81, 0.01);
    (void)obs.update(k * 0.01, v, Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  }
  const double held = obs.estimate()(0);
  ASSERT_GT(held, 0.01);
  for (int k = 21; k <= 40; ++k) {
    v = model_step<double>(v, Vec2<double>::Zero(), Vec2<double>(0.5, 0.0), 9.81, 0.01);
    (void)obs.update(k * 0.01, v, Vec2<double>::Zero(), 9.81, lo, hi, 0.01, true);
    EXPECT_TRUE(obs.frozen());
    EXPECT_EQ(obs.estimate()(0), held) << k;
  }
  v = model_step<double>(v, Vec2<double>::Zero(), d, 9.81, 0.01);
  (void)obs.update(0.41, v, Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  EXPECT_FALSE(obs.frozen());
  EXPECT_NEAR(obs.estimate()(0), held + 0.02 * (0.05 - held), 1e-12);
}

// Bounded by what the box can hold, d_hat in [-f hi, -f lo]: a disturbance of 0.5 (beyond the
// box of 0.2) gives 0.2, or 0.1 with bound_fraction 0.5; an asymmetric box bounds each side.
TEST(DisturbanceObserver, IsBoundedByWhatTheBoxCanHold) {
  for (const double f : {1.0, 0.5}) {
    OffsetFreeSettings<double> set;
    set.enabled = true;
    set.bound_fraction = f;
    DisturbanceObserver<double> obs(set);
    const Vec2<double> lo(-0.2, -0.1), hi(0.1, 0.2), d(0.5, 0.5);
    Vec2<double> v = Vec2<double>::Zero();
    (void)obs.update(0.0, v, Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
    for (int k = 1; k <= 1000; ++k) {
      v = model_step<double>(v, Vec2<double>::Zero(), d, 9.81, 0.01);
      (void)obs.update(k * 0.01, v, Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
      ASSERT_LE(obs.estimate()(0), f * 0.2 + 1e-15);
      ASSERT_LE(obs.estimate()(1), f * 0.1 + 1e-15);
    }
    EXPECT_DOUBLE_EQ(obs.estimate()(0), f * 0.2);  // -f lo_x
    EXPECT_DOUBLE_EQ(obs.estimate()(1), f * 0.1);  // -f lo_y
  }
}

// A gap (no update for more than two model steps), a time that goes back, and the first sample
// after reset() only restart the difference; the estimate is kept (reset() clears it).
TEST(DisturbanceObserver, AGapRestartsTheDifferenceOnly) {
  OffsetFreeSettings<double> set;
  set.enabled = true;
  DisturbanceObserver<double> obs(set);
  const Vec2<double> lo(-0.2, -0.2), hi(0.2, 0.2);
  (void)obs.update(0.0, Vec2<double>::Zero(), Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  (void)obs.update(0.01, Vec2<double>(0.01, 0.0), Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  const double e = obs.estimate()(0);
  ASSERT_GT(e, 0.0);
  // 0.05 s later: a jump of 5 m/s is not read as a disturbance.
  (void)obs.update(0.06, Vec2<double>(5.0, 0.0), Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  EXPECT_EQ(obs.estimate()(0), e);
  (void)obs.update(0.05, Vec2<double>(-5.0, 0.0), Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  EXPECT_EQ(obs.estimate()(0), e);
  obs.reset();
  EXPECT_EQ(obs.estimate()(0), 0.0);
  (void)obs.update(1.0, Vec2<double>(3.0, 0.0), Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  EXPECT_EQ(obs.estimate()(0), 0.0);
}

TEST(DisturbanceObserver, NonFiniteInputKeepsTheEstimate) {
  OffsetFreeSettings<double> set;
  set.enabled = true;
  DisturbanceObserver<double> obs(set);
  const Vec2<double> lo(-0.2, -0.2), hi(0.2, 0.2);
  (void)obs.update(0.0, Vec2<double>::Zero(), Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  (void)obs.update(0.01, Vec2<double>(0.01, 0.0), Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false);
  const Vec2<double> e = obs.estimate();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(
      obs.update(0.02, Vec2<double>(nan, 0.0), Vec2<double>::Zero(), 9.81, lo, hi, 0.01, false),
      Status::kNonFiniteInput);
  EXPECT_EQ(obs.update(0.02, Vec2<double>::Zero(), Vec2<double>::Zero(), 9.81, lo,
                       Vec2<double>(nan, 0.2), 0.01, false),
            Status::kNonFiniteInput);
  EXPECT_EQ(
      obs.update(0.02, Vec2<double>::Zero(), Vec2<double>(0.0, nan), 9.81, lo, hi, 0.01, false),
      Status::kNonFiniteInput);
  EXPECT_EQ(obs.estimate(), e);
}

TYPED_TEST(DisturbanceObserverTest, UpdateDoesNotAllocate) {
  using S = TypeParam;
  OffsetFreeSettings<S> set;
  set.enabled = true;
  DisturbanceObserver<S> obs(set);
  const Vec2<S> lo(S(-0.2), S(-0.2)), hi(S(0.2), S(0.2)), v(S(0.1), S(0.0));
  Status st = Status::kInvalidArgument;
  EXPECT_NO_ALLOCATION(
      st = obs.update(S(0.01), v, Vec2<S>::Zero(), S(9.81), lo, hi, S(0.01), false));
  EXPECT_EQ(st, Status::kOk);
}

// Settings: each bad field named; the Controller checks them only when offset_free is on.
TEST(OffsetFreeSettings, BadFieldsAreNamed) {
  OffsetFreeSettings<double> s;
  EXPECT_TRUE(s.check().empty());
  s.time_constant_s = 0.0;
  s.bound_fraction = 1.5;
  const ConfigIssues issues = s.check();
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].field, "offset_free.time_constant_s");
  EXPECT_EQ(issues[1].field, "offset_free.bound_fraction");
  s.bound_fraction = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.check().size(), 2u);
  OffsetFreeSettings<double> slow;
  slow.attitude_time_constant_s = std::numeric_limits<double>::infinity();
  const ConfigIssues a = slow.check();
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].field, "offset_free.attitude_time_constant_s");

  auto cfg = ControllerConfig<double>::digital();
  cfg.offset_free.time_constant_s = -1.0;
  EXPECT_TRUE(Controller<double>::check(cfg).empty());  // off: not read
  cfg.offset_free.enabled = true;
  const ConfigIssues c = Controller<double>::check(cfg);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].field, "controller.offset_free.time_constant_s");
}

/// The controller on a point mass whose attitude is what the controller asks (the inner loop
/// perfect): horizontal acceleration g (u_x, u_y) of Eqs. (38)-(39) at that attitude, plus a
/// constant disturbance `a_m_s2` along x, integrated at 1 ms from rest at (0, 0, 1) m; the
/// altitude and yaw held. Returns the last output; `x_end` the last state.
ControllerOutput<double> fly_point_mass(Controller<double>& c, double a_m_s2, double t_end,
                                        State<double>& x_end) {
  using namespace state_index;
  const test::HoldPoint target;
  State<double> x = State<double>::Zero();
  x(kZ) = 1.0;
  ControllerOutput<double> out;
  const double T = 1e-3, g = 9.81;
  for (int k = 0; k * T <= t_end; ++k) {
    (void)c.step(k * T, x, target, out);
    x(kPhi) = out.phi_r;  // the inner loop gives the attitude asked at once
    x(kTheta) = out.theta_r;
    const Vec2<double> u = virtual_control(x(kPhi), x(kTheta), x(kPsi));  // Eqs. (38)-(39)
    const Vec2<double> acc(g * u(0) + a_m_s2, g * u(1));
    x(kX) += T * x(kXd);
    x(kY) += T * x(kYd);
    x(kXd) += T * acc(0);
    x(kYd) += T * acc(1);
  }
  x_end = x;
  return out;
}

// The Controller's wiring on that point mass in a constant 0.5 m/s^2 push along x: with
// offset_free on, the estimate is reported in m/s^2 (ControllerOutput::disturbance_m_s2), the
// move leans into it (u_x = -0.5 / 9.81 at rest) and the position error goes to zero; with it
// off nothing is estimated and the MPC of the paper holds an offset.
TEST(OffsetFreeController, EstimatesLeansIntoAndCancelsTheDisturbance) {
  auto off = ControllerConfig<double>::digital();
  auto on = off;
  on.offset_free.enabled = true;
  Controller<double> c_off(off), c_on(on);
  State<double> x_off, x_on;
  const ControllerOutput<double> o_off = fly_point_mass(c_off, 0.5, 10.0, x_off);
  const ControllerOutput<double> o_on = fly_point_mass(c_on, 0.5, 10.0, x_on);
  EXPECT_EQ(o_off.disturbance_m_s2(0), 0.0);
  EXPECT_GT(x_off(state_index::kX), 0.005);  // the offset without it
  EXPECT_NEAR(o_on.disturbance_m_s2(0), 0.5, 1e-3);
  EXPECT_NEAR(o_on.disturbance_m_s2(1), 0.0, 1e-9);
  EXPECT_FALSE(o_on.disturbance_frozen);
  EXPECT_NEAR(o_on.u_xy(0), -0.5 / 9.81, 1e-4);
  EXPECT_LT(std::abs(x_on(state_index::kX)), 1e-4);
  EXPECT_LT(std::abs(x_on(state_index::kXd)), 1e-4);
  // reset() forgets the estimate.
  c_on.reset();
  EXPECT_EQ(c_on.hold().disturbance_m_s2(0), 0.0);
}

// OffsetFreeTicks on a held attitude, rates, thrust and torques: the means are the model's
// accelerations computed here from Eqs. (10)-(12), (29) and (38)-(39) (independently of the
// class's trapezoid), whatever the number of ticks; clear() starts the next step's sums; before
// any tick the fallbacks are used.
TEST(OffsetFreeTicks, MeansAreTheModelsAccelerationsOfAHeldTick) {
  using namespace state_index;
  const QuadParams<double> q = QuadParams<double>::paper();
  OffsetFreeTicks<double> sums(q, true);
  sums.reset();
  State<double> x = State<double>::Zero();
  x(kPhi) = 0.1;
  x(kTheta) = -0.05;
  x(kPsi) = 0.7;
  x(kPhid) = 0.2;
  x(kThetad) = -0.3;
  x(kPsid) = 0.5;
  const Vec4<double> wrench(0.02, -0.01, 0.003, 8.0);
  const double h = 1e-3;  // J_r Omega [N m s]
  double fallback[3];
  sums.mean_angular(x, fallback);  // no tick: coupling with no momentum and no torque yet
  EXPECT_DOUBLE_EQ(fallback[2], 0.2 * -0.3 * (q.Ixx_kgm2 - q.Iyy_kgm2) / q.Izz_kgm2);
  EXPECT_EQ(sums.mean_vertical(4.0), 4.0);
  sums.record(wrench, h);   // a tick before the first summed one (each end's coupling is
  sums.add_tick(x, false);  // taken with the rotor momentum of its time)
  for (int k = 0; k < 7; ++k) {
    sums.record(wrench, h);
    sums.add_tick(x, true);
  }
  EXPECT_EQ(sums.ticks(), 7);
  const double a = wrench(3) / q.mass_kg;
  const Vec2<double> u = virtual_control(x(kPhi), x(kTheta), x(kPsi));
  EXPECT_NEAR(sums.mean_horizontal(0.0)(0), a * u(0), 1e-12);
  EXPECT_NEAR(sums.mean_horizontal(0.0)(1), a * u(1), 1e-12);
  EXPECT_NEAR(sums.mean_vertical(0.0), a * std::cos(0.1) * std::cos(-0.05), 1e-12);
  const double p = 0.2, th = -0.3, r = 0.5;
  const double expect[3] = {
      th * r * (q.Iyy_kgm2 - q.Izz_kgm2) / q.Ixx_kgm2 - h / q.Ixx_kgm2 * th + 0.02 / q.Ixx_kgm2,
      p * r * (q.Izz_kgm2 - q.Ixx_kgm2) / q.Iyy_kgm2 + h / q.Iyy_kgm2 * p - 0.01 / q.Iyy_kgm2,
      p * th * (q.Ixx_kgm2 - q.Iyy_kgm2) / q.Izz_kgm2 + 0.003 / q.Izz_kgm2};
  double mean[3];
  sums.mean_angular(x, mean);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(mean[i], expect[i], 1e-9 * std::abs(expect[i])) << i;
  EXPECT_EQ(sums.thrust_N(), 8.0);
  sums.clear();
  EXPECT_EQ(sums.ticks(), 0);
  EXPECT_EQ(sums.mean_vertical(4.0), 4.0);
  // Without the attitude part the torques are not read: the fallback is the coupling alone.
  OffsetFreeTicks<double> plain(q, false);
  plain.reset();
  plain.record(wrench, h);
  double none[3];
  plain.mean_angular(x, none);
  EXPECT_DOUBLE_EQ(none[2], 0.2 * -0.3 * (q.Ixx_kgm2 - q.Iyy_kgm2) / q.Izz_kgm2);
}

// The Controller's wiring of the attitude estimate, on the library's own plant (QuadDynamics,
// RK4 at 1 ms) with a constant roll and pitch torque: the estimate is the torque over the
// inertia (Eqs. (10)-(12)), bounded by the torque the rotors give from hover, and the attitude
// and position hold with no offset; with offset_free.attitude off nothing is estimated and the
// attitude holds an offset. reset() forgets it.
TEST(OffsetFreeController, EstimatesAndCancelsATorque) {
  using namespace state_index;
  auto on = ControllerConfig<double>::digital();
  on.offset_free.enabled = true;
  auto off = on;
  off.offset_free.attitude = false;
  const Vec3<double> tau(0.05, -0.03, 0.002);  // [N m]
  const QuadDynamics<double> plant(on.quad);
  const ConstantDisturbance<double> push(Vec3<double>::Zero(), tau);
  const test::HoldPoint target;
  auto fly = [&](const ControllerConfig<double>& cfg, State<double>& x) {
    Controller<double> c(cfg);
    x = State<double>::Zero();
    x(kZ) = 1.0;
    ControllerOutput<double> out;
    const double T = 1e-3;
    for (int k = 0; k < 30000; ++k) {  // 15 time constants of the attitude estimate
      (void)c.step(k * T, x, target, out);
      const DisturbanceAccel<double> d =
          disturbance_accel(on.quad, Vec3<double>(Vec3<double>::Zero()), tau);
      const Vec4<double> w = c.mixer().wrench(out.omega_rad_s);
      const double Om = Mixer<double>::gyro_omega(out.omega_rad_s);
      auto f = [&](const State<double>& s) { return plant.derivative_wrench(s, w, Om, d); };
      const State<double> k1 = f(x), k2 = f(x + 0.5 * T * k1), k3 = f(x + 0.5 * T * k2),
                          k4 = f(x + T * k3);
      x += T / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    return out;
  };
  State<double> x_on, x_off;
  const ControllerOutput<double> o_on = fly(on, x_on), o_off = fly(off, x_off);
  const Vec3<double> d =
      disturbance_accel(on.quad, Vec3<double>(Vec3<double>::Zero()), tau).tail<3>();
  EXPECT_LT((o_on.disturbance_attitude_rad_s2 - d).norm(), 1e-3 * d.norm())
      << o_on.disturbance_attitude_rad_s2.transpose();
  EXPECT_EQ(o_off.disturbance_attitude_rad_s2.norm(), 0.0);
  EXPECT_LT(std::abs(x_on(kPhi) - o_on.phi_r), 1e-6);
  EXPECT_LT(std::abs(x_on(kTheta) - o_on.theta_r), 1e-6);
  EXPECT_LT(std::abs(x_on(kPsi)), 1e-6);
  EXPECT_LT(std::abs(x_on(kZ) - 1.0), 1e-5);
  EXPECT_LT(x_on.head<2>().norm(), 1e-5);
  EXPECT_GT(std::abs(x_off(kPsi)), 1e-4);  // the yaw offset without it
}

}  // namespace
}  // namespace smcmpc
