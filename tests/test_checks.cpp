// Tests for include/smcmpc/detail/checks.hpp: the field checks every check() uses, the number
// format of their messages, and the LDL' definiteness test against an independent method (the
// eigenvalues of the same matrix).
#include "smcmpc/detail/checks.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "test_support.hpp"

namespace smcmpc {
namespace {

template <typename S>
class ChecksTyped : public ::testing::Test {};
TYPED_TEST_SUITE(ChecksTyped, test::Scalars);

TYPED_TEST(ChecksTyped, ScalarChecksNameTheFieldAndTheValue) {
  using S = TypeParam;
  const double inf = std::numeric_limits<double>::infinity();
  ConfigIssues out;
  EXPECT_TRUE(detail::check_finite(out, "a", S(1)));
  EXPECT_FALSE(detail::check_finite(out, "b", S(inf)));
  detail::check_positive(out, "c", S(0));
  detail::check_positive(out, "d", S(2));
  detail::check_nonnegative(out, "e", S(-0.5));
  detail::check_nonnegative(out, "f", S(0));
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].message(), "b = inf: must be finite");
  EXPECT_EQ(out[1].message(), "c = 0: must be > 0");
  EXPECT_EQ(out[2].message(), "e = -0.5: must be >= 0");
}

TEST(Checks, FmtPrintsLikeAnOstream) {
  EXPECT_EQ(detail::fmt(1308.99), "1309");
  EXPECT_EQ(detail::fmt(-1.6202), "-1.62");
  EXPECT_EQ(detail::fmt(0.001, 10), "0.001");
  EXPECT_EQ(detail::fmt(1e-7), "1e-07");
  EXPECT_EQ(detail::fmt(410.01, 6), "410.01");
}

/// Random symmetric n x n matrix V diag(ev) V' with V orthogonal.
template <int n>
Eigen::Matrix<double, n, n> with_eigenvalues(const Eigen::Matrix<double, n, 1>& ev,
                                             std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix<double, n, n> a;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) a(i, j) = g(rng);
  }
  const Eigen::HouseholderQR<Eigen::Matrix<double, n, n>> qr(a);
  const Eigen::Matrix<double, n, n> V = qr.householderQ();
  Eigen::Matrix<double, n, n> m = V * ev.asDiagonal() * V.transpose();
  return (m + m.transpose()) / 2;  // exactly symmetric
}

/// check_symmetric_definite's verdict against the smallest eigenvalue, for definite,
/// semi-definite (rank-deficient) and indefinite matrices with a scale from 1e-3 to 1e3.
template <int n>
void verdicts_match_eigenvalues(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int counts[3] = {0, 0, 0};
  for (int trial = 0; trial < 3000; ++trial) {
    const int kind = trial % 3;  // 0: PD, 1: PSD with zero eigenvalues, 2: indefinite
    const double scale = std::pow(10.0, 6 * u(rng) - 3);
    Eigen::Matrix<double, n, 1> ev;
    for (int i = 0; i < n; ++i) ev(i) = scale * (0.01 + u(rng));
    if (kind == 1) {
      for (int i = 0; i < 1 + trial % (n - 1); ++i) ev(i) = 0.0;
    }
    if (kind == 2) ev(trial % n) = -scale * (1e-4 + u(rng));
    const Eigen::Matrix<double, n, n> m = with_eigenvalues<n>(ev, rng);
    const double lmin =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, n, n>>(m).eigenvalues().minCoeff();
    const double big = std::max(1.0, m.cwiseAbs().maxCoeff());
    ConfigIssues pd, psd;
    detail::check_symmetric_definite(pd, "M", m, /*strict=*/true);
    detail::check_symmetric_definite(psd, "M", m, /*strict=*/false);
    if (kind == 0) {
      EXPECT_TRUE(pd.empty()) << m << "\nlmin " << lmin;
      EXPECT_TRUE(psd.empty()) << m;
    } else if (kind == 1) {
      EXPECT_LT(std::abs(lmin), 1e-13 * big);  // what the eigenvalues say
      EXPECT_TRUE(psd.empty()) << m << "\nlmin " << lmin << (psd.empty() ? "" : psd[0].message());
    } else {
      EXPECT_LT(lmin, -1e-5 * scale);
      ASSERT_EQ(pd.size(), 1u) << m;
      ASSERT_EQ(psd.size(), 1u) << m;
      EXPECT_EQ(psd[0].field, "M");
      EXPECT_LT(psd[0].value, 0.0) << psd[0].message();  // the witness pivot or minor
      EXPECT_NE(psd[0].reason.find("semi-definite"), std::string::npos);
    }
    ++counts[kind];
  }
  EXPECT_EQ(counts[0] + counts[1] + counts[2], 3000);
}

