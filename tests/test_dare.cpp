// Tests for include/smcmpc/dare.hpp: Eq. (60) with the sign of ERRATA E2. Published examples with
// exact solutions (Benner, Laub, Mehrmann, "A collection of benchmark examples for the numerical
// solution of algebraic Riccati equations II: discrete-time case", SPC 95_23, 1995: the DAREX
// examples 1, 5, 12, 13, 15, and 6, 7, 9 without a closed form), the paper's 4x4 system against
// every P in the data file, random stabilisable systems, the failure statuses, the residual
// tolerance and the caps on every loop (DareSettings), and no allocation.
#include "smcmpc/dare.hpp"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "test_support.hpp"

namespace smcmpc {
namespace {

#ifdef NDEBUG
constexpr int kRandomCases = 200;
#else
constexpr int kRandomCases = 40;
#endif

template <typename S>
Mat4<S> paper_A(S dt) {  // Eq. (44)
  Mat4<S> A = Mat4<S>::Identity();
  A(0, 1) = dt;
  A(2, 3) = dt;
  return A;
}
template <typename S>
Eigen::Matrix<S, 4, 2> paper_B(S c) {  // Eq. (44), c = F_z dt / m
  Eigen::Matrix<S, 4, 2> B = Eigen::Matrix<S, 4, 2>::Zero();
  B(1, 0) = c;
  B(3, 1) = c;
  return B;
}

/// Independent residual of Eq. (60) (ERRATA E2) in long double, relative to ||P||_F.
template <int nx, int nu, typename S>
double residual(const Eigen::Matrix<S, nx, nx>& A, const Eigen::Matrix<S, nx, nu>& B,
                const Eigen::Matrix<S, nx, nx>& Q, const Eigen::Matrix<S, nu, nu>& R,
                const Eigen::Matrix<S, nx, nx>& P) {
  using L = long double;
  const Eigen::Matrix<L, nx, nx> a = A.template cast<L>(), q = Q.template cast<L>(),
                                 p = P.template cast<L>();
  const Eigen::Matrix<L, nx, nu> b = B.template cast<L>();
  const Eigen::Matrix<L, nu, nu> r = R.template cast<L>();
  const Eigen::Matrix<L, nu, nu> rb = r + b.transpose() * p * b;
  const Eigen::Matrix<L, nx, nx> res =
      a.transpose() * p * a - a.transpose() * p * b * rb.inverse() * b.transpose() * p * a + q - p;
  return double(res.norm() / p.norm());
}

// Dynamic size: one instantiation of the eigen solvers for every test (compile time).
double spectral_radius(const Eigen::MatrixXd& M) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

/// The properties every solution must have: residual, symmetry, P >= 0, A - BK stable.
template <int nx, int nu>
void expect_valid(const Eigen::Matrix<double, nx, nx>& A, const Eigen::Matrix<double, nx, nu>& B,
                  const Eigen::Matrix<double, nx, nx>& Q, const Eigen::Matrix<double, nu, nu>& R,
                  const DareResult<double, nx, nu>& r, double tol) {
  ASSERT_EQ(r.status, Status::kOk) << to_string(r.status);
  EXPECT_LE(r.relative_residual, tol);
  EXPECT_LE((residual<nx, nu>(A, B, Q, R, r.P)), tol);
  EXPECT_MATRIX_NEAR(r.P, r.P.transpose(), 1e-14 * r.P.norm());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Eigen::MatrixXd(r.P));
  EXPECT_GE(es.eigenvalues().minCoeff(), -1e-12 * r.P.norm());
  const Eigen::Matrix<double, nu, nu> Rb = R + B.transpose() * r.P * B;
  const Eigen::Matrix<double, nu, nx> K = Rb.ldlt().solve(B.transpose() * r.P * A);
  EXPECT_MATRIX_NEAR(r.K, K, 1e-9 * (1.0 + K.norm()));
  EXPECT_LT(spectral_radius(A - B * r.K), 1.0);
}

TEST(Dare, PaperSystemMachinePrecision) {
  const double dt = 0.01, m = 0.74, g0 = 9.81;
  const double c = (m * g0) * dt / m;  // F_z = m g (ERRATA E7)
  const Mat4<double> A = paper_A(dt), Q = 100.0 * Mat4<double>::Identity();
  const auto B = paper_B(c);
  const Mat2<double> R = Mat2<double>::Identity();
  const auto r = solve_dare<double, 4, 2>(A, B, Q, R);
  expect_valid<4, 2>(A, B, Q, R, r, 1e-14);
  EXPECT_LE(r.iterations, 30);
  // x and y decouple: P is block diagonal in (x, xdot) and (y, ydot).
  EXPECT_EQ(r.P(0, 2), 0.0);
  EXPECT_EQ(r.P(1, 3), 0.0);
}

TEST(Dare, EveryPInTheDataFile) {
  std::ifstream f(SMCMPC_QP_DATA_FILE, std::ios::binary);
  ASSERT_TRUE(f) << "cannot open the data file " << SMCMPC_QP_DATA_FILE
                 << " (it ships in tests/data/; set SMCMPC_DATA_DIR to another folder)";
  char hdr[192];
  f.read(hdr, sizeof hdr);
  ASSERT_EQ(std::memcmp(hdr, "MPCQP01", 7), 0);
  std::int64_t nprob = 0, rec = 0;
  std::memcpy(&nprob, hdr + 8, 8);
  std::memcpy(&rec, hdr + 8 + 5 * 8, 8);
  ASSERT_EQ(rec, 530);
  double dt = 0, qw = 0, rw = 0;
  std::memcpy(&dt, hdr + 64, 8);
  std::memcpy(&qw, hdr + 64 + 5 * 8, 8);
  std::memcpy(&rw, hdr + 64 + 6 * 8, 8);
  std::vector<double> r(530);
  double worst = 0, worst_res = 0;
  for (std::int64_t k = 0; k < nprob; ++k) {
    f.read(reinterpret_cast<char*>(r.data()), 530 * sizeof(double));
    ASSERT_TRUE(f);
    Mat4<double> P_file;
    for (int i = 0; i < 16; ++i) P_file(i / 4, i % 4) = r[52 + i];
    const auto s = solve_dare<double, 4, 2>(
        paper_A(dt), paper_B(r[2]), qw * Mat4<double>::Identity(), rw * Mat2<double>::Identity());
    ASSERT_EQ(s.status, Status::kOk) << "record " << k;
    worst = std::max(worst, (s.P - P_file).norm() / P_file.norm());
    worst_res = std::max(worst_res, value_of(s.relative_residual));
  }
  EXPECT_LE(worst, 1e-10);
  EXPECT_LE(worst_res, 1e-14);
}

// ---- DAREX examples with exact solutions (R > 0, S = 0) ----
TEST(DareDarex, Example1) {
  Mat2<double> A, Q;
  A << 4, 3, -4.5, -3.5;
  Q << 9, 6, 6, 4;
  const Eigen::Vector2d B(1, -1);
  const Eigen::Matrix<double, 1, 1> R = Eigen::Matrix<double, 1, 1>::Ones();
  const auto r = solve_dare<double, 2, 1>(A, B, Q, R);
  expect_valid<2, 1>(A, B, Q, R, r, 1e-13);
  EXPECT_MATRIX_NEAR(r.P, (1.0 + std::sqrt(5.0)) / 2.0 * Q, 1e-12 * Q.norm());
}

TEST(DareDarex, Example5) {
  Mat2<double> A, Q, X;
  A << 0, 1, 0, 0;
  Q << 1, 2, 2, 4;
  X << 1, 2, 2, 2 + std::sqrt(5.0);
  const Eigen::Vector2d B(0, 1);
  const Eigen::Matrix<double, 1, 1> R = Eigen::Matrix<double, 1, 1>::Ones();
  const auto r = solve_dare<double, 2, 1>(A, B, Q, R);
  expect_valid<2, 1>(A, B, Q, R, r, 1e-14);
  EXPECT_MATRIX_NEAR(r.P, X, 1e-13);
}

TEST(DareDarex, Example12IllConditioned) {
  for (double d : {1.0, 1e2, 1e4, 1e6}) {
    Mat2<double> A, X;
    A << 0, d, 0, 0;
    X << 1, 0, 0, 1 + d * d;
    const Eigen::Vector2d B(0, 1);
    const Eigen::Matrix<double, 1, 1> R = Eigen::Matrix<double, 1, 1>::Ones();
    const Mat2<double> Q = Mat2<double>::Identity();
    const auto r = solve_dare<double, 2, 1>(A, B, Q, R);
    ASSERT_EQ(r.status, Status::kOk) << "d = " << d;
    EXPECT_LE((r.P - X).norm() / X.norm(), 1e-12) << "d = " << d;
  }
}

TEST(DareDarex, Example13) {
  for (double d : {1.0, 1e3, 1e6}) {
    const Mat3<double> U = Mat3<double>::Identity() - (2.0 / 3.0) * Mat3<double>::Ones();
    const Mat3<double> A = U * Eigen::Vector3d(0, 1, 3).asDiagonal() * U;
    const Mat3<double> B = Mat3<double>::Identity();
    const Mat3<double> R = d * Mat3<double>::Identity(), Q = d * Mat3<double>::Identity();
    const Mat3<double> X =
        d * U *
        Eigen::Vector3d(1, (1 + std::sqrt(5.0)) / 2, (9 + std::sqrt(85.0)) / 2).asDiagonal() * U;
    const auto r = solve_dare<double, 3, 3>(A, B, Q, R);
    expect_valid<3, 3>(A, B, Q, R, r, 1e-13);
    EXPECT_LE((r.P - X).norm() / X.norm(), 1e-13) << "d = " << d;
  }
}

TEST(DareDarex, Example15Nilpotent) {
  constexpr int n = 6;
  Eigen::Matrix<double, n, n> A = Eigen::Matrix<double, n, n>::Zero();
  for (int i = 0; i + 1 < n; ++i) A(i, i + 1) = 1;
  Eigen::Matrix<double, n, 1> B = Eigen::Matrix<double, n, 1>::Zero();
  B(n - 1) = 1;
  const Eigen::Matrix<double, n, n> Q = Eigen::Matrix<double, n, n>::Identity();
  const Eigen::Matrix<double, 1, 1> R = Eigen::Matrix<double, 1, 1>::Ones();
  const auto r = solve_dare<double, n, 1>(A, B, Q, R);
  expect_valid<n, 1>(A, B, Q, R, r, 1e-14);
  Eigen::Matrix<double, n, 1> diag;
  for (int i = 0; i < n; ++i) diag(i) = i + 1;
  const Eigen::Matrix<double, n, n> X = diag.asDiagonal();
  EXPECT_MATRIX_NEAR(r.P, X, 1e-12);
}

TEST(DareDarex, Examples6And7And9ResidualOnly) {
  {
    Mat4<double> A = 0.998 * Mat4<double>::Identity();
    A(0, 1) = 0.067;
    A(1, 0) = -0.067;
    A(2, 3) = 0.153;
    A(3, 2) = -0.153;
    Eigen::Matrix<double, 4, 2> B;
    B << 0.0033, 0.02, 0.1, -0.0007, 0.04, 0.0073, -0.0028, 0.1;
    Mat4<double> Q;
    Q << 1.87, 0, 0, -0.244, 0, 0.744, 0.205, 0, 0, 0.205, 0.589, 0, -0.244, 0, 0, 1.048;
    const Mat2<double> R = Mat2<double>::Identity();
    expect_valid<4, 2>(A, B, Q, R, solve_dare<double, 4, 2>(A, B, Q, R), 1e-13);
  }
  {
    Mat4<double> A;
    A << 0.98475, -0.079903, 0.0009054, -0.0010765, 0.041588, 0.99899, -0.035855, 0.012684,
        -0.54662, 0.044916, -0.32991, 0.19318, 2.6624, -0.10045, -0.92455, -0.26325;
    Eigen::Matrix<double, 4, 2> B;
    B << 0.0037112, 0.0007361, -0.087051, 9.3411e-6, -1.19844, -4.1378e-4, -3.1927, 9.2535e-4;
    const Mat4<double> Q = 0.01 * Mat4<double>::Identity();
    const Mat2<double> R = Mat2<double>::Identity();
    expect_valid<4, 2>(A, B, Q, R, solve_dare<double, 4, 2>(A, B, Q, R), 1e-13);
  }
  {
    Eigen::Matrix<double, 5, 5> A;
    A << 95.407, 1.9643, 0.3597, 0.0673, 0.019, 40.849, 41.317, 16.084, 4.4679, 1.1971, 12.217,
        26.326, 36.149, 15.93, 12.383, 4.1118, 12.858, 27.209, 21.442, 40.976, 0.1305, 0.5808,
        1.875, 3.6162, 94.28;
    A *= 0.01;
    Eigen::Matrix<double, 2, 5> Bt;
    Bt << 0.0434, 2.6606, 3.753, 3.6076, 0.4617, -0.0122, -1.0453, -5.51, -6.6, -0.9148;
    const Eigen::Matrix<double, 5, 2> B = 0.01 * Bt.transpose();
    const Eigen::Matrix<double, 5, 5> Q = Eigen::Matrix<double, 5, 5>::Identity();
    const Mat2<double> R = Mat2<double>::Identity();
    expect_valid<5, 2>(A, B, Q, R, solve_dare<double, 5, 2>(A, B, Q, R), 1e-13);
  }
}

// ---- random stabilisable systems ----
TEST(Dare, RandomStabilisableSystems) {
  std::mt19937 rng(12345);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.5, 1.6);
  int checked = 0;
  for (int k = 0; k < kRandomCases; ++k) {
    Mat4<double> A;
    for (int i = 0; i < 16; ++i) A(i / 4, i % 4) = N(rng);
    A *= U(rng) / std::max(1e-3, spectral_radius(A));  // spectral radius 0.5 .. 1.6
    Eigen::Matrix<double, 4, 2> B;
    for (int i = 0; i < 8; ++i) B(i / 2, i % 2) = N(rng);
    Eigen::Matrix<double, 3, 4> C;
    for (int i = 0; i < 12; ++i) C(i / 4, i % 4) = N(rng);
    const Mat4<double> Q = C.transpose() * C;  // PSD, rank 3 (detectable generically)
    Mat2<double> Rf;
    for (int i = 0; i < 4; ++i) Rf(i / 2, i % 2) = N(rng);
    const Mat2<double> R = Rf * Rf.transpose() + 0.1 * Mat2<double>::Identity();
    const auto r = solve_dare<double, 4, 2>(A, B, Q, R);
    SCOPED_TRACE(::testing::Message() << "case " << k);
    expect_valid<4, 2>(A, B, Q, R, r, 1e-11);
    ++checked;
  }
  EXPECT_EQ(checked, kRandomCases);
}

