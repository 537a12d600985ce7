/// @file
/// Discrete-time algebraic Riccati equation for the MPC's terminal weight Q_f (paper Sec. III-B,
/// Eq. (60) with the minus sign of ERRATA E2):
///   P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q.
///
/// Method: the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin 2005), which converges
/// quadratically to the stabilising solution, followed by an a-posteriori certificate (closed loop
/// A - BK Schur stable by repeated squaring) and the relative residual, held to
/// DareSettings::residual_tol. Stabilisability and detectability are decided only when needed (a
/// failed iteration, or a singular Q), by the same doubling on the auxiliary equations with Q = I
/// (resp. the dual with G = Q): no eigenvalue solver. B = 0 with an unstable A exits at once. Every
/// loop is capped by a DareSettings field (see there); docs/solvers.md states the work.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

#include "smcmpc/config_error.hpp"
#include "smcmpc/detail/ldl.hpp"
#include "smcmpc/detail/small_ops.hpp"
#include "smcmpc/status.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// Caps and tolerances of solve_dare. Each loop is bounded by one field:
/// - the SDA iteration for P: max_iter doublings;
/// - each of the two classification doublings (stabilisability, detectability; run only after a
///   failure or for a singular Q): classify_max_iter doublings each;
/// - each Schur-stability certificate (at most four per call): max_squarings squarings.
struct DareSettings {
  int max_iter = 100;  ///< cap on the SDA's doubling steps (DareResult::iterations)
  double tol = 1e-15;  ///< relative change of P that ends the SDA (raised to 8 eps of S)
  /// Largest accepted relative residual of Eq. (60) (DareResult::relative_residual), raised to 1e3
  /// eps of S (1.2e-4 for float); a converged P above it gives kDareNotConverged.
  double residual_tol = 1e-10;
  /// Cap on the doublings of each classification (DareResult::classify_iterations <= 2x this). A
  /// classification not decided within it (neither converged nor diverged) gives
  /// kDareNotConverged, not kNotStabilizable / kNotDetectable.
  int classify_max_iter = 200;
  /// Cap on the squarings of one certificate rho(M) < 1 (shown by ||M^(2^k)||_inf < 1/2 for some
  /// k <= max_squarings); not shown within the cap is not a certificate (nor a proof of
  /// instability: a classification then ends undecided).
  int max_squarings = 64;

  /// Every invalid field, named `<prefix>.<field>` (construction time; empty when valid).
  ConfigIssues check(const std::string& prefix = "dare") const {
    ConfigIssues out;
    if (max_iter < 1) out.push_back({prefix + ".max_iter", double(max_iter), "must be >= 1"});
    if (!(tol >= 0.0)) out.push_back({prefix + ".tol", tol, "must be >= 0"});
    if (!(residual_tol >= 0.0)) {
      out.push_back({prefix + ".residual_tol", residual_tol, "must be >= 0"});
    }
    if (classify_max_iter < 0) {
      out.push_back({prefix + ".classify_max_iter", double(classify_max_iter), "must be >= 0"});
    }
    if (max_squarings < 0) {
      out.push_back({prefix + ".max_squarings", double(max_squarings), "must be >= 0"});
    }
    return out;
  }
};

/// What solve_dare() gives: P, the gain K and how the solve went.
template <typename S, int nx, int nu>
struct DareResult {
  Eigen::Matrix<S, nx, nx> P;  ///< stabilising solution (symmetric, >= 0); Q on early failure
  Eigen::Matrix<S, nu, nx> K;  ///< K = (R + B'PB)^-1 B'PA; u = -K x stabilises
  Status status;               ///< kOk, kNonFiniteInput, kInvalidArgument (Q not PSD / R not PD),
                               ///< kNotStabilizable, kNotDetectable, kDareNotConverged
  int iterations;              ///< SDA doubling steps taken (<= DareSettings::max_iter)
  int classify_iterations;     ///< classification doublings (<= 2 DareSettings::classify_max_iter)
  S relative_residual;         ///< ||A'PA - A'PBK + Q - P||_F / ||P||_F (Eq. (60), ERRATA E2)
};