TEST(ChecksDefinite, VerdictsMatchEigenvalues2x2) { verdicts_match_eigenvalues<2>(1); }
TEST(ChecksDefinite, VerdictsMatchEigenvalues3x3) { verdicts_match_eigenvalues<3>(2); }
TEST(ChecksDefinite, VerdictsMatchEigenvalues4x4) { verdicts_match_eigenvalues<4>(3); }

// Hand-made cases the random ones rarely hit: a zero diagonal with a non-zero off-diagonal
// (indefinite although every pivot found first is >= 0), a zero matrix (PSD, not PD), a
// diagonal with one negative entry, a singular PD-looking matrix.
TEST(ChecksDefinite, EdgeCases) {
  auto verdict = [](const Eigen::Matrix4d& m, bool strict) {
    ConfigIssues out;
    detail::check_symmetric_definite(out, "Q", m, strict);
    return out.empty();
  };
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(2, 2) = 0;
  m(3, 3) = 0;
  m(2, 3) = m(3, 2) = 1e-3;  // [[0, e], [e, 0]] block: eigenvalues +-e
  EXPECT_FALSE(verdict(m, false));
  m(2, 3) = m(3, 2) = 0;
  EXPECT_TRUE(verdict(m, false));
  EXPECT_FALSE(verdict(m, true));
  EXPECT_TRUE(verdict(Eigen::Matrix4d::Zero(), false));
  EXPECT_FALSE(verdict(Eigen::Matrix4d::Zero(), true));
  Eigen::Matrix4d d = Eigen::Vector4d(3, 2, -1e-6, 1).asDiagonal();
  EXPECT_FALSE(verdict(d, false));
  Eigen::Matrix4d ones = Eigen::Matrix4d::Ones();  // rank 1, PSD
  EXPECT_TRUE(verdict(ones, false));
  EXPECT_FALSE(verdict(ones, true));
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity() * 100;
  t(0, 1) = t(1, 0) = 100;  // [[100, 100], [100, 100]]: singular
  EXPECT_TRUE(verdict(t, false));
  EXPECT_FALSE(verdict(t, true));
  t(0, 1) = t(1, 0) = 100.001;  // now indefinite
  EXPECT_FALSE(verdict(t, false));
}

// Symmetry and finiteness are reported per entry, for every scalar.
TYPED_TEST(ChecksTyped, SymmetryAndFinitenessNameTheEntry) {
  using S = TypeParam;
  Mat2<S> m = Mat2<S>::Identity();
  m(0, 1) = S(0.5);
  ConfigIssues out;
  detail::check_symmetric_definite(out, "R", m, true);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].field, "R(0,1)");
  EXPECT_NE(out[0].reason.find("symmetric"), std::string::npos);
  out.clear();
  m(0, 1) = S(std::numeric_limits<double>::quiet_NaN());
  detail::check_symmetric_definite(out, "R", m, true);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].field, "R(0,1)");
  out.clear();
  Mat4<S> q = Mat4<S>::Identity();
  q(3, 3) = S(-2);
  detail::check_symmetric_definite(out, "Q", q, false);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].value, -2.0);  // a diagonal matrix: the pivot is the eigenvalue
}

}  // namespace
}  // namespace smcmpc