// ---- failures ----
TEST(DareStatus, ZeroInputMatrixIsNotStabilizableAndFast) {
  const Mat4<double> A = paper_A(0.01), Q = 100.0 * Mat4<double>::Identity();
  const Eigen::Matrix<double, 4, 2> B = Eigen::Matrix<double, 4, 2>::Zero();  // zero thrust
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = solve_dare<double, 4, 2>(A, B, Q, Mat2<double>::Identity());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, Status::kNotStabilizable);
  EXPECT_LE(r.iterations, 1);
  EXPECT_LT(ms, 50.0);  // generous for sanitizers; it is microseconds in Release
  EXPECT_TRUE(all_finite(r.P));
}

TEST(DareStatus, UnreachableUnstableModeIsNotStabilizable) {
  Mat2<double> A;
  A << 1.2, 0, 0, 0.5;
  const Eigen::Vector2d B(0, 1);  // the unstable mode 1.2 is not reachable
  const auto r =
      solve_dare<double, 2, 1>(A, B, Mat2<double>::Identity(), Eigen::Matrix<double, 1, 1>::Ones());
  EXPECT_EQ(r.status, Status::kNotStabilizable);
  EXPECT_LE(r.iterations, DareSettings{}.max_iter);
  EXPECT_TRUE(all_finite(r.P));
}