namespace detail {

/// Solves W Y = Y in place for a fixed n x n W (overwritten by its LU factors) and k right-hand
/// sides: Gaussian elimination with partial pivoting, n^3 / 3 + k n^2 multiply-adds. False for a
/// zero or non-finite pivot (Y is then partly overwritten). Eigen's PartialPivLU does the same
/// but instantiates its blocked, dynamic-size kernels: several seconds of compile time per file.
template <typename S, int n, int k>
bool lu_solve_in_place(Eigen::Matrix<S, n, n>& W, Eigen::Matrix<S, n, k>& Y) noexcept {
  using std::abs;
  for (int c = 0; c < n; ++c) {
    int p = c;
    S best = abs(W(c, c));
    for (int r = c + 1; r < n; ++r) {
      const S v = abs(W(r, c));
      if (v > best) best = v, p = r;
    }
    if (!(best > S(0)) || !is_finite(best)) return false;
    if (p != c) {
      swap_rows(W, p, c);
      swap_rows(Y, p, c);
    }
    const S inv = S(1) / W(c, c);
    for (int r = c + 1; r < n; ++r) {
      const S f = W(r, c) * inv;
      for (int j = c + 1; j < n; ++j) W(r, j) -= f * W(c, j);
      for (int j = 0; j < k; ++j) Y(r, j) -= f * Y(c, j);
    }
  }
  for (int c = n - 1; c >= 0; --c) {  // U Y = Y
    const S inv = S(1) / W(c, c);
    for (int j = 0; j < k; ++j) {
      S v = Y(c, j);
      for (int q = c + 1; q < n; ++q) v -= W(c, q) * Y(q, j);
      Y(c, j) = v * inv;
    }
  }
  return true;
}

/// X = M^-1 Y for a symmetric positive definite M (lower triangle read), through the LDL' kernel
/// of ldl.hpp, column by column. False when a pivot is not > tiny (M not positive definite).
template <typename S, int n, int k>
bool spd_solve(Eigen::Matrix<S, n, n> M, const Eigen::Matrix<S, n, k>& Y, Eigen::Matrix<S, n, k>& X,
               const S& tiny) noexcept {
  Eigen::Matrix<S, n, 1> dinv, col;
  if (!ldlt_lower<S, n>(M, dinv, n, tiny)) return false;
  for (int j = 0; j < k; ++j) {
    for (int i = 0; i < n; ++i) col(i) = Y(i, j);
    ldlt_solve<S, n>(M, dinv, n, col);
    for (int i = 0; i < n; ++i) X(i, j) = col(i);
  }
  return true;
}

/// Semidefiniteness of a symmetric M by an LDL' with diagonal pivoting (largest remaining
/// diagonal first): `psd` false when a pivot is below -tol or, once every remaining diagonal is
/// within tol of 0, an entry of the remaining block is larger than tol (a negative 2x2 minor).
/// Returns the number of pivots above tol: n when M is positive definite.
template <int n>
int psd_rank(Eigen::Matrix<double, n, n> M, double tol, bool& psd) noexcept {
  psd = true;
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r) {
      if (M(r, r) > M(p, p)) p = r;
    }
    if (!(M(p, p) > tol)) {
      for (int j = c; j < n; ++j) {
        for (int i = c; i < n; ++i) {
          if (!(std::abs(M(i, j)) <= tol)) psd = false;
        }
      }
      return c;
    }
    if (p != c) {  // symmetric permutation
      swap_rows(M, p, c);
      for (int i = 0; i < n; ++i) std::swap(M(i, p), M(i, c));
    }
    const double inv = 1.0 / M(c, c);
    for (int j = c + 1; j < n; ++j) {
      const double f = M(j, c) * inv;
      for (int i = c + 1; i < n; ++i) M(i, j) -= M(i, c) * f;
    }
  }
  return n;
}

/// Answer of a bounded test: shown, shown not, or not decided within its cap.
enum class Verdict : std::int8_t { kNo, kYes, kUndecided };

