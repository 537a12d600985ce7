// Tests for include/smcmpc/disturbance.hpp: the paper's profile (Eqs. (65)-(66)) with its step at
// exactly 20 s, the constant and zero profiles, the conversion to accelerations (ERRATA E12) and
// its effect on the plant, user profiles, and no allocation.
#include "smcmpc/disturbance.hpp"

#include <cmath>
#include <limits>

#include "alloc_counter.hpp"
#include "smcmpc/dynamics.hpp"
#include "test_support.hpp"

// Every member compiles for every scalar.
template class smcmpc::PaperDisturbance<float>;
template class smcmpc::PaperDisturbance<double>;
template class smcmpc::PaperDisturbance<smcmpc::test::AD>;
template class smcmpc::ConstantDisturbance<float>;
template class smcmpc::ConstantDisturbance<double>;
template class smcmpc::ConstantDisturbance<smcmpc::test::AD>;
template class smcmpc::NoDisturbance<float>;
template class smcmpc::NoDisturbance<double>;
template class smcmpc::NoDisturbance<smcmpc::test::AD>;
template smcmpc::DisturbanceAccel<float> smcmpc::disturbance_accel(
    const smcmpc::QuadParams<float>&, const smcmpc::Vec3<float>&,
    const smcmpc::Vec3<float>&) noexcept;
template smcmpc::DisturbanceAccel<double> smcmpc::disturbance_accel(
    const smcmpc::QuadParams<double>&, const smcmpc::Vec3<double>&,
    const smcmpc::Vec3<double>&) noexcept;
template smcmpc::DisturbanceAccel<smcmpc::test::AD> smcmpc::disturbance_accel(
    const smcmpc::QuadParams<smcmpc::test::AD>&, const smcmpc::Vec3<smcmpc::test::AD>&,
    const smcmpc::Vec3<smcmpc::test::AD>&) noexcept;

