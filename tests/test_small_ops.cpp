// Tests for include/smcmpc/detail/small_ops.hpp, the loop kernels of the DARE (Eq. (60)): each
// product pattern against Eigen's product of the same matrices (an independent implementation),
// for square and non-square sizes; bit for bit against Eigen's coefficient-based product in
// double (the order of the sums is the one it uses); the norms and reductions against Eigen's;
// NaN and infinity seen; no allocation; for float, double and AutoDiff.
#include "smcmpc/detail/small_ops.hpp"

#include <cmath>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "test_support.hpp"

namespace smcmpc {
namespace {

template <typename S, int r, int c>
Eigen::Matrix<S, r, c> random_matrix(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  Eigen::Matrix<S, r, c> M;
  for (int j = 0; j < c; ++j)
    for (int i = 0; i < r; ++i) M(i, j) = S(U(rng));  // drawn in order, one per statement
  return M;
}

template <typename S>
class SmallOps : public ::testing::Test {};
TYPED_TEST_SUITE(SmallOps, test::Scalars);

TYPED_TEST(SmallOps, ProductsAgreeWithEigen) {
  using S = TypeParam;
  const double tol = std::is_same_v<S, float> ? 2e-5 : 1e-13;
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const auto A = random_matrix<S, 4, 3>(rng);
    const auto B = random_matrix<S, 3, 2>(rng);
    const auto At = random_matrix<S, 3, 4>(rng);  // read transposed: 4 x 3
    const auto Bt = random_matrix<S, 2, 3>(rng);  // read transposed: 3 x 2
    Eigen::Matrix<S, 4, 2> C;
    detail::mul(A, B, C);
    EXPECT_MATRIX_NEAR(C, (A * B).eval(), tol);
    detail::mul_tn(At, B, C);
    EXPECT_MATRIX_NEAR(C, (At.transpose() * B).eval(), tol);
    detail::mul_nt(A, Bt, C);
    EXPECT_MATRIX_NEAR(C, (A * Bt.transpose()).eval(), tol);
    const Eigen::Matrix<S, 4, 2> C0 = random_matrix<S, 4, 2>(rng);
    C = C0;
    detail::mul_nt_add(A, Bt, C);
    EXPECT_MATRIX_NEAR(C, (C0 + A * Bt.transpose()).eval(), tol);
    // both transposed, through the raw kernel
    Eigen::Matrix<S, 4, 2> D;
    detail::mul_raw<true, true, false, S, 4, 2, 3>(At.data(), Bt.data(), D.data());
    EXPECT_MATRIX_NEAR(D, (At.transpose() * Bt.transpose()).eval(), tol);
  }
}

TEST(SmallOpsAutoDiff, DerivativesFollowTheProduct) {
  using S = test::AD;
  {
    // d(A B)/dt = A' B + A B' for A = A0 + t A1: the AutoDiff derivative of each entry.
    std::mt19937 rng(5);
    const auto A0 = random_matrix<double, 3, 3>(rng), A1 = random_matrix<double, 3, 3>(rng);
    const auto B = random_matrix<double, 3, 3>(rng);
    Eigen::Matrix<S, 3, 3> A, Bs, C;
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) {
        A(i, j) = S(A0(i, j), Eigen::Vector2d(A1(i, j), 0.0));
        Bs(i, j) = S(B(i, j), Eigen::Vector2d::Zero());
      }
    }
    detail::mul(A, Bs, C);
    const Eigen::Matrix3d dC = A1 * B;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(C(i, j).derivatives()(0), dC(i, j), 1e-13);
  }
}

