// Tests for include/smcmpc/detail/ldl.hpp, the LDL' kernels of the box QP (Eq. (62)): the
// factor reproduces the leading block it was given (and leaves the rest alone), its solves agree
// with Eigen's LDLT (an independent, pivoted implementation), the interleaved pair is exactly two
// single factorisations, bad pivots are reported, for double, float and AutoDiff.
#include "smcmpc/detail/ldl.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "test_support.hpp"

namespace smcmpc {
namespace {

template <typename S, int m>
Eigen::Matrix<S, m, m> random_spd(std::mt19937& rng, double shift) {
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::Matrix<double, m, m> G;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) G(i, j) = N(rng);
  Eigen::Matrix<double, m, m> A = G * G.transpose();
  A.diagonal().array() += shift;
  return A.template cast<S>();
}

/// L D L' of the leading k x k block, rebuilt from the packed factor (unit L below, D = 1/dinv).
template <typename S, int m>
Eigen::Matrix<double, m, m> rebuild(const Eigen::Matrix<S, m, m>& F,
                                    const Eigen::Matrix<S, m, 1>& dinv, int k) {
  Eigen::Matrix<double, m, m> L = Eigen::Matrix<double, m, m>::Identity();
  Eigen::Matrix<double, m, 1> d = Eigen::Matrix<double, m, 1>::Zero();
  for (int j = 0; j < k; ++j) {
    d(j) = 1.0 / double(value_of(dinv(j)));
    for (int i = j + 1; i < k; ++i) L(i, j) = double(value_of(F(i, j)));
  }
  Eigen::Matrix<double, m, m> out = Eigen::Matrix<double, m, m>::Zero();
  out.topLeftCorner(k, k) =
      L.topLeftCorner(k, k) * d.head(k).asDiagonal() * L.topLeftCorner(k, k).transpose();
  return out;
}

template <typename T>
class LdlKernels : public ::testing::Test {};
template <typename S, int m>
struct Case {
  using Scalar = S;
  static constexpr int kM = m;
};
using Cases = ::testing::Types<Case<double, 1>, Case<double, 4>, Case<double, 10>, Case<float, 10>>;
TYPED_TEST_SUITE(LdlKernels, Cases);

TYPED_TEST(LdlKernels, FactorReproducesTheLeadingBlockAndLeavesTheRest) {
  using S = typename TypeParam::Scalar;
  constexpr int m = TypeParam::kM;
  const double tol = (std::is_same_v<S, float> ? 1e-5 : 1e-13);
  std::mt19937 rng(3 + m);
  for (int k = 1; k <= m; ++k) {
    const Eigen::Matrix<S, m, m> A = random_spd<S, m>(rng, 0.5);
    Eigen::Matrix<S, m, m> F = A;
    Eigen::Matrix<S, m, 1> dinv = Eigen::Matrix<S, m, 1>::Constant(S(-7));
    ASSERT_TRUE((detail::ldlt_lower<S, m>(F, dinv, k, S(0))));
    const Eigen::Matrix<double, m, m> R = rebuild<S, m>(F, dinv, k);
    const Eigen::Matrix<double, m, m> Ad = A.template cast<double>();
    EXPECT_LE((R - Ad).topLeftCorner(k, k).cwiseAbs().maxCoeff(), tol * Ad.cwiseAbs().maxCoeff())
        << "k = " << k;
    // Outside the leading block nothing is read or written.
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < m; ++i) {
        if (i >= k || j >= k) {
          EXPECT_EQ(F(i, j), A(i, j)) << i << "," << j;
        }
      }
      if (j >= k) {
        EXPECT_EQ(dinv(j), S(-7));
      }
    }
    // The upper triangle is never written either.
    for (int j = 1; j < k; ++j)
      for (int i = 0; i < j; ++i) EXPECT_EQ(F(i, j), A(i, j));
  }
}