TEST(DareStatus, StableAWithZeroBIsALyapunovEquation) {
  Mat2<double> A;
  A << 0.5, 0.2, 0, -0.3;
  const Eigen::Vector2d B = Eigen::Vector2d::Zero();
  const Mat2<double> Q = Mat2<double>::Identity();
  const Eigen::Matrix<double, 1, 1> R = Eigen::Matrix<double, 1, 1>::Ones();
  const auto r = solve_dare<double, 2, 1>(A, B, Q, R);
  ASSERT_EQ(r.status, Status::kOk);
  EXPECT_MATRIX_NEAR(A.transpose() * r.P * A + Q, r.P, 1e-14);
}

TEST(DareStatus, UnobservableUnstableModeIsNotDetectable) {
  // Q = 0: the stabilising solution exists for an unstable A, but (A, Q^1/2) is not detectable.
  Mat2<double> A;
  A << 1.5, 1, 0, 0.5;
  const Eigen::Vector2d B(0, 1);
  const auto r =
      solve_dare<double, 2, 1>(A, B, Mat2<double>::Zero(), Eigen::Matrix<double, 1, 1>::Ones());
  EXPECT_EQ(r.status, Status::kNotDetectable);
  EXPECT_TRUE(all_finite(r.P));
  // The paper's A with Q = 0: modes on the unit circle, not detectable either.
  const auto r2 = solve_dare<double, 4, 2>(paper_A(0.01), paper_B(0.0981), Mat4<double>::Zero(),
                                           Mat2<double>::Identity());
  EXPECT_EQ(r2.status, Status::kNotDetectable);
  EXPECT_TRUE(all_finite(r2.P));
}

