// Tests for include/smcmpc/trajectory.hpp: the Case I helix (Eqs. (67)-(69)) and the Case II
// piecewise path (Eqs. (70)-(72)): values at the ends, derivatives against central differences
// and AutoDiff, continuity and velocity jumps at the breakpoints, the 0.55 mm z jump at 40 s
// (ERRATA E15), the one-sided breakpoint convention, and no allocation; the Lissajous curve and
// figure-eight (derivatives, the closed-form peak lateral acceleration against a dense scan).
#include "smcmpc/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <utility>

#include "alloc_counter.hpp"
#include "test_support.hpp"

// Every member compiles for every scalar.
template class smcmpc::HelixTrajectory<float>;
template class smcmpc::HelixTrajectory<double>;
template class smcmpc::HelixTrajectory<smcmpc::test::AD>;
template class smcmpc::WaypointTrajectory<float>;
template class smcmpc::WaypointTrajectory<double>;
template class smcmpc::WaypointTrajectory<smcmpc::test::AD>;
template struct smcmpc::HelixParams<float>;
template struct smcmpc::HelixParams<double>;
template struct smcmpc::HelixParams<smcmpc::test::AD>;
template class smcmpc::LissajousTrajectory<float>;
template class smcmpc::LissajousTrajectory<double>;
template class smcmpc::LissajousTrajectory<smcmpc::test::AD>;
template struct smcmpc::LissajousParams<float>;
template struct smcmpc::LissajousParams<double>;
template struct smcmpc::LissajousParams<smcmpc::test::AD>;