/// Spectral radius < 1 by repeated squaring: kYes when ||M^(2^k)||_inf < 1/2 for some
/// k <= max_squarings; kNo when |trace(M^(2^k))| >= nx (the trace is the sum of the eigenvalues'
/// powers, so rho(M) >= 1: this catches modes on the unit circle, whose powers grow only
/// polynomially) or the norm passes 1e100 or overflows; kUndecided at the cap.
template <int nx>
Verdict schur_verdict(Eigen::Matrix<double, nx, nx> M, int max_squarings) noexcept {
  Eigen::Matrix<double, nx, nx> M2;
  for (int k = 0;; ++k) {  // M = M0^(2^k)
    const double nrm = inf_norm(M);
    if (!std::isfinite(nrm) || nrm > 1e100) return Verdict::kNo;
    if (nrm < 0.5) return Verdict::kYes;
    double trace = 0.0;
    for (int i = 0; i < nx; ++i) trace += M(i, i);
    if (std::abs(trace) >= double(nx)) return Verdict::kNo;
    if (k >= max_squarings) return Verdict::kUndecided;
    mul(M, M, M2);
    M = M2;
  }
}

/// One doubling step of the SDA on (A_k, G_k, H_k), in place (Chu, Fan, Lin 2005):
///   W = I + G_k H_k,  [Y_A, Y_G] = W^-1 [A_k, G_k],
///   H_{k+1} = H_k + dH with dH = A_k' H_k Y_A,  G_{k+1} = G_k + A_k Y_G A_k',  A_{k+1} = A_k Y_A.
/// dH is returned (for the convergence test). False when W is singular or overflowed; with
/// `symmetric`, G_{k+1} and dH are symmetrised (rounding) before use.
template <typename S, int nx>
bool doubling_step(Eigen::Matrix<S, nx, nx>& Ak, Eigen::Matrix<S, nx, nx>& Gk,
                   Eigen::Matrix<S, nx, nx>& Hk, Eigen::Matrix<S, nx, nx>& dH,
                   bool symmetric) noexcept {
  Eigen::Matrix<S, nx, nx> W, T;
  Eigen::Matrix<S, nx, 2 * nx> Y;
  mul(Gk, Hk, W);
  for (int i = 0; i < nx; ++i) W(i, i) += S(1);
  for (int j = 0; j < nx; ++j) {
    for (int i = 0; i < nx; ++i) {
      Y(i, j) = Ak(i, j);
      Y(i, nx + j) = Gk(i, j);
    }
  }
  // [W^-1 A_k, W^-1 G_k]; W = I + G_k H_k is nonsingular (G_k, H_k >= 0) unless it overflowed
  if (!lu_solve_in_place<S, nx, 2 * nx>(W, Y)) return false;
  const S* YA = Y.data();            // W^-1 A_k: the left nx columns (column-major)
  const S* YG = Y.data() + nx * nx;  // W^-1 G_k: the right nx columns
  mul_raw<false, false, false, S, nx, nx, nx>(Hk.data(), YA, T.data());  // H_k Y_A
  mul_tn(Ak, T, dH);                                                     // A_k' H_k Y_A
  mul_raw<false, false, false, S, nx, nx, nx>(Ak.data(), YG, T.data());  // A_k Y_G
  mul_nt_add(T, Ak, Gk);                                                 // G_k += A_k Y_G A_k'
  mul_raw<false, false, false, S, nx, nx, nx>(Ak.data(), YA, T.data());  // A_k Y_A
  Ak = T;
  if (symmetric) {
    symmetrize(Gk);
    symmetrize(dH);
  }
  Hk += dH;
  return true;
}

