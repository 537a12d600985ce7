/// @file
/// Discrete-time algebraic Riccati equation for the MPC's terminal weight Q_f (paper Sec. III-B,
/// Eq. (60) with the minus sign of ERRATA E2):
///   P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q.
///
/// Method: the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin 2005), which converges
/// quadratically to the stabilising solution, followed by an a-posteriori certificate (closed loop
/// A - BK Schur stable by repeated squaring) and the relative residual. Stabilisability and
/// detectability are decided only when needed (a failed iteration, or a singular Q), by the same
/// doubling on the auxiliary equations with Q = I (resp. the dual with G = Q): no eigenvalue
/// solver, bounded work. B = 0 with an unstable A exits at once. See docs/solvers.md.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "smcmpc/status.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

struct DareSettings {
  int max_iter = 100;  ///< cap on doubling steps
  double tol = 1e-15;  ///< relative change of P that ends the iteration (raised to 8 eps of S)
};

template <typename S, int nx, int nu>
struct DareResult {
  Eigen::Matrix<S, nx, nx> P;  ///< stabilising solution (symmetric, >= 0); Q on early failure
  Eigen::Matrix<S, nu, nx> K;  ///< K = (R + B'PB)^-1 B'PA; u = -K x stabilises
  Status status;               ///< kOk, kNonFiniteInput, kInvalidArgument (Q not PSD / R not PD),
                               ///< kNotStabilizable, kNotDetectable, kDareNotConverged
  int iterations;              ///< doubling steps taken
  S relative_residual;         ///< ||A'PA - A'PBK + Q - P||_F / ||P||_F (Eq. (60), ERRATA E2)
};

namespace detail {

/// Spectral radius < 1, certified by repeated squaring (bounded: at most 64 squarings).
template <int nx>
bool schur_stable(Eigen::Matrix<double, nx, nx> M) noexcept {
  for (int k = 0; k < 64; ++k) {
    const double nrm = M.cwiseAbs().rowwise().sum().maxCoeff();  // infinity norm
    if (!std::isfinite(nrm) || nrm > 1e100) return false;
    if (nrm < 0.5) return true;
    const Eigen::Matrix<double, nx, nx> M2 = M * M;
    M = M2;
  }
  return false;
}

/// Rank test by doubling (in double): true when X = A'X(I + G X)^-1 A + H, with G, H >= 0 and
/// H > 0, has a stabilising solution, i.e. (I + G X)^-1 A is Schur stable. With G = BB' and H = I
/// this is exactly "(A, B) stabilisable"; with A', G = Q, H = I it is "(A, Q^1/2) detectable".
/// Bounded: at most max_iter doublings; divergence stops at the first non-finite value.
template <int nx>
bool doubling_stabilising(const Eigen::Matrix<double, nx, nx>& A,
                          const Eigen::Matrix<double, nx, nx>& G, int max_iter) noexcept {
  using M = Eigen::Matrix<double, nx, nx>;
  const M I = M::Identity();
  M Ak = A, Gk = G, Hk = I, W, T, dH;
  Eigen::Matrix<double, nx, 2 * nx> rhs, Y;
  bool converged = false;
  for (int k = 0; k < max_iter && !converged; ++k) {
    W.noalias() = Gk * Hk;
    W += I;
    Eigen::PartialPivLU<M> lu(W);
    rhs.template leftCols<nx>() = Ak;
    rhs.template rightCols<nx>() = Gk;
    Y.noalias() = lu.solve(rhs);
    T.noalias() = Hk * Y.template leftCols<nx>();
    dH.noalias() = Ak.transpose() * T;
    T.noalias() = Ak * Y.template rightCols<nx>();
    Gk.noalias() += T * Ak.transpose();
    T.noalias() = Ak * Y.template leftCols<nx>();
    Ak = T;
    Hk += dH;
    if (!Hk.allFinite() || !Gk.allFinite() || !Ak.allFinite()) return false;
    converged = dH.norm() <= 1e-13 * Hk.norm();
  }
  if (!converged) return false;
  W.noalias() = G * Hk;
  W += I;
  const M Acl = Eigen::PartialPivLU<M>(W).solve(A);
  return schur_stable<nx>(Acl);
}

template <int nx, int nu>
bool stabilisable(const Eigen::Matrix<double, nx, nx>& A,
                  const Eigen::Matrix<double, nx, nu>& B) noexcept {
  const double s = std::max(1.0, B.cwiseAbs().maxCoeff());
  const Eigen::Matrix<double, nx, nx> G = (B / s) * (B / s).transpose();
  return doubling_stabilising<nx>(A, G, 200);
}

template <int nx>
bool detectable(const Eigen::Matrix<double, nx, nx>& A,
                const Eigen::Matrix<double, nx, nx>& Q) noexcept {
  const double s = std::max(1.0, Q.cwiseAbs().maxCoeff());
  return doubling_stabilising<nx>(A.transpose(), Q / s, 200);
}

}  // namespace detail