namespace smcmpc {
namespace {

constexpr double kPi = EIGEN_PI;

template <typename S>
double tol(double dbl, double flt) {
  return ScalarTraits<S>::epsilon() > 1e-10 ? flt : dbl;
}

/// The trajectory in double, as a 9-vector [pos; vel; acc].
Eigen::Matrix<double, 9, 1> sample(const Trajectory<double>& tr, double t) {
  TrajectoryPoint<double> p;
  tr.evaluate(t, p);
  Eigen::Matrix<double, 9, 1> v;
  v << p.pos_m, p.vel_m_s, p.acc_m_s2;
  return v;
}

// Reference values written straight from the equations, in double.
Eigen::Matrix<double, 9, 1> helix_eq(double t) {
  const double a = 4, w = kPi / 30, zv = 0.05;
  Eigen::Matrix<double, 9, 1> v;
  v << a * std::cos(w * t) - 3, a * std::sin(w * t), zv * t,          // Eqs. (67)-(69)
      -a * w * std::sin(w * t), a * w * std::cos(w * t), zv,          // Eqs. (67)-(69)
      -a * w * w * std::cos(w * t), -a * w * w * std::sin(w * t), 0;  // d/dt of the above
  return v;
}

Eigen::Vector3d waypoint_pos_eq(double t) {
  Eigen::Vector3d p;
  // Eq. (70)
  p(0) = t < 4 * kPi ? 0.5 * std::cos(0.5 * t) : t < 20 ? 0.5 : t < 30 ? 0.25 * t - 4.5 : 3.0;
  // Eq. (71)
  p(1) = t < 4 * kPi ? 0.5 * std::sin(0.5 * t)
         : t < 20    ? 0.25 * t - kPi
         : t < 30    ? 5 - kPi
         : t < 40    ? -0.25 * t + 12.5 - kPi
                     : 2.5 - kPi;
  // Eq. (72)
  p(2) = t < 4 * kPi ? 0.125 * t + 1 : t < 40 ? 0.5 * kPi + 1 : std::exp(-0.2 * t + 8.944);
  return p;
}

template <typename S>
class TrajectoryTest : public ::testing::Test {};
TYPED_TEST_SUITE(TrajectoryTest, test::Scalars);

TYPED_TEST(TrajectoryTest, HelixMatchesEqs67To69AtStartQuarterAndEnd) {
  using S = TypeParam;
  const HelixTrajectory<S> helix;
  EXPECT_NEAR(value_of(helix.duration_s()), 60.0, 0.0);  // ERRATA E6
  EXPECT_EQ(helix.breakpoint_count(), 0);
  for (const double t : {0.0, 15.0, 37.3, 60.0}) {
    TrajectoryPoint<S> p;
    helix.evaluate(S(t), p);
    const Eigen::Matrix<double, 9, 1> e = helix_eq(t);
    EXPECT_MATRIX_NEAR(test::values(p.pos_m), e.head<3>(), (tol<S>(1e-13, 1e-5))) << "t = " << t;
    EXPECT_MATRIX_NEAR(test::values(p.vel_m_s), e.segment<3>(3), (tol<S>(1e-14, 1e-6)))
        << "t = " << t;
    EXPECT_MATRIX_NEAR(test::values(p.acc_m_s2), e.tail<3>(), (tol<S>(1e-14, 1e-6))) << "t = " << t;
    EXPECT_EQ(value_of(p.yaw_rad), 0.0);
    EXPECT_EQ(value_of(p.yaw_rate_rad_s), 0.0);
    EXPECT_EQ(value_of(p.yaw_acc_rad_s2), 0.0);
  }
  // Literal checks of the geometry: start at (a - 3, 0, 0), a quarter turn at (-3, a, 15 z_v),
  // one full turn at 60 s back over the start, 3 m higher.
  TrajectoryPoint<S> p;
  helix.evaluate(S(0), p);
  EXPECT_MATRIX_NEAR(test::values(p.pos_m), Eigen::Vector3d(1, 0, 0), (tol<S>(1e-15, 1e-6)));
  helix.evaluate(S(15), p);
  EXPECT_MATRIX_NEAR(test::values(p.pos_m), Eigen::Vector3d(-3, 4, 0.75), (tol<S>(1e-14, 1e-5)));
  helix.evaluate(S(60), p);
  EXPECT_MATRIX_NEAR(test::values(p.pos_m), Eigen::Vector3d(1, 0, 3), (tol<S>(1e-13, 1e-5)));
}

TYPED_TEST(TrajectoryTest, WaypointMatchesEqs70To72AtStartAndEnd) {
  using S = TypeParam;
  const WaypointTrajectory<S> wp;
  EXPECT_NEAR(value_of(wp.duration_s()), 80.0, 0.0);
  TrajectoryPoint<S> p;
  wp.evaluate(S(0), p);  // first pieces
  EXPECT_MATRIX_NEAR(test::values(p.pos_m), Eigen::Vector3d(0.5, 0, 1), (tol<S>(1e-15, 1e-6)));
  EXPECT_MATRIX_NEAR(test::values(p.vel_m_s), Eigen::Vector3d(0, 0.25, 0.125),
                     (tol<S>(1e-15, 1e-6)));
  EXPECT_MATRIX_NEAR(test::values(p.acc_m_s2), Eigen::Vector3d(-0.125, 0, 0),
                     (tol<S>(1e-15, 1e-6)));
  wp.evaluate(S(80), p);  // last pieces, closed at 80 s
  const double e80 = std::exp(-0.2 * 80 + 8.944);
  EXPECT_MATRIX_NEAR(test::values(p.pos_m), Eigen::Vector3d(3, 2.5 - kPi, e80),
                     (tol<S>(1e-14, 1e-5)));
  EXPECT_MATRIX_NEAR(test::values(p.vel_m_s), Eigen::Vector3d(0, 0, -0.2 * e80),
                     (tol<S>(1e-15, 1e-6)));
  EXPECT_MATRIX_NEAR(test::values(p.acc_m_s2), Eigen::Vector3d(0, 0, 0.04 * e80),
                     (tol<S>(1e-15, 1e-6)));
  EXPECT_EQ(value_of(p.yaw_rad), 0.0);
  // Inside each piece, against the equations.
  for (const double t : {1.0, 7.0, 12.0, 15.0, 25.0, 35.0, 45.0, 70.0}) {
    wp.evaluate(S(t), p);
    EXPECT_MATRIX_NEAR(test::values(p.pos_m), waypoint_pos_eq(t), (tol<S>(1e-14, 1e-5)))
        << "t = " << t;
  }
}

TYPED_TEST(TrajectoryTest, BreakpointsAreListedAscending) {
  using S = TypeParam;
  const WaypointTrajectory<S> wp;
  ASSERT_EQ(wp.breakpoint_count(), 4);
  const double expected[4] = {4 * kPi, 20, 30, 40};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(value_of(wp.breakpoint(i)), expected[i], tol<S>(1e-15, 1e-5));
    if (i > 0) {
      EXPECT_LT(value_of(wp.breakpoint(i - 1)), value_of(wp.breakpoint(i)));
    }
  }
  EXPECT_EQ(value_of(wp.breakpoint(-1)), 0.0);
  EXPECT_EQ(value_of(wp.breakpoint(4)), 0.0);
}

// AutoDiff through t: d(pos)/dt must equal vel and d(vel)/dt must equal acc (checks the
// analytic derivatives with the same template code the controller runs).
TEST(Trajectory, AutoDiffTimeDerivativesMatchVelocityAndAcceleration) {
  using AD = test::AD;
  const HelixTrajectory<AD> helix;
  const WaypointTrajectory<AD> wp;
  for (const Trajectory<AD>* tr :
       {static_cast<const Trajectory<AD>*>(&helix), static_cast<const Trajectory<AD>*>(&wp)}) {
    for (double t = 0.05; t < 80; t += 0.37) {
      TrajectoryPoint<AD> p;
      tr->evaluate(AD(t, Eigen::Vector2d(1, 0)), p);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(p.pos_m(k).derivatives()(0), p.vel_m_s(k).value(), 1e-13) << t << " " << k;
        EXPECT_NEAR(p.vel_m_s(k).derivatives()(0), p.acc_m_s2(k).value(), 1e-13) << t;
      }
    }
  }
}