/// Rank test by doubling (in double): kYes when X = A'X(I + G X)^-1 A + H, with G, H >= 0 and
/// H > 0, has a stabilising solution, i.e. (I + G X)^-1 A is Schur stable. With G = BB' and H = I
/// this is exactly "(A, B) stabilisable"; with A', G = Q, H = I it is "(A, Q^1/2) detectable".
/// Bounded: at most max_iter doublings (added to `count`). kNo when the doubling diverges (a
/// non-finite value) or converges to an X whose closed loop is shown unstable; kUndecided when
/// max_iter (or the certificate's max_squarings) runs out first.
template <int nx>
Verdict doubling_stabilising(const Eigen::Matrix<double, nx, nx>& A,
                             const Eigen::Matrix<double, nx, nx>& G, int max_iter,
                             int max_squarings, int& count) noexcept {
  using M = Eigen::Matrix<double, nx, nx>;
  M Ak = A, Gk = G, Hk = M::Identity(), dH;
  bool converged = false;
  for (int k = 0; k < max_iter && !converged; ++k) {
    ++count;
    if (!doubling_step<double, nx>(Ak, Gk, Hk, dH, false)) return Verdict::kNo;
    if (!finite_entries(Hk) || !finite_entries(Gk) || !finite_entries(Ak)) return Verdict::kNo;
    const double dn = frobenius(dH), hn = frobenius(Hk);
    if (!std::isfinite(hn)) return Verdict::kNo;  // diverging (the norm overflows first)
    converged = dn <= 1e-13 * hn;
  }
  if (!converged) return Verdict::kUndecided;
  M W;
  mul(G, Hk, W);
  for (int i = 0; i < nx; ++i) W(i, i) += 1.0;
  M Acl = A;
  if (!lu_solve_in_place<double, nx, nx>(W, Acl)) return Verdict::kNo;
  return schur_verdict<nx>(Acl, max_squarings);
}

template <int nx, int nu>
Verdict stabilisable(const Eigen::Matrix<double, nx, nx>& A, const Eigen::Matrix<double, nx, nu>& B,
                     const DareSettings& settings, int& count) noexcept {
  const double s = std::max(1.0, max_abs(B));
  Eigen::Matrix<double, nx, nu> Bs;
  for (int i = 0; i < nx * nu; ++i) Bs.data()[i] = B.data()[i] / s;
  Eigen::Matrix<double, nx, nx> G;
  mul_nt(Bs, Bs, G);
  return doubling_stabilising<nx>(A, G, settings.classify_max_iter, settings.max_squarings, count);
}

template <int nx>
Verdict detectable(const Eigen::Matrix<double, nx, nx>& A, const Eigen::Matrix<double, nx, nx>& Q,
                   const DareSettings& settings, int& count) noexcept {
  const double s = std::max(1.0, max_abs(Q));
  Eigen::Matrix<double, nx, nx> At, Qs;
  for (int j = 0; j < nx; ++j) {
    for (int i = 0; i < nx; ++i) {
      At(i, j) = A(j, i);
      Qs(i, j) = Q(i, j) / s;
    }
  }
  return doubling_stabilising<nx>(At, Qs, settings.classify_max_iter, settings.max_squarings,
                                  count);
}

}  // namespace detail