TEST(DareStatus, BadArguments) {
  const Mat4<double> A = paper_A(0.01), Q = 100.0 * Mat4<double>::Identity();
  const auto B = paper_B(0.0981);
  const Mat2<double> R = Mat2<double>::Identity();
  Mat2<double> Rbad = R;
  Rbad(1, 1) = 0.0;
  EXPECT_EQ((solve_dare<double, 4, 2>(A, B, Q, Rbad).status), Status::kInvalidArgument);
  Rbad(1, 1) = -1.0;
  EXPECT_EQ((solve_dare<double, 4, 2>(A, B, Q, Rbad).status), Status::kInvalidArgument);
  Mat4<double> Qbad = Q;
  Qbad(2, 2) = -1.0;
  EXPECT_EQ((solve_dare<double, 4, 2>(A, B, Qbad, R).status), Status::kInvalidArgument);
  Qbad = Q;
  Qbad(0, 1) = 1.0;  // not symmetric
  EXPECT_EQ((solve_dare<double, 4, 2>(A, B, Qbad, R).status), Status::kInvalidArgument);
  Mat4<double> Anan = A;
  Anan(1, 2) = std::nan("");
  const auto r = solve_dare<double, 4, 2>(Anan, B, Q, R);
  EXPECT_EQ(r.status, Status::kNonFiniteInput);
  EXPECT_TRUE(all_finite(r.P));
  Eigen::Matrix<double, 4, 2> Binf = B;
  Binf(1, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ((solve_dare<double, 4, 2>(A, Binf, Q, R).status), Status::kNonFiniteInput);
  DareSettings one;
  one.max_iter = 1;
  EXPECT_EQ((solve_dare<double, 4, 2>(A, B, Q, R, one).status), Status::kDareNotConverged);
}

// ---- the real-time path (issue 13): residual held to a tolerance, every loop capped ----
TEST(DareStatus, ResidualIsHeldToItsTolerance) {
  // A loose iteration tolerance stops the doubling after a step or two: P has stopped
  // "changing" by that measure but does not solve Eq. (60). That is not kOk.
  const Mat4<double> A = paper_A(0.01), Q = 100.0 * Mat4<double>::Identity();
  const auto B = paper_B(0.0981);
  const Mat2<double> R = Mat2<double>::Identity();
  DareSettings loose;
  loose.tol = 0.5;
  const auto r = solve_dare<double, 4, 2>(A, B, Q, R, loose);
  EXPECT_LE(r.iterations, 3);
  EXPECT_GT(r.relative_residual, loose.residual_tol);
  EXPECT_EQ(r.status, Status::kDareNotConverged);
  EXPECT_TRUE(all_finite(r.P));
  // The same system with the default settings meets a tolerance of 0 (raised to 1e3 eps).
  DareSettings strict;
  strict.residual_tol = 0.0;
  const auto rs = solve_dare<double, 4, 2>(A, B, Q, R, strict);
  EXPECT_EQ(rs.status, Status::kOk);
  EXPECT_LE(rs.relative_residual, 1e3 * std::numeric_limits<double>::epsilon());
  // float: the floor is 1e3 eps of float; the paper system meets it.
  const auto rf =
      solve_dare<float, 4, 2>(paper_A(0.01f), paper_B(0.0981f), 100.0f * Mat4<float>::Identity(),
                              Mat2<float>::Identity(), strict);
  EXPECT_EQ(rf.status, Status::kOk);
}

TEST(DareStatus, ClassificationWorkIsBoundedByTheSettings) {
  // The paper's A with Q = 0: P = 0 "converges" at once, A - BK = A is not stable, and the
  // classification must run: stabilisability (a dozen doublings; with a cap of 3 it is not
  // decided: kDareNotConverged), then detectability, whose doubling grows without converging
  // (unit-circle modes): it runs to its cap, or to an overflow (kNotDetectable) after 188.
  const Mat4<double> A = paper_A(0.01);
  const auto B = paper_B(0.0981);
  const Mat2<double> R = Mat2<double>::Identity();
  for (int cap : {3, 20, 200}) {
    DareSettings s;
    s.classify_max_iter = cap;
    const auto r = solve_dare<double, 4, 2>(A, B, Mat4<double>::Zero(), R, s);
    EXPECT_NE(r.status, Status::kOk);
    if (cap < 100) {
      EXPECT_EQ(r.status, Status::kDareNotConverged) << "undecided within the cap";
    }
    EXPECT_LE(r.iterations, s.max_iter);
    EXPECT_LE(r.classify_iterations, 2 * cap) << "cap " << cap;
    if (cap < 100) {
      EXPECT_GE(r.classify_iterations, cap) << "a doubling runs to its cap";
    }
    // With the default cap the detectability doubling overflows first (188 in all here).
    if (cap == 200) {
      EXPECT_EQ(r.status, Status::kNotDetectable);
    }
  }
  // A good system never classifies.
  const auto ok = solve_dare<double, 4, 2>(A, B, 100.0 * Mat4<double>::Identity(), R);
  EXPECT_EQ(ok.status, Status::kOk);
  EXPECT_EQ(ok.classify_iterations, 0);
  // max_squarings bounds the stability certificate: with none, rho(A - BK) = 0.99 cannot be
  // shown below 1, so the paper system is not certified.
  DareSettings none;
  none.max_squarings = 0;
  const auto rn = solve_dare<double, 4, 2>(A, B, 100.0 * Mat4<double>::Identity(), R, none);
  EXPECT_NE(rn.status, Status::kOk);
  EXPECT_LE(rn.classify_iterations, 2 * none.classify_max_iter);
}

TEST(DareSettingsCheck, NamesEveryInvalidField) {
  EXPECT_TRUE(DareSettings{}.check().empty());
  DareSettings s;
  s.max_iter = 0;
  s.tol = std::nan("");
  s.residual_tol = -1e-3;
  s.classify_max_iter = -1;
  s.max_squarings = -5;
  const ConfigIssues issues = s.check("mpc_options.dare");
  ASSERT_EQ(issues.size(), 5u);
  const char* fields[] = {"max_iter", "tol", "residual_tol", "classify_max_iter", "max_squarings"};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(issues[i].field, std::string("mpc_options.dare.") + fields[i]);
    EXPECT_FALSE(issues[i].reason.empty());
  }
  s = DareSettings{};
  s.classify_max_iter = 0;  // allowed: a failure is then kDareNotConverged, not classified
  s.max_squarings = 0;
  s.residual_tol = 0.0;
  EXPECT_TRUE(s.check().empty());
}

