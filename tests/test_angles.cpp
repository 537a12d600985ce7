// Tests for include/smcmpc/angles.hpp: wrap_pi against an independent method (atan2 of sin and
// cos), the ends of (-pi, pi], many turns, non-finite input and AutoDiff derivatives.
#include "smcmpc/angles.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <type_traits>

#include "test_support.hpp"

namespace smcmpc {
namespace {

constexpr double kPi = EIGEN_PI;

template <typename S>
class AnglesTyped : public ::testing::Test {};
TYPED_TEST_SUITE(AnglesTyped, test::Scalars);

TYPED_TEST(AnglesTyped, InsideTheIntervalAndAtItsEnds) {
  using S = TypeParam;
  const double pi_s = value_of(S(EIGEN_PI));  // the type's own pi
  for (double a : {0.0, 0.5, -0.5, 3.0, -3.0, 3.1, -3.1}) {
    EXPECT_EQ(value_of(wrap_pi(S(a))), value_of(S(a))) << a;  // unchanged, bit for bit
  }
  EXPECT_EQ(value_of(wrap_pi(S(EIGEN_PI))), pi_s);      // pi stays
  EXPECT_EQ(value_of(wrap_pi<S>(-S(EIGEN_PI))), pi_s);  // -pi is the other end: it becomes pi
  const double tol = std::is_same<S, float>::value ? 2e-6 : 1e-14;
  EXPECT_NEAR(value_of(wrap_pi(S(3 * kPi))), kPi, 4 * tol);
  const double r = value_of(wrap_pi(S(-3 * kPi)));
  EXPECT_GT(r, -pi_s);
  EXPECT_LE(r, pi_s);
  EXPECT_NEAR(std::abs(r), kPi, 4 * tol);
  EXPECT_NEAR(value_of(wrap_pi(S(6.2))), 6.2 - 2 * kPi, tol * 8);
  EXPECT_NEAR(value_of(wrap_pi(S(-6.2))), 2 * kPi - 6.2, tol * 8);
}

// Against atan2(sin a, cos a) over many turns; the result always lies in (-pi, pi] of the type.
TYPED_TEST(AnglesTyped, MatchesAtan2OverManyTurns) {
  using S = TypeParam;
  const double pi_s = value_of(S(EIGEN_PI));
  const bool is_float = std::is_same<S, float>::value;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-100.0, 100.0);  // about 16 turns either way
  for (int i = 0; i < 20000; ++i) {
    const S a = S(u(rng));
    const double av = value_of(a);
    const double w = value_of(wrap_pi(a));
    EXPECT_GT(w, -pi_s) << av;
    EXPECT_LE(w, pi_s) << av;
    const double ref = std::atan2(std::sin(av), std::cos(av));
    // Near the seam atan2 may land on the other end; compare on the circle there.
    const double d = std::abs(w - ref), dd = std::min(d, std::abs(d - 2 * kPi));
    EXPECT_LT(dd, is_float ? 1e-5 : 1e-12) << av;
    // a - w is a whole number of turns.
    const double turns = (av - w) / (2 * kPi);
    EXPECT_NEAR(turns, std::round(turns), is_float ? 1e-5 : 1e-12) << av;
  }
}

TYPED_TEST(AnglesTyped, NonFiniteGivesNaN) {
  using S = TypeParam;
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(value_of(wrap_pi(S(inf)))));
  EXPECT_TRUE(std::isnan(value_of(wrap_pi(S(-inf)))));
  EXPECT_TRUE(std::isnan(value_of(wrap_pi(S(std::numeric_limits<double>::quiet_NaN())))));
}

// The shift is piecewise constant: derivatives pass through unchanged.
TEST(Angles, AutoDiffDerivativesPassThrough) {
  test::AD a(7.0, Eigen::Vector2d(1.5, -2.0));
  const test::AD w = wrap_pi(a);
  EXPECT_NEAR(w.value(), 7.0 - 2 * kPi, 1e-14);
  EXPECT_EQ(w.derivatives(), Eigen::Vector2d(1.5, -2.0));
}

}  // namespace
}  // namespace smcmpc