/// Solves Eq. (60) (ERRATA E2) for fixed sizes. No allocation, bounded work, never throws.
/// Q must be symmetric >= 0, R symmetric > 0 (checked in double).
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
  res.relative_residual = S(std::numeric_limits<double>::infinity());

  auto val = [](const auto& M) {
    using M_t = std::decay_t<decltype(M)>;
    Eigen::Matrix<double, M_t::RowsAtCompileTime, M_t::ColsAtCompileTime> out;
    for (int j = 0; j < M.cols(); ++j)
      for (int i = 0; i < M.rows(); ++i) out(i, j) = value_of(M(i, j));
    return out;
  };
  if (!all_finite(A) || !all_finite(B) || !all_finite(Q) || !all_finite(R)) {
    res.status = Status::kNonFiniteInput;
    return res;
  }
  const MatXd Ad = val(A), Qd = val(Q);
  const Eigen::Matrix<double, nx, nu> Bd = val(B);
  const Eigen::Matrix<double, nu, nu> Rd = val(R);
  // Q >= 0, R > 0, both symmetric (relative tolerance), in double.
  const double qs = std::max(Qd.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  const double rs = std::max(Rd.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  if ((Qd - Qd.transpose()).cwiseAbs().maxCoeff() > 1e-12 * qs ||
      (Rd - Rd.transpose()).cwiseAbs().maxCoeff() > 1e-12 * rs) {
    res.status = Status::kInvalidArgument;
    return res;
  }
  Eigen::LDLT<MatXd> qldlt(Qd);
  bool q_pd = qldlt.info() == Eigen::Success;
  for (int i = 0; i < nx; ++i) {
    const double d = qldlt.vectorD()(i);
    if (d < -1e-12 * qs) {
      res.status = Status::kInvalidArgument;  // Q not PSD
      return res;
    }
    if (!(d > 1e-12 * qs)) q_pd = false;
  }
  Eigen::LLT<Eigen::Matrix<double, nu, nu>> rllt(Rd);
  if (rllt.info() != Eigen::Success ||
      rllt.matrixLLT().diagonal().minCoeff() <= 1e-8 * std::sqrt(rs)) {
    res.status = Status::kInvalidArgument;  // R not PD
    return res;
  }
  // Quick exit for B = 0 (zero thrust): stabilisable only when A itself is stable.
  if (Bd.cwiseAbs().maxCoeff() == 0.0 && !detail::schur_stable<nx>(Ad)) {
    res.P = Q;
    res.status = Status::kNotStabilizable;
    return res;
  }
  auto classify = [&]() {
    if (!detail::stabilisable<nx, nu>(Ad, Bd)) return Status::kNotStabilizable;
    if (!detail::detectable<nx>(Ad, Qd)) return Status::kNotDetectable;
    return Status::kDareNotConverged;
  };

  // SDA: A_0 = A, G_0 = B R^-1 B', H_0 = Q; H_k -> P quadratically.
  Eigen::LLT<Eigen::Matrix<S, nu, nu>> rl(R);
  const Eigen::Matrix<S, nu, nx> RinvBt = rl.solve(B.transpose());
  MatX Ak = A, Gk = B * RinvBt, Hk = Q;
  Gk = (S(0.5) * (Gk + Gk.transpose())).eval();
  const double tol = std::max(settings.tol, 8.0 * static_cast<double>(ScalarTraits<S>::epsilon()));
  bool converged = false;
  Eigen::Matrix<S, nx, 2 * nx> rhs, Y;
  MatX W, T;
  for (int k = 0; k < settings.max_iter; ++k) {
    res.iterations = k + 1;
    W.noalias() = Gk * Hk;
    W.diagonal().array() += S(1);
    Eigen::PartialPivLU<MatX> lu(W);
    rhs.template leftCols<nx>() = Ak;
    rhs.template rightCols<nx>() = Gk;
    Y.noalias() = lu.solve(rhs);  // [W^-1 A_k, W^-1 G_k]
    // H_{k+1} = H_k + A_k' H_k W^-1 A_k
    T.noalias() = Hk * Y.template leftCols<nx>();
    MatX dH;
    dH.noalias() = Ak.transpose() * T;
    // G_{k+1} = G_k + A_k W^-1 G_k A_k'
    T.noalias() = Ak * Y.template rightCols<nx>();
    Gk.noalias() += T * Ak.transpose();
    Gk = (S(0.5) * (Gk + Gk.transpose())).eval();
    // A_{k+1} = A_k W^-1 A_k
    T.noalias() = Ak * Y.template leftCols<nx>();
    Ak = T;
    dH = (S(0.5) * (dH + dH.transpose())).eval();
    Hk += dH;
    if (!all_finite(Hk) || !all_finite(Gk) || !all_finite(Ak)) break;
    const double dn = value_of(dH.norm()), hn = value_of(Hk.norm());
    if (dn <= tol * hn) {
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
  const Eigen::Matrix<S, nx, nu> PB = res.P * B;
  Eigen::Matrix<S, nu, nu> Rbar = R;
  Rbar.noalias() += B.transpose() * PB;
  Eigen::LLT<Eigen::Matrix<S, nu, nu>> rbl(Rbar);
  const Eigen::Matrix<S, nu, nx> BtPA = PB.transpose() * A;
  res.K = rbl.solve(BtPA);
  // Eq. (60), ERRATA E2: residual A'PA - A'PB K + Q - P
  MatX Res = Q - res.P;
  Res.noalias() += A.transpose() * (res.P * A);
  Res.noalias() -= BtPA.transpose() * res.K;
  using std::sqrt;
  const S pn = res.P.norm();
  res.relative_residual = pn > S(0) ? S(Res.norm() / pn) : S(Res.norm());
  // Certificate: the closed loop must be Schur stable, else P is not the stabilising solution.
  const MatXd Acl = val(MatX(A - B * res.K));
  if (!detail::schur_stable<nx>(Acl)) {
    res.status = classify();
    return res;
  }
  // Detectability of (A, Q^1/2): automatic when Q > 0.
  if (!q_pd && !detail::detectable<nx>(Ad, Qd)) {
    res.status = Status::kNotDetectable;
    return res;
  }
  res.status = Status::kOk;
  return res;
}

}  // namespace detail

/// Eq. (60) with the minus sign of ERRATA E2, for any scale of Q and R: the equation is
/// homogeneous (P(sQ, sR) = s P(Q, R), same K), so Q and R are divided by the power of two
/// nearest their largest entry before solving and P is multiplied back. Without this, weights
/// near 1e300 overflowed the residual to NaN while the status said kOk (found by fuzzing).
template <typename S, int nx, int nu>
DareResult<S, nx, nu> solve_dare(const Eigen::Matrix<S, nx, nx>& A,
                                 const Eigen::Matrix<S, nx, nu>& B,
                                 const Eigen::Matrix<S, nx, nx>& Q,
                                 const Eigen::Matrix<S, nu, nu>& R,
                                 const DareSettings& settings = {}) noexcept {
  if (!all_finite(Q) || !all_finite(R)) {
    return detail::solve_dare_unscaled<S, nx, nu>(A, B, Q, R, settings);
  }
  double big = 0.0;
  for (int j = 0; j < nx; ++j)
    for (int i = 0; i < nx; ++i) big = std::max(big, std::abs(value_of(Q(i, j))));
  for (int j = 0; j < nu; ++j)
    for (int i = 0; i < nu; ++i) big = std::max(big, std::abs(value_of(R(i, j))));
  if (!(big > 0.0)) return detail::solve_dare_unscaled<S, nx, nu>(A, B, Q, R, settings);
  const S scale = S(std::ldexp(1.0, std::ilogb(big)));  // exact power of two
  const Eigen::Matrix<S, nx, nx> Qs = Q / scale;
  const Eigen::Matrix<S, nu, nu> Rs = R / scale;
  DareResult<S, nx, nu> res = detail::solve_dare_unscaled<S, nx, nu>(A, B, Qs, Rs, settings);
  res.P *= scale;
  if (res.status == Status::kOk && !all_finite(res.P)) res.status = Status::kNonFiniteInput;
  // A residual that overflows (e.g. A with entries near 1e86) certifies nothing: not kOk.
  if (res.status == Status::kOk && !is_finite(res.relative_residual)) {
    res.status = Status::kDareNotConverged;
  }
  return res;
}

}  // namespace smcmpc