/// Solves Eq. (60) (ERRATA E2) for fixed sizes. No allocation, bounded work, never throws. Q must
/// be symmetric >= 0, R symmetric > 0 (checked in double). Every product and norm is a loop of
/// detail/small_ops.hpp (compile cost, docs/build_cost.md).
namespace detail {

template <typename S, int nx, int nu>
DareResult<S, nx, nu> solve_dare_unscaled(const Eigen::Matrix<S, nx, nx>& A,
                                          const Eigen::Matrix<S, nx, nu>& B,
                                          const Eigen::Matrix<S, nx, nx>& Q,
                                          const Eigen::Matrix<S, nu, nu>& R,
                                          const DareSettings& settings) noexcept {
  using MatX = Eigen::Matrix<S, nx, nx>;
  using MatXd = Eigen::Matrix<double, nx, nx>;
  DareResult<S, nx, nu> res;
  res.P = MatX::Zero();
  res.K.setZero();
  res.iterations = 0;
  res.classify_iterations = 0;
  res.relative_residual = S(std::numeric_limits<double>::infinity());

  if (!finite_entries(A) || !finite_entries(B) || !finite_entries(Q) || !finite_entries(R)) {
    res.status = Status::kNonFiniteInput;
    return res;
  }
  const MatXd Ad = values(A), Qd = values(Q);
  const Eigen::Matrix<double, nx, nu> Bd = values(B);
  const Eigen::Matrix<double, nu, nu> Rd = values(R);
  // Q >= 0, R > 0, both symmetric (relative tolerance), in double.
  const double qs = std::max(max_abs(Qd), std::numeric_limits<double>::min());
  const double rs = std::max(max_abs(Rd), std::numeric_limits<double>::min());
  if (max_asymmetry(Qd) > 1e-12 * qs || max_asymmetry(Rd) > 1e-12 * rs) {
    res.status = Status::kInvalidArgument;
    return res;
  }
  bool q_psd = false;
  const bool q_pd = detail::psd_rank<nx>(Qd, 1e-12 * qs, q_psd) == nx;
  if (!q_psd) {
    res.status = Status::kInvalidArgument;  // Q not PSD
    return res;
  }
  Eigen::Matrix<double, nu, nu> Rf = Rd;
  Eigen::Matrix<double, nu, 1> rdinv;
  if (!detail::ldlt_lower<double, nu>(Rf, rdinv, nu, 1e-16 * rs)) {
    res.status = Status::kInvalidArgument;  // R not PD (a pivot <= 1e-16 max |R_ij|)
    return res;
  }
  // Quick exit for B = 0 (zero thrust): stabilisable only when A itself is stable.
  if (max_abs(Bd) == 0.0 &&
      detail::schur_verdict<nx>(Ad, settings.max_squarings) == detail::Verdict::kNo) {
    res.P = Q;
    res.status = Status::kNotStabilizable;
    return res;
  }
  // Why the iteration or the certificate failed; undecided within the caps: kDareNotConverged.
  auto classify = [&]() {
    using detail::Verdict;
    const Verdict st = detail::stabilisable<nx, nu>(Ad, Bd, settings, res.classify_iterations);
    if (st == Verdict::kNo) return Status::kNotStabilizable;
    if (st == Verdict::kUndecided) return Status::kDareNotConverged;
    if (detail::detectable<nx>(Ad, Qd, settings, res.classify_iterations) == Verdict::kNo) {
      return Status::kNotDetectable;
    }
    return Status::kDareNotConverged;
  };

  // SDA: A_0 = A, G_0 = B R^-1 B', H_0 = Q; H_k -> P quadratically.
  Eigen::Matrix<S, nu, nx> Bt, RinvBt;
  for (int j = 0; j < nu; ++j) {
    for (int i = 0; i < nx; ++i) Bt(j, i) = B(i, j);
  }
  if (!detail::spd_solve<S, nu, nx>(R, Bt, RinvBt, S(0))) {
    res.status = Status::kInvalidArgument;  // R not PD in S (cannot pass the check above)
    return res;
  }
  MatX Ak = A, Gk, Hk = Q, dH;
  mul(B, RinvBt, Gk);
  symmetrize(Gk);
  const double tol = std::max(settings.tol, 8.0 * static_cast<double>(ScalarTraits<S>::epsilon()));
  bool converged = false;
  for (int k = 0; k < settings.max_iter; ++k) {
    res.iterations = k + 1;
    if (!doubling_step<S, nx>(Ak, Gk, Hk, dH, true)) break;
    if (!finite_entries(Hk) || !finite_entries(Gk) || !finite_entries(Ak)) break;
    if (frobenius(dH) <= tol * frobenius(Hk)) {
      converged = true;
      break;
    }
  }
  if (!converged) {
    res.P = Q;
    res.status = classify();
    return res;
  }
  res.P = Hk;
  // K = (R + B'PB)^-1 B'PA
  Eigen::Matrix<S, nx, nu> PB;
  mul(res.P, B, PB);
  Eigen::Matrix<S, nu, nu> BtPB;
  mul_tn(B, PB, BtPB);
  const Eigen::Matrix<S, nu, nu> Rbar = R + BtPB;
  Eigen::Matrix<S, nu, nx> BtPA;
  mul_tn(PB, A, BtPA);
  if (!detail::spd_solve<S, nu, nx>(Rbar, BtPA, res.K, S(0))) {
    res.K.setZero();
    res.status = Status::kDareNotConverged;  // R + B'PB not PD: P is no solution
    return res;
  }
  // Eq. (60), ERRATA E2: residual A'PA - A'PB K + Q - P
  MatX PA, AtPA, AtPBK;
  mul(res.P, A, PA);
  mul_tn(A, PA, AtPA);
  mul_tn(BtPA, res.K, AtPBK);
  const MatX Res = Q - res.P + AtPA - AtPBK;
  const double pn = frobenius(res.P), rn = frobenius(Res);
  res.relative_residual = S(pn > 0.0 ? rn / pn : rn);
  // Certificate: the closed loop must be Schur stable, else P is not the stabilising solution.
  MatX BK;
  mul(B, res.K, BK);
  const MatXd Acl = values(MatX(A - BK));
  if (detail::schur_verdict<nx>(Acl, settings.max_squarings) != detail::Verdict::kYes) {
    res.status = classify();
    return res;
  }
  // Detectability of (A, Q^1/2): automatic when Q > 0.
  if (!q_pd) {
    const detail::Verdict d = detail::detectable<nx>(Ad, Qd, settings, res.classify_iterations);
    if (d != detail::Verdict::kYes) {
      res.status = d == detail::Verdict::kNo ? Status::kNotDetectable : Status::kDareNotConverged;
      return res;
    }
  }
  // The residual of Eq. (60) is held to its tolerance: a P that stopped changing (a loose `tol`, or
  // rounding on an ill-conditioned system) but does not solve the equation is no solution. A
  // non-finite residual (overflow) fails here too.
  const double res_tol =
      std::max(settings.residual_tol, 1e3 * static_cast<double>(ScalarTraits<S>::epsilon()));
  if (!(value_of(res.relative_residual) <= res_tol)) {
    res.status = Status::kDareNotConverged;
    return res;
  }
  res.status = Status::kOk;
  return res;
}

}  // namespace detail