// Central differences away from the breakpoints (at least 1 ms from each).
TEST(Trajectory, DerivativesMatchCentralFiniteDifferences) {
  const HelixTrajectory<double> helix;
  const WaypointTrajectory<double> wp;
  const double h = 1e-4;
  int checked = 0;
  const std::pair<const Trajectory<double>*, double> cases[2] = {{&helix, helix.duration_s()},
                                                                 {&wp, wp.duration_s()}};
  for (const auto& [tr, duration_s] : cases) {
    for (double t = 0.013; t < duration_s; t += 0.0917) {
      bool near_bp = false;
      for (int i = 0; i < tr->breakpoint_count(); ++i) {
        near_bp = near_bp || std::abs(t - tr->breakpoint(i)) < 1e-3;
      }
      if (near_bp) continue;
      const Eigen::Matrix<double, 9, 1> p = sample(*tr, t), pp = sample(*tr, t + h),
                                        pm = sample(*tr, t - h);
      const Eigen::Matrix<double, 6, 1> fd = (pp.head<6>() - pm.head<6>()) / (2 * h);
      EXPECT_MATRIX_NEAR(fd, p.tail<6>(), 1e-8) << "t = " << t;
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

// Case II: position is continuous at every breakpoint (z excepted at 40 s, ERRATA E15), and the
// velocity jumps are those of the paper's pieces: the slopes of Eqs. (70)-(72) on either side.
TEST(Trajectory, WaypointBreakpointsContinuityAndVelocityJumps) {
  const WaypointTrajectory<double> wp;
  const double e40 = std::exp(-0.2 * 40 + 8.944);
  // Expected [v(t_k) - v(t_k^-)] from the slopes of the pieces meeting at t_k.
  Eigen::Matrix<double, 3, 4> expected_dv;
  expected_dv.col(0) << -0.25 * std::sin(2 * kPi), 0.25 - 0.25 * std::cos(2 * kPi), -0.125;
  expected_dv.col(1) << 0.25, -0.25, 0;
  expected_dv.col(2) << -0.25, -0.25, 0;
  expected_dv.col(3) << 0, 0.25, -0.2 * e40;
  std::ostringstream report;
  report << std::setprecision(6) << std::fixed;
  for (int k = 0; k < wp.breakpoint_count(); ++k) {
    const double tk = wp.breakpoint(k);
    const double left = std::nextafter(tk, 0.0);  // the last instant of the previous piece
    const Eigen::Matrix<double, 9, 1> a = sample(wp, left), b = sample(wp, tk);
    const Eigen::Vector3d dp = b.head<3>() - a.head<3>(), dv = b.segment<3>(3) - a.segment<3>(3),
                          da = b.tail<3>() - a.tail<3>();
    if (k == 3) {
      EXPECT_MATRIX_NEAR(dp.head<2>(), Eigen::Vector2d::Zero(), 1e-12) << "t = " << tk;
    } else {
      EXPECT_MATRIX_NEAR(dp, Eigen::Vector3d::Zero(), 1e-12) << "t = " << tk;
    }
    EXPECT_MATRIX_NEAR(dv, expected_dv.col(k), 1e-12) << "t = " << tk;
    report << "t = " << tk << " s: dpos = [" << dp.transpose() << "] m, dvel = [" << dv.transpose()
           << "] m/s, dacc = [" << da.transpose() << "] m/s^2\n";
    std::ostringstream dv_text;
    dv_text << dv.transpose();
    ::testing::Test::RecordProperty("velocity_jump_" + std::to_string(k), dv_text.str());
  }
  std::cout << "Case II breakpoint jumps (value at t_k minus value just before):\n" << report.str();
}

// ERRATA E15: the last z piece exp(-0.2 t + 8.944) starts 0.554 mm below 0.5 pi + 1 at 40 s.
// Kept on purpose: it is the paper's trajectory.
TEST(Trajectory, WaypointZJumpsAboutHalfAMillimetreAt40s) {
  const WaypointTrajectory<double> wp;
  const Eigen::Matrix<double, 9, 1> a = sample(wp, std::nextafter(40.0, 0.0)), b = sample(wp, 40.0);
  const double jump = b(2) - a(2);
  EXPECT_NEAR(jump, std::exp(0.944) - (0.5 * kPi + 1), 1e-12);
  EXPECT_LT(jump, -0.4e-3);  // -0.554 mm: the new piece starts lower
  EXPECT_GT(jump, -0.7e-3);
  std::cout << "Case II z jump at 40 s: " << jump * 1e3 << " mm\n";
  ::testing::Test::RecordProperty("z_jump_40s_mm", std::to_string(jump * 1e3));
}

// At a breakpoint the value, velocity and acceleration are those of the piece that starts there.
TEST(Trajectory, BreakpointValuesComeFromThePieceThatStartsThere) {
  const WaypointTrajectory<double> wp;
  TrajectoryPoint<double> p;
  wp.evaluate(4 * kPi, p);  // x, y, z all switch to their second pieces
  EXPECT_MATRIX_NEAR(p.vel_m_s, Eigen::Vector3d(0, 0.25, 0), 0.0);
  EXPECT_MATRIX_NEAR(p.acc_m_s2, Eigen::Vector3d(0, 0, 0), 0.0);
  wp.evaluate(20.0, p);
  EXPECT_MATRIX_NEAR(p.vel_m_s, Eigen::Vector3d(0.25, 0, 0), 0.0);
  wp.evaluate(30.0, p);
  EXPECT_MATRIX_NEAR(p.vel_m_s, Eigen::Vector3d(0, -0.25, 0), 0.0);
  wp.evaluate(40.0, p);
  EXPECT_NEAR(p.pos_m(2), std::exp(0.944), 1e-12);
  EXPECT_NEAR(p.vel_m_s(2), -0.2 * std::exp(0.944), 1e-12);
  EXPECT_NEAR(p.vel_m_s(1), 0.0, 0.0);
}

TEST(Trajectory, NonFiniteTimeGivesNonFiniteReference) {
  const HelixTrajectory<double> helix;
  const WaypointTrajectory<double> wp;
  for (const Trajectory<double>* tr : {static_cast<const Trajectory<double>*>(&helix),
                                       static_cast<const Trajectory<double>*>(&wp)}) {
    for (const double t :
         {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      TrajectoryPoint<double> p;
      tr->evaluate(t, p);
      EXPECT_TRUE(std::isnan(p.pos_m(0)));
      EXPECT_TRUE(std::isnan(p.vel_m_s(2)));
      EXPECT_TRUE(std::isnan(p.yaw_rad));
    }
  }
}

TEST(Trajectory, HelixParamsAreValidated) {
  HelixParams<double> p;
  p.duration_s = -1;
  p.radius_m = std::numeric_limits<double>::quiet_NaN();
  try {
    const HelixTrajectory<double> h(p);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("helix.duration_s"), std::string::npos) << what;
    EXPECT_NE(what.find("helix.radius_m"), std::string::npos) << what;
  }
  HelixParams<double> q;  // a custom helix: 2 m radius, 20 s period
  q.radius_m = 2;
  q.omega_rad_s = 2 * kPi / 20;
  q.duration_s = 20;
  const HelixTrajectory<double> h(q);
  TrajectoryPoint<double> pt;
  h.evaluate(5.0, pt);
  EXPECT_MATRIX_NEAR(pt.pos_m, Eigen::Vector3d(-3, 2, 0.25), 1e-14);
}

// A user-defined trajectory works through the same interface.
class Hold final : public Trajectory<double> {
 public:
  void evaluate(const double& t_s, TrajectoryPoint<double>& out) const noexcept override {
    out = TrajectoryPoint<double>{};
    out.pos_m.z() = t_s < 1.0 ? 0.0 : 1.0;
  }
  int breakpoint_count() const noexcept override { return 1; }
  double breakpoint(int) const noexcept override { return 1.0; }
};

TEST(Trajectory, UserTrajectoriesUseTheSameInterface) {
  const Hold hold;
  const Trajectory<double>& tr = hold;
  EXPECT_EQ(sample(tr, 1.0)(2), 1.0);
  EXPECT_EQ(tr.breakpoint_count(), 1);
}

TYPED_TEST(TrajectoryTest, EvaluateDoesNotAllocate) {
  using S = TypeParam;
  const HelixTrajectory<S> helix;
  const WaypointTrajectory<S> wp;
  const Trajectory<S>& a = helix;
  const Trajectory<S>& b = wp;
  TrajectoryPoint<S> p;
  for (const double t : {0.0, 5.0, 4 * kPi, 20.0, 25.0, 30.0, 40.0, 79.0}) {
    EXPECT_NO_ALLOCATION(a.evaluate(S(t), p));
    EXPECT_TRUE(all_finite(p.pos_m));
    EXPECT_NO_ALLOCATION(b.evaluate(S(t), p));
    EXPECT_TRUE(all_finite(p.vel_m_s));
  }
  S bp = S(0);
  EXPECT_NO_ALLOCATION(bp = b.breakpoint(2));
  EXPECT_EQ(value_of(bp), 30.0);
}

// ---- Lissajous / figure-eight ----

LissajousParams<double> skewed_lissajous() {
  LissajousParams<double> p;
  p.center_m << 0.5, -1, 2;
  p.amplitude_m << 2, 1.5, 0.3;
  p.omega_rad_s << 0.7, 1.3, 0.4;
  p.phase_rad << 0.1, -0.6, 2.0;
  p.yaw_rad = 0.25;
  return p;
}

TYPED_TEST(TrajectoryTest, LissajousMatchesItsFormula) {
  using S = TypeParam;
  const LissajousParams<double> pd = skewed_lissajous();
  LissajousParams<S> ps;
  for (int i = 0; i < 3; ++i) {
    ps.center_m(i) = S(pd.center_m(i));
    ps.amplitude_m(i) = S(pd.amplitude_m(i));
    ps.omega_rad_s(i) = S(pd.omega_rad_s(i));
    ps.phase_rad(i) = S(pd.phase_rad(i));
  }
  ps.yaw_rad = S(pd.yaw_rad);
  const LissajousTrajectory<S> tr(ps);
  EXPECT_EQ(tr.breakpoint_count(), 0);
  for (const double t : {0.0, 1.7, 13.0, 42.5}) {
    TrajectoryPoint<S> p;
    tr.evaluate(S(t), p);
    for (int i = 0; i < 3; ++i) {
      const double arg = pd.omega_rad_s(i) * t + pd.phase_rad(i);
      EXPECT_NEAR(value_of(p.pos_m(i)), pd.center_m(i) + pd.amplitude_m(i) * std::sin(arg),
                  (tol<S>(1e-14, 1e-4)));
      EXPECT_NEAR(value_of(p.vel_m_s(i)), pd.amplitude_m(i) * pd.omega_rad_s(i) * std::cos(arg),
                  (tol<S>(1e-14, 1e-4)));
    }
    EXPECT_NEAR(value_of(p.yaw_rad), 0.25, (tol<S>(0.0, 1e-7)));
    EXPECT_EQ(value_of(p.yaw_rate_rad_s), 0.0);
  }
}

TEST(Trajectory, LissajousDerivativesMatchFiniteDifferencesAndAutoDiff) {
  const LissajousTrajectory<double> tr(skewed_lissajous());
  const LissajousTrajectory<double> eight(figure_eight(4.0, 2.0, 12.0));
  const double h = 1e-4;
  int checked = 0;
  for (const Trajectory<double>* t8 : {static_cast<const Trajectory<double>*>(&tr),
                                       static_cast<const Trajectory<double>*>(&eight)}) {
    for (double t = -3.0; t < 40; t += 0.173) {
      const Eigen::Matrix<double, 9, 1> p = sample(*t8, t), pp = sample(*t8, t + h),
                                        pm = sample(*t8, t - h);
      const Eigen::Matrix<double, 6, 1> fd = (pp.head<6>() - pm.head<6>()) / (2 * h);
      EXPECT_MATRIX_NEAR(fd, p.tail<6>(), 1e-7) << "t = " << t;
      ++checked;
    }
  }
  EXPECT_GT(checked, 400);
  using AD = test::AD;
  LissajousParams<AD> pa;
  const LissajousParams<double> pd = skewed_lissajous();
  for (int i = 0; i < 3; ++i) {
    pa.center_m(i) = AD(pd.center_m(i));
    pa.amplitude_m(i) = AD(pd.amplitude_m(i));
    pa.omega_rad_s(i) = AD(pd.omega_rad_s(i));
    pa.phase_rad(i) = AD(pd.phase_rad(i));
  }
  const LissajousTrajectory<AD> ta(pa);
  for (double t = 0.05; t < 30; t += 0.41) {
    TrajectoryPoint<AD> p;
    ta.evaluate(AD(t, Eigen::Vector2d(1, 0)), p);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(p.pos_m(k).derivatives()(0), p.vel_m_s(k).value(), 1e-13) << t << " " << k;
      EXPECT_NEAR(p.vel_m_s(k).derivatives()(0), p.acc_m_s2(k).value(), 1e-13) << t;
    }
  }
}

TEST(Trajectory, FigureEightShapeAndPeakLateralAcceleration) {
  // Shape: starts at the centre heading +x, crosses itself at the centre at T/2, returns at T.
  const double T = 10.0;
  const LissajousTrajectory<double> eight(figure_eight(4.0, 2.0, T, Eigen::Vector3d(1, 2, 1.5)));
  EXPECT_MATRIX_NEAR(sample(eight, 0).head<3>(), Eigen::Vector3d(1, 2, 1.5), 1e-15);
  EXPECT_MATRIX_NEAR(sample(eight, T / 2).head<3>(), Eigen::Vector3d(1, 2, 1.5), 1e-14);
  EXPECT_MATRIX_NEAR(sample(eight, T).head<6>(), sample(eight, 0).head<6>(), 1e-13);
  EXPECT_NEAR(sample(eight, T / 4)(0), 3.0, 1e-14);  // the far end of the long axis
  EXPECT_NEAR(sample(eight, T / 8)(1), 3.0, 1e-14);  // the top of a lobe (y = c_y + width / 2)
  EXPECT_LT(sample(eight, T / 2)(3), 0.0);           // through the crossing the other way
  // The closed form against a dense scan of |a_xy| over a lap, for several aspect ratios (both
  // branches of s*: a wide eight peaks inside a lobe, a long thin one at the ends).
  for (const auto& [len, wid] :
       {std::pair<double, double>{4, 2}, {4, 0.5}, {4, 0.1}, {1, 3}, {3, 0}}) {
    const LissajousTrajectory<double> tr(figure_eight(len, wid, T));
    double scan = 0;
    for (int k = 0; k <= 20000; ++k) {
      const Eigen::Matrix<double, 9, 1> v = sample(tr, T * k / 20000.0);
      scan = std::max(scan, std::hypot(v(6), v(7)));
    }
    const double closed = figure_eight_peak_lateral_acc_m_s2(len, wid, T);
    EXPECT_NEAR(closed, scan, 2e-6 * std::max(1.0, scan)) << len << " x " << wid;
    EXPECT_GE(closed, scan - 1e-12);  // the scan never exceeds the maximum
  }
  // The inverse: the period that gives 0.6 g peaks at 0.6 g.
  const double a06 = 0.6 * kGravity_m_s2;
  const double T06 = figure_eight_period_for_peak_acc_s(4.0, 2.0, a06);
  EXPECT_NEAR(figure_eight_peak_lateral_acc_m_s2(4.0, 2.0, T06), a06, 1e-12);
  EXPECT_GT(T06, 2.0);
  EXPECT_LT(T06, 6.0);
}

TEST(Trajectory, LissajousParamsAreValidated) {
  LissajousParams<double> p;
  p.amplitude_m(1) = -1;
  p.omega_rad_s(2) = std::numeric_limits<double>::infinity();
  p.yaw_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(p.check("traj").size(), 3u);
  try {
    const LissajousTrajectory<double> tr(p);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lissajous.amplitude_m[1] = -1: must be >= 0"), std::string::npos) << what;
    EXPECT_NE(what.find("lissajous.omega_rad_s[2]"), std::string::npos) << what;
    EXPECT_NE(what.find("lissajous.yaw_rad"), std::string::npos) << what;
  }
  EXPECT_TRUE(LissajousParams<double>{}.check().empty());
}

TEST(Trajectory, LissajousEvaluateDoesNotAllocateAndNanTimeGivesNan) {
  const LissajousTrajectory<double> tr(figure_eight(4.0, 2.0, 12.0));
  TrajectoryPoint<double> p;
  EXPECT_NO_ALLOCATION(tr.evaluate(3.3, p));
  EXPECT_TRUE(all_finite(p.acc_m_s2));
  tr.evaluate(std::numeric_limits<double>::quiet_NaN(), p);
  EXPECT_TRUE(std::isnan(p.pos_m(1)));
  EXPECT_TRUE(std::isnan(p.yaw_rad));
}

}  // namespace
}  // namespace smcmpc