TYPED_TEST(LdlKernels, SolveAgreesWithEigenLdlt) {
  using S = typename TypeParam::Scalar;
  constexpr int m = TypeParam::kM;
  const double tol = (std::is_same_v<S, float> ? 1e-4 : 1e-11);
  std::mt19937 rng(11 + m);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int k = 1; k <= m; ++k) {
    const Eigen::Matrix<S, m, m> A = random_spd<S, m>(rng, 0.1);
    Eigen::Matrix<S, m, m> F = A;
    Eigen::Matrix<S, m, 1> dinv, b;
    for (int i = 0; i < m; ++i) b(i) = S(N(rng));
    ASSERT_TRUE((detail::ldlt_lower<S, m>(F, dinv, k, S(0))));
    Eigen::Matrix<S, m, 1> z = b;
    detail::ldlt_solve<S, m>(F, dinv, k, z);
    const Eigen::MatrixXd Ak = A.template cast<double>().topLeftCorner(k, k);
    const Eigen::VectorXd ref = Ak.ldlt().solve(b.template cast<double>().head(k));
    EXPECT_LE((z.template cast<double>().head(k) - ref).cwiseAbs().maxCoeff(),
              tol * (1.0 + ref.cwiseAbs().maxCoeff()))
        << "k = " << k;
    for (int i = k; i < m; ++i) EXPECT_EQ(z(i), b(i));  // outside the block: untouched
  }
}

TYPED_TEST(LdlKernels, PairIsTwoSingleFactorisations) {
  using S = typename TypeParam::Scalar;
  constexpr int m = TypeParam::kM;
  std::mt19937 rng(5 + m);
  const Eigen::Matrix<S, m, m> A0 = random_spd<S, m>(rng, 0.3), A1 = random_spd<S, m>(rng, 2.0);
  Eigen::Matrix<S, m, m> F0 = A0, F1 = A1, G0 = A0, G1 = A1;
  Eigen::Matrix<S, m, 1> d0, d1, e0, e1;
  bool ok0 = false, ok1 = false;
  detail::ldlt_lower_pair<S, m>(F0, d0, S(0), ok0, F1, d1, S(0), ok1);
  ASSERT_TRUE(ok0);
  ASSERT_TRUE(ok1);
  ASSERT_TRUE((detail::ldlt_lower<S, m>(G0, e0, m, S(0))));
  ASSERT_TRUE((detail::ldlt_lower<S, m>(G1, e1, m, S(0))));
  EXPECT_EQ(F0, G0);  // the same operations in the same order: bit for bit
  EXPECT_EQ(F1, G1);
  EXPECT_EQ(d0, e0);
  EXPECT_EQ(d1, e1);
}

TYPED_TEST(LdlKernels, MatVecAddIsTheProduct) {
  using S = typename TypeParam::Scalar;
  constexpr int m = TypeParam::kM;
  std::mt19937 rng(9 + m);
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::Matrix<S, m, m> A;
  Eigen::Matrix<S, m, 1> x, b, y;
  for (int j = 0; j < m; ++j) {
    x(j) = S(N(rng));
    b(j) = S(N(rng));
    for (int i = 0; i < m; ++i) A(i, j) = S(N(rng));
  }
  detail::mat_vec_add<S, m>(A, x, b, y);
  const Eigen::Matrix<double, m, 1> ref =
      A.template cast<double>() * x.template cast<double>() + b.template cast<double>();
  EXPECT_LE((y.template cast<double>() - ref).cwiseAbs().maxCoeff(),
            (std::is_same_v<S, float> ? 1e-5 : 1e-14) * (1.0 + ref.cwiseAbs().maxCoeff()));
}