/// Eq. (60) with the minus sign of ERRATA E2, for any scale of Q and R: the equation is homogeneous
/// (P(sQ, sR) = s P(Q, R), same K), so Q and R are divided by the power of two nearest their
/// largest entry before solving and P is multiplied back. Without this, weights near 1e300
/// overflowed the residual to NaN while the status said kOk (found by fuzzing).
template <typename S, int nx, int nu>
DareResult<S, nx, nu> solve_dare(const Eigen::Matrix<S, nx, nx>& A,
                                 const Eigen::Matrix<S, nx, nu>& B,
                                 const Eigen::Matrix<S, nx, nx>& Q,
                                 const Eigen::Matrix<S, nu, nu>& R,
                                 const DareSettings& settings = {}) noexcept {
  if (!detail::finite_entries(Q) || !detail::finite_entries(R)) {
    return detail::solve_dare_unscaled<S, nx, nu>(A, B, Q, R, settings);
  }
  const double big = std::max(detail::max_abs(Q), detail::max_abs(R));
  if (!(big > 0.0)) return detail::solve_dare_unscaled<S, nx, nu>(A, B, Q, R, settings);
  const S scale = S(std::ldexp(1.0, std::ilogb(big)));  // exact power of two
  Eigen::Matrix<S, nx, nx> Qs;
  Eigen::Matrix<S, nu, nu> Rs;
  for (int i = 0; i < nx * nx; ++i) Qs.data()[i] = Q.data()[i] / scale;
  for (int i = 0; i < nu * nu; ++i) Rs.data()[i] = R.data()[i] / scale;
  DareResult<S, nx, nu> res = detail::solve_dare_unscaled<S, nx, nu>(A, B, Qs, Rs, settings);
  for (int i = 0; i < nx * nx; ++i) res.P.data()[i] *= scale;
  if (res.status == Status::kOk && !detail::finite_entries(res.P)) {
    res.status = Status::kNonFiniteInput;
  }
  // A residual that overflows (e.g. A with entries near 1e86) certifies nothing: not kOk.
  if (res.status == Status::kOk && !is_finite(res.relative_residual)) {
    res.status = Status::kDareNotConverged;
  }
  return res;
}

}  // namespace smcmpc