TEST(DareNoMalloc, SolveDoesNotAllocate) {
  const Mat4<double> A = paper_A(0.01), Q = 100.0 * Mat4<double>::Identity();
  const auto B = paper_B(0.0981);
  const Mat2<double> R = Mat2<double>::Identity();
  DareResult<double, 4, 2> r;
  EXPECT_NO_ALLOCATION(r = (solve_dare<double, 4, 2>(A, B, Q, R)));
  EXPECT_EQ(r.status, Status::kOk);
  EXPECT_NO_ALLOCATION(
      r = (solve_dare<double, 4, 2>(A, Eigen::Matrix<double, 4, 2>::Zero(), Q, R)));
  EXPECT_EQ(r.status, Status::kNotStabilizable);
  EXPECT_NO_ALLOCATION(r = (solve_dare<double, 4, 2>(A, B, Mat4<double>::Zero(), R)));  // PBH path
  EXPECT_EQ(r.status, Status::kNotDetectable);
  DareResult<float, 4, 2> rf;
  EXPECT_NO_ALLOCATION(
      rf = (solve_dare<float, 4, 2>(paper_A(0.01f), paper_B(0.0981f),
                                    100.0f * Mat4<float>::Identity(), Mat2<float>::Identity())));
  EXPECT_EQ(rf.status, Status::kOk);
}