TEST(SmallOpsDouble, SquareProductIsEigensCoefficientBasedProductBitForBit) {
  // The DARE's 4 x 4 products were Eigen's lazy products: the loops keep their sums' order, so a
  // change of kernel does not move the paper's tables (docs/build_cost.md).
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const auto A = random_matrix<double, 4, 4>(rng);
    const auto B = random_matrix<double, 4, 4>(rng);
    Eigen::Matrix4d C, E;
    detail::mul(A, B, C);
    E.noalias() = A.lazyProduct(B);
    for (int k = 0; k < 16; ++k) ASSERT_EQ(C.data()[k], E.data()[k]) << "trial " << trial;
  }
}

TYPED_TEST(SmallOps, NormsAndReductionsAgreeWithEigen) {
  using S = TypeParam;
  const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-13;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const auto M = random_matrix<S, 4, 4>(rng);
    const Eigen::Matrix4d Md = test::values(M);
    EXPECT_NEAR(detail::frobenius(M), Md.norm(), tol);
    EXPECT_EQ(detail::max_abs(M), Md.cwiseAbs().maxCoeff());
    EXPECT_EQ(detail::max_asymmetry(M), (Md - Md.transpose()).cwiseAbs().maxCoeff());
    EXPECT_NEAR(detail::inf_norm(Md), Md.cwiseAbs().rowwise().sum().maxCoeff(), 1e-13);
    EXPECT_MATRIX_NEAR(detail::values(M), Md, 0.0);
    Eigen::Matrix<S, 4, 4> Sym = M;
    detail::symmetrize(Sym);
    EXPECT_MATRIX_NEAR(Sym, (0.5 * (Md + Md.transpose())).eval(), tol);
    EXPECT_EQ(detail::max_asymmetry(Sym), 0.0);
    Eigen::Matrix<S, 4, 4> Sw = M;
    detail::swap_rows(Sw, 0, 3);
    EXPECT_MATRIX_NEAR(Sw.row(0), M.row(3), 0.0);
    EXPECT_MATRIX_NEAR(Sw.row(3), M.row(0), 0.0);
    EXPECT_MATRIX_NEAR(Sw.middleRows(1, 2), M.middleRows(1, 2), 0.0);
  }
}

TYPED_TEST(SmallOps, NonFiniteEntriesAreSeen) {
  using S = TypeParam;
  Eigen::Matrix<S, 3, 2> M;
  M.setOnes();
  EXPECT_TRUE(detail::finite_entries(M));
  M(2, 1) = S(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(detail::finite_entries(M));
  M(2, 1) = S(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(detail::finite_entries(M));
  // a NaN makes the asymmetry and the infinity norm NaN, so "<= tolerance" fails
  Eigen::Matrix<S, 2, 2> Q;
  Q << S(1), S(std::numeric_limits<double>::quiet_NaN()), S(0), S(1);  // NaN first, then finite
  EXPECT_TRUE(std::isnan(detail::max_asymmetry(Q)));
  Eigen::Matrix2d Qd = test::values(Q);
  EXPECT_TRUE(std::isnan(detail::inf_norm(Qd)));
  // the NaN is not forgotten when a larger finite entry comes after it
  Eigen::Matrix<double, 3, 3> R3 = Eigen::Matrix3d::Zero();
  R3(0, 1) = std::numeric_limits<double>::quiet_NaN();
  R3(2, 0) = 5.0;
  EXPECT_TRUE(std::isnan(detail::max_asymmetry(R3)));
  EXPECT_TRUE(std::isnan(detail::inf_norm(R3)));
}

TEST(SmallOpsDouble, NoAllocation) {
  std::mt19937 rng(1);
  const auto A = random_matrix<double, 4, 4>(rng);
  const auto B = random_matrix<double, 4, 2>(rng);
  Eigen::Matrix<double, 4, 2> C;
  Eigen::Matrix4d G;
  double n = 0.0;
  EXPECT_NO_ALLOCATION({
    detail::mul(A, B, C);
    detail::mul_nt(B, B, G);
    detail::symmetrize(G);
    n = detail::frobenius(G) + detail::inf_norm(G);
  });
  EXPECT_GT(n, 0.0);
}

}  // namespace
}  // namespace smcmpc