namespace smcmpc {
namespace {

template <typename S>
double tol(double dbl, double flt) {
  return ScalarTraits<S>::epsilon() > 1e-10 ? flt : dbl;
}

// Eqs. (65)-(66) written out in double, t >= 20.
void paper_eq(double t, Eigen::Vector3d& f, Eigen::Vector3d& tau) {
  const double e = std::exp(-0.5 * (t - 20));
  f << 0.1 * e, 0.1 * e, -0.1 * e;
  tau << 0.01 * e * std::sin(t - 20), 0.01 * e * std::sin(2 * t - 40),
      -0.015 * e * std::cos(t - 20);
}

template <typename S>
class DisturbanceTest : public ::testing::Test {};
TYPED_TEST_SUITE(DisturbanceTest, test::Scalars);

TYPED_TEST(DisturbanceTest, PaperProfileIsZeroBefore20sAndEqs65To66From20s) {
  using S = TypeParam;
  const PaperDisturbance<S> dist;
  Vec3<S> f, tau;
  // The last instant before 20 s in the scalar's own precision.
  const double below = ScalarTraits<S>::epsilon() > 1e-10 ? double(std::nextafter(20.0f, 0.0f))
                                                          : std::nextafter(20.0, 0.0);
  for (const double t : {0.0, 10.0, 19.99, below}) {
    dist.evaluate(S(t), f, tau);
    EXPECT_MATRIX_NEAR(test::values(f), Eigen::Vector3d::Zero(), 0.0) << "t = " << t;
    EXPECT_MATRIX_NEAR(test::values(tau), Eigen::Vector3d::Zero(), 0.0) << "t = " << t;
  }
  // The Heaviside step is 1 at t = 20 s exactly (ERRATA E12).
  dist.evaluate(S(20), f, tau);
  EXPECT_MATRIX_NEAR(test::values(f), Eigen::Vector3d(0.1, 0.1, -0.1), (tol<S>(1e-16, 1e-8)));
  EXPECT_MATRIX_NEAR(test::values(tau), Eigen::Vector3d(0, 0, -0.015), (tol<S>(1e-16, 1e-8)));
  for (const double t : {20.5, 21.0, 23.7, 30.0, 59.0, 80.0}) {
    Eigen::Vector3d fe, te;
    paper_eq(t, fe, te);
    dist.evaluate(S(t), f, tau);
    EXPECT_MATRIX_NEAR(test::values(f), fe, (tol<S>(1e-16, 1e-7))) << "t = " << t;
    EXPECT_MATRIX_NEAR(test::values(tau), te, (tol<S>(1e-16, 1e-7))) << "t = " << t;
  }
  ASSERT_EQ(dist.discontinuity_count(), 1);
  EXPECT_EQ(value_of(dist.discontinuity(0)), 20.0);
  EXPECT_EQ(value_of(dist.discontinuity(1)), 0.0);
}

TYPED_TEST(DisturbanceTest, AccelerationsAreForceOverMassAndTorqueOverInertia) {  // ERRATA E12
  using S = TypeParam;
  const QuadParams<S> q = QuadParams<S>::paper();
  Vec3<S> f, tau;
  f << S(0.1), S(-0.2), S(0.3);
  tau << S(0.01), S(-0.02), S(0.015);
  const DisturbanceAccel<S> d = disturbance_accel(q, f, tau);
  Vec6<double> e;
  e << 0.1 / 0.74, -0.2 / 0.74, 0.3 / 0.74, 0.01 / 0.004, -0.02 / 0.004, 0.015 / 0.0084;
  EXPECT_MATRIX_NEAR(test::values(d), e, (tol<S>(1e-14, 1e-5)));
  // The profile overload is evaluate() then the conversion.
  const PaperDisturbance<S> dist;
  dist.evaluate(S(22), f, tau);
  EXPECT_MATRIX_NEAR(test::values(disturbance_accel(dist, q, S(22))),
                     test::values(disturbance_accel(q, f, tau)), 0.0);
}

TYPED_TEST(DisturbanceTest, DisturbanceMovesTheHoveringPlant) {
  using S = TypeParam;
  using std::sqrt;
  const QuadParams<S> q = QuadParams<S>::paper();
  const QuadDynamics<S> dyn(q);
  const Vec4<S> hover = Vec4<S>::Constant(sqrt(q.mass_kg * q.g_m_s2 / (S(4) * q.b_Ns2)));
  const PaperDisturbance<S> dist;
  const State<S> ds = dyn.derivative(State<S>::Zero(), hover, disturbance_accel(dist, q, S(20)));
  using namespace state_index;
  EXPECT_NEAR(value_of(ds(kXd)), 0.1 / 0.74, tol<S>(1e-12, 1e-5));
  EXPECT_NEAR(value_of(ds(kYd)), 0.1 / 0.74, tol<S>(1e-12, 1e-5));
  EXPECT_NEAR(value_of(ds(kZd)), -0.1 / 0.74, tol<S>(1e-12, 1e-5));
  EXPECT_NEAR(value_of(ds(kPhid)), 0.0, tol<S>(1e-12, 1e-5));    // sin(0) = 0
  EXPECT_NEAR(value_of(ds(kThetad)), 0.0, tol<S>(1e-12, 1e-5));  // sin(0) = 0
  EXPECT_NEAR(value_of(ds(kPsid)), -0.015 / 0.0084, tol<S>(1e-12, 1e-5));
}

TYPED_TEST(DisturbanceTest, ConstantAndNoDisturbance) {
  using S = TypeParam;
  Vec3<S> f0, t0;
  f0 << S(0.2), S(0), S(-0.05);
  t0 << S(0), S(0.001), S(0);
  const ConstantDisturbance<S> c(f0, t0, S(5));
  Vec3<S> f, tau;
  c.evaluate(S(4.999), f, tau);
  EXPECT_MATRIX_NEAR(test::values(f), Eigen::Vector3d::Zero(), 0.0);
  EXPECT_MATRIX_NEAR(test::values(tau), Eigen::Vector3d::Zero(), 0.0);
  c.evaluate(S(5), f, tau);  // on from the onset, inclusive
  EXPECT_MATRIX_NEAR(test::values(f), test::values(f0), 0.0);
  EXPECT_MATRIX_NEAR(test::values(tau), test::values(t0), 0.0);
  c.evaluate(S(1e6), f, tau);
  EXPECT_MATRIX_NEAR(test::values(f), test::values(f0), 0.0);
  ASSERT_EQ(c.discontinuity_count(), 1);
  EXPECT_EQ(value_of(c.discontinuity(0)), 5.0);

  const NoDisturbance<S> none;
  f.setConstant(S(1));
  tau.setConstant(S(1));
  none.evaluate(S(20), f, tau);
  EXPECT_MATRIX_NEAR(test::values(f), Eigen::Vector3d::Zero(), 0.0);
  EXPECT_MATRIX_NEAR(test::values(tau), Eigen::Vector3d::Zero(), 0.0);
  EXPECT_EQ(none.discontinuity_count(), 0);
}

TYPED_TEST(DisturbanceTest, NonFiniteTimeGivesZero) {
  using S = TypeParam;
  const PaperDisturbance<S> paper;
  const ConstantDisturbance<S> c(Vec3<S>::Constant(S(1)), Vec3<S>::Constant(S(1)));
  const DisturbanceProfile<S>* profiles[] = {&paper, &c};
  for (const DisturbanceProfile<S>* p : profiles) {
    for (const double t :
         {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity()}) {
      Vec3<S> f, tau;
      p->evaluate(S(t), f, tau);
      EXPECT_MATRIX_NEAR(test::values(f), Eigen::Vector3d::Zero(), 0.0);
      EXPECT_MATRIX_NEAR(test::values(tau), Eigen::Vector3d::Zero(), 0.0);
    }
  }
}

TYPED_TEST(DisturbanceTest, EvaluateDoesNotAllocate) {
  using S = TypeParam;
  const QuadParams<S> q = QuadParams<S>::paper();
  const PaperDisturbance<S> paper;
  const ConstantDisturbance<S> c(Vec3<S>::Constant(S(1)), Vec3<S>::Constant(S(1)));
  const NoDisturbance<S> none;
  const DisturbanceProfile<S>* profiles[] = {&paper, &c, &none};
  Vec3<S> f, tau;
  DisturbanceAccel<S> d;
  for (const DisturbanceProfile<S>* p : profiles) {
    for (const double t : {0.0, 20.0, 25.0}) {
      EXPECT_NO_ALLOCATION(p->evaluate(S(t), f, tau));
      EXPECT_NO_ALLOCATION(d = disturbance_accel(q, f, tau));
      EXPECT_NO_ALLOCATION(d = disturbance_accel(*p, q, S(t)));
      EXPECT_TRUE(all_finite(d));
    }
  }
}

TEST(Disturbance, AutoDiffTimeDerivativeOfTheForceIsMinusHalfTheForce) {
  using AD = test::AD;
  const PaperDisturbance<AD> dist;
  Vec3<AD> f, tau;
  dist.evaluate(AD(23.0, Eigen::Vector2d(1, 0)), f, tau);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(f(i).derivatives()(0), -0.5 * f(i).value(), 1e-15);
  // d/dt [0.01 e^{-0.5 s} sin s] = 0.01 e^{-0.5 s} (cos s - 0.5 sin s), s = t - 20 = 3
  EXPECT_NEAR(tau(0).derivatives()(0),
              0.01 * std::exp(-1.5) * (std::cos(3.0) - 0.5 * std::sin(3.0)), 1e-15);
}

TEST(Disturbance, ShiftedOnsetAndValidation) {
  const PaperDisturbance<double> late(30.0);
  Eigen::Vector3d f, tau, fe, te;
  late.evaluate(33.0, f, tau);
  paper_eq(23.0, fe, te);  // the paper's profile 10 s later
  EXPECT_MATRIX_NEAR(f, fe, 1e-16);
  EXPECT_MATRIX_NEAR(tau, te, 1e-16);
  EXPECT_EQ(late.discontinuity(0), 30.0);
  EXPECT_THROW((void)PaperDisturbance<double>(std::numeric_limits<double>::quiet_NaN()),
               ConfigError);
  try {
    const ConstantDisturbance<double> bad(
        Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0), Eigen::Vector3d::Zero());
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("disturbance.force_N(1)"), std::string::npos) << e.what();
  }
}

// A user-defined gust through the same interface.
class Gust final : public DisturbanceProfile<double> {
 public:
  void evaluate(const double& t_s, Eigen::Vector3d& force_N,
                Eigen::Vector3d& torque_Nm) const noexcept override {
    force_N << (t_s >= 1.0 && t_s < 2.0 ? 0.5 : 0.0), 0, 0;
    torque_Nm.setZero();
  }
  int discontinuity_count() const noexcept override { return 2; }
  double discontinuity(int i) const noexcept override { return i == 0 ? 1.0 : 2.0; }
};

TEST(Disturbance, UserProfilesUseTheSameInterface) {
  const Gust gust;
  const QuadParams<double> q = QuadParams<double>::paper();
  EXPECT_NEAR(disturbance_accel(gust, q, 1.5)(0), 0.5 / 0.74, 1e-15);
  EXPECT_EQ(disturbance_accel(gust, q, 2.5)(0), 0.0);
  EXPECT_EQ(gust.discontinuity_count(), 2);
}

}  // namespace
}  // namespace smcmpc