TEST(LdlKernels, BadPivotsAreReported) {
  using M = Eigen::Matrix<double, 4, 4>;
  using V = Eigen::Matrix<double, 4, 1>;
  std::mt19937 rng(1);
  const M A = random_spd<double, 4>(rng, 1.0);
  V d;
  M F = A;
  F(2, 2) = -F(2, 2) - 100.0;  // indefinite
  EXPECT_FALSE((detail::ldlt_lower<double, 4>(F, d, 4, 0.0)));
  F = A;
  EXPECT_TRUE((detail::ldlt_lower<double, 4>(F, d, 2, 0.0)));  // its leading 2x2 is fine
  F = M::Zero();
  EXPECT_FALSE((detail::ldlt_lower<double, 4>(F, d, 4, 0.0)));  // singular
  F = A;
  EXPECT_FALSE((detail::ldlt_lower<double, 4>(F, d, 4, 1e6)));  // pivots below the tolerance
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    F = A;
    F(3, 3) = bad;
    EXPECT_FALSE((detail::ldlt_lower<double, 4>(F, d, 4, 0.0))) << bad;
    // In the pair, only the bad one fails.
    M F0 = A, F1 = A;
    F1(1, 1) = bad;
    V d0, d1;
    bool ok0 = false, ok1 = true;
    detail::ldlt_lower_pair<double, 4>(F0, d0, 0.0, ok0, F1, d1, 0.0, ok1);
    EXPECT_TRUE(ok0);
    EXPECT_FALSE(ok1) << bad;
  }
  M F0 = A, F1 = A;
  F0(0, 0) = -1.0;
  V d0, d1;
  bool ok0 = true, ok1 = false;
  detail::ldlt_lower_pair<double, 4>(F0, d0, 0.0, ok0, F1, d1, 0.0, ok1);
  EXPECT_FALSE(ok0);
  EXPECT_TRUE(ok1);
}

TEST(LdlKernels, AllFiniteFast) {
  Eigen::Matrix<double, 3, 3> A = Eigen::Matrix<double, 3, 3>::Ones();
  EXPECT_TRUE(detail::all_finite_fast(A));
  A(1, 2) = std::nan("");
  EXPECT_FALSE(detail::all_finite_fast(A));
  A(1, 2) = -std::numeric_limits<double>::infinity();
  EXPECT_FALSE(detail::all_finite_fast(A));
  Eigen::Matrix<test::AD, 2, 1> v;
  v(0) = test::AD(1.0);
  v(1) = test::AD(2.0);
  EXPECT_TRUE(detail::all_finite_fast(v));
  v(1) = test::AD(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(detail::all_finite_fast(v));
}

TEST(LdlKernels, AutoDiffValuesMatchDouble) {
  using AD = test::AD;
  std::mt19937 rng(2);
  const Eigen::Matrix<double, 5, 5> A = random_spd<double, 5>(rng, 1.0);
  Eigen::Matrix<double, 5, 5> F = A;
  Eigen::Matrix<AD, 5, 5> Fa = A.cast<AD>();
  Eigen::Matrix<double, 5, 1> d, b = Eigen::Matrix<double, 5, 1>::LinSpaced(-1.0, 2.0);
  Eigen::Matrix<AD, 5, 1> da, ba = b.cast<AD>();
  ASSERT_TRUE((detail::ldlt_lower<double, 5>(F, d, 5, 0.0)));
  ASSERT_TRUE((detail::ldlt_lower<AD, 5>(Fa, da, 5, AD(0.0))));
  detail::ldlt_solve<double, 5>(F, d, 5, b);
  detail::ldlt_solve<AD, 5>(Fa, da, 5, ba);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(ba(i).value(), b(i));
}

TEST(LdlKernels, NoAllocation) {
  std::mt19937 rng(4);
  Eigen::Matrix<double, 10, 10> F = random_spd<double, 10>(rng, 1.0), G = F;
  Eigen::Matrix<double, 10, 1> d, e, b = Eigen::Matrix<double, 10, 1>::Ones(), y;
  bool ok = false, ok1 = false;
  EXPECT_NO_ALLOCATION((ok = detail::ldlt_lower<double, 10>(F, d, 10, 0.0)));
  EXPECT_TRUE(ok);
  EXPECT_NO_ALLOCATION((detail::ldlt_solve<double, 10>(F, d, 10, b)));
  EXPECT_NO_ALLOCATION((detail::mat_vec_add<double, 10>(F, b, b, y)));
  F = G;
  EXPECT_NO_ALLOCATION((detail::ldlt_lower_pair<double, 10>(F, d, 0.0, ok, G, e, 0.0, ok1)));
  EXPECT_TRUE(ok && ok1);
}

}  // namespace
}  // namespace smcmpc