// ---- other scalars ----
TEST(DareScalars, FloatMatchesDouble) {
  const auto rd = solve_dare<double, 4, 2>(
      paper_A(0.01), paper_B(0.0981), 100.0 * Mat4<double>::Identity(), Mat2<double>::Identity());
  const auto rf = solve_dare<float, 4, 2>(
      paper_A(0.01f), paper_B(0.0981f), 100.0f * Mat4<float>::Identity(), Mat2<float>::Identity());
  ASSERT_EQ(rf.status, Status::kOk);
  EXPECT_LE((rf.P.cast<double>() - rd.P).norm() / rd.P.norm(), 1e-4);
  EXPECT_LE(rf.relative_residual, 1e-5f);
}

TEST(DareScalars, AutoDiffGivesTheSensitivityToThrust) {
  // dP/dc by forward-mode AD through the doubling iteration, against a central difference.
  using AD = test::AD;
  const double c = 0.0981, h = 1e-6;
  AD cad(c, 2, 0);
  const auto r = solve_dare<AD, 4, 2>(paper_A(AD(0.01)), paper_B(cad),
                                      AD(100.0) * Mat4<AD>::Identity(), Mat2<AD>::Identity());
  ASSERT_EQ(r.status, Status::kOk);
  const auto Pp =
      solve_dare<double, 4, 2>(paper_A(0.01), paper_B(c + h), 100.0 * Mat4<double>::Identity(),
                               Mat2<double>::Identity())
          .P;
  const auto Pm =
      solve_dare<double, 4, 2>(paper_A(0.01), paper_B(c - h), 100.0 * Mat4<double>::Identity(),
                               Mat2<double>::Identity())
          .P;
  const Mat4<double> fd = (Pp - Pm) / (2 * h);
  Mat4<double> ad;
  for (int i = 0; i < 16; ++i) ad(i / 4, i % 4) = r.P(i / 4, i % 4).derivatives()(0);
  EXPECT_LE((ad - fd).norm() / fd.norm(), 1e-5);
}

}  // namespace
}  // namespace smcmpc
