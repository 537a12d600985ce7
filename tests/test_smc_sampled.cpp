// Tests for include/smcmpc/smc_sampled.hpp: the characteristic polynomials of the sampled loop
// and Jury's conditions against an independent method (the eigenvalues of the ZOH transition
// matrix, built here), the spectral radius, and analyze_sampled_stability's limits.
#include "smcmpc/smc_sampled.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <random>

namespace {

using namespace smcmpc;
constexpr double kPi = EIGEN_PI;

/// The ZOH transition matrix of one axis inside the band: x = [e, e_dot] (delay 0) or
/// [e, e_dot, u_prev] (delay 1), e_ddot = u held over T, u = -lambda sigma e - (lambda + sigma)
/// e_dot (the law after cancellation).
Eigen::MatrixXd transition(int delay, double T, double lam, double sigma) {
  if (delay == 0) {
    Eigen::Matrix2d A, Phi;
    A << 1, T, 0, 1;
    const Eigen::Vector2d B(T * T / 2, T);
    const Eigen::RowVector2d K(lam * sigma, lam + sigma);
    Phi = A - B * K;
    return Phi;
  }
  Eigen::Matrix3d M;
  M << 1, T, T * T / 2, 0, 1, T, -lam * sigma, -(lam + sigma), 0;
  return M;
}

double eig_radius(int delay, double T, double lam, double sigma) {
  return transition(delay, T, lam, sigma).eigenvalues().cwiseAbs().maxCoeff();
}

std::complex<double> eval(const detail::SampledCharPoly& p, std::complex<double> z) {
  std::complex<double> v = 1.0;
  for (int i = p.degree - 1; i >= 0; --i) v = v * z + p.c[i];
  return v;
}

// The closed-form coefficients are those of the transition matrix: each of its eigenvalues is a
// root of the polynomial, and the degrees agree.
TEST(SmcSampledPoly, RootsAreTheTransitionMatrixEigenvalues) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> logu(-4.0, 1.0);
  for (int n = 0; n < 1000; ++n) {
    const int delay = n % 2;
    const double T = std::pow(10.0, logu(rng) - 1.0);  // 1e-5 .. 1 s
    const double lam = std::pow(10.0, logu(rng) + 2.0), sigma = std::pow(10.0, logu(rng) + 3.0);
    const detail::SampledCharPoly p = detail::sampled_char_poly(delay, T, lam, sigma);
    const Eigen::MatrixXd M = transition(delay, T, lam, sigma);
    ASSERT_EQ(p.degree, M.rows());
    const Eigen::VectorXcd ev = M.eigenvalues();
    const double scale = 1 + M.cwiseAbs().maxCoeff();
    for (int i = 0; i < ev.size(); ++i) {
      EXPECT_LT(std::abs(eval(p, ev(i))), 1e-8 * std::pow(scale, p.degree))
          << "delay " << delay << " T " << T << " lambda " << lam << " sigma " << sigma;
    }
  }
}

// Jury's verdict equals |z| < 1 of the eigenvalues, and the reported radius equals theirs (to 1e-7:
// near a double root both computations lose half the digits), over random loops on both sides of
// the boundary (cases within 1e-9 of |z| = 1 are skipped: there the eigenvalue computation itself
// cannot decide).
TEST(SmcSampledPoly, JuryAgreesWithEigenvaluesOnRandomLoops) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int stable = 0, unstable = 0;
  for (int n = 0; n < 6000; ++n) {
    const int delay = n % 2;
    const double T = 1e-3;
    const double lam = 200.0 * u(rng);
    // T (lambda + sigma) from 0 to 3: across both boundaries (2 without delay, about 1 with).
    const double sigma = std::max(1e-3, 3.0 * u(rng) / T - lam);
    const double r = eig_radius(delay, T, lam, sigma);
    EXPECT_NEAR(detail::sampled_spectral_radius(delay, T, lam, sigma), r, 1e-7 * (1 + r))
        << "delay " << delay << " lambda " << lam << " sigma " << sigma;
    if (std::abs(r - 1.0) < 1e-9) continue;
    const bool jury = detail::sampled_loop_stable(delay, T, lam, sigma);
    EXPECT_EQ(jury, r < 1.0) << "delay " << delay << " lambda " << lam << " sigma " << sigma
                             << " radius " << r;
    (jury ? stable : unstable) += 1;
  }
  EXPECT_GT(stable, 1500);  // both verdicts were exercised
  EXPECT_GT(unstable, 1500);
}

// Without delay Jury's conditions reduce to T (lambda + sigma) < 2 when lambda T < 2.
TEST(SmcSampledPoly, UndelayedConditionIsTheOneStepFactor) {
  const double T = 1e-3, lam = 5;
  for (double a = 0.05; a < 3.0; a += 0.01) {
    const double sigma = a / T - lam;
    if (std::abs(a - 2.0) < 1e-9) continue;
    EXPECT_EQ(detail::sampled_loop_stable(0, T, lam, sigma), a < 2.0) << a;
  }
}

// The reported limits of the delayed loop lie on its stability boundary (found by bisection on
// Jury's test): checked with the eigenvalues.
TEST(SmcSampledAnalysis, DelayedLimitsSitOnTheUnitCircle) {
  auto gains = SmcGains<double>::paper();
  for (double T : {5e-4, 1e-3, 2e-3}) {
    auto o = SmcOptions<double>::sampled(T, 1);
    const SmcStability st = analyze_sampled_stability(gains, o);
    ASSERT_TRUE(st.stable) << T;
    for (const SmcAxisStability& a : st.axes) {
      EXPECT_NEAR(a.spectral_radius, eig_radius(1, T, a.lambda_1_s, a.band_slope_1_s), 1e-9);
      const double sig_max = 2 * a.k * a.mu_max_stable / kPi;
      EXPECT_NEAR(eig_radius(1, T, a.lambda_1_s, sig_max), 1.0, 1e-6) << a.axis;
      EXPECT_NEAR(eig_radius(1, 1 / a.rate_min_stable_hz, a.lambda_1_s, a.band_slope_1_s), 1.0,
                  1e-6)
          << a.axis;
    }
  }
}

// The paper's law at 1 kHz: roll and pitch chatter, yaw and altitude do not; describe() says so.
TEST(SmcSampledAnalysis, PaperLawAtOneKilohertz) {
  auto o = SmcOptions<double>::paper();
  o.period_s = 1e-3;
  const SmcStability st = analyze_sampled_stability(SmcGains<double>::paper(), o);
  EXPECT_FALSE(st.stable);
  EXPECT_FALSE(st.axes[0].stable);
  EXPECT_FALSE(st.axes[1].stable);
  EXPECT_TRUE(st.axes[2].stable);
  EXPECT_TRUE(st.axes[3].stable);
  const std::string m = describe(st);
  EXPECT_NE(m.find("UNSTABLE"), std::string::npos) << m;
  EXPECT_NE(m.find("roll, pitch"), std::string::npos) << m;
}

}  // namespace
