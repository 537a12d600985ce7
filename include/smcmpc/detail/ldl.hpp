/// @file
/// Small fixed-size LDL' kernels (square-root free Cholesky) for the box QP of Eq. (62): a
/// factorisation of the leading k x k block of a fixed-size buffer, two factorisations
/// interleaved, the triangular solves, and a matrix-vector product written as column updates.
/// Layer 1 helpers outside the API: `<Eigen/Core>` only, no allocation, no exceptions, work
/// bounded by the size. The box QP (box_qp.hpp) is their user; tests/test_ldl.cpp checks them
/// against Eigen's LDLT.
#pragma once

#include <Eigen/Core>
#include <type_traits>

#include "smcmpc/types.hpp"

namespace smcmpc {
namespace detail {

/// Fast allFinite for plain floating-point matrices, value-wise for AutoDiff.
template <typename Derived>
bool all_finite_fast(const Eigen::MatrixBase<Derived>& m) {
  if constexpr (std::is_floating_point_v<typename Derived::Scalar>) {
    return m.allFinite();
  } else {
    return all_finite(m);
  }
}

/// In-place right-looking LDL' factorisation (square-root free Cholesky) of the leading k x k
/// block of A (lower triangle read and written): A = L D L' with L unit lower (stored below the
/// diagonal), D on the diagonal, dinv = 1 ./ D. False if a pivot is not > tiny (or not finite);
/// then A and dinv are partly overwritten. No square roots: one division per pivot is the whole
/// latency chain. Work: k^3 / 6 multiply-adds.
template <typename S, int m>
bool ldlt_lower(Eigen::Matrix<S, m, m>& A, Eigen::Matrix<S, m, 1>& dinv, int k,
                const S& tiny) noexcept {
  for (int c = 0; c < k; ++c) {
    const S d = A(c, c);
    if (!(d > tiny) || !is_finite(d)) return false;
    const S r = S(1) / d;
    dinv(c) = r;
    for (int j = c + 1; j < k; ++j) {
      const S ljc = A(j, c) * r;
      for (int i = j; i < k; ++i) A(i, j) -= A(i, c) * ljc;
    }
    for (int i = c + 1; i < k; ++i) A(i, c) *= r;
  }
  return true;
}

/// Two independent LDL' factorisations of full size m, interleaved step by step so that the
/// processor overlaps their (latency-bound) pivot chains. ok0 / ok1 as ldlt_lower's result for
/// each (a pivot not > its tiny, or a non-finite factor).
template <typename S, int m>
void ldlt_lower_pair(Eigen::Matrix<S, m, m>& A0, Eigen::Matrix<S, m, 1>& d0, const S& tiny0,
                     bool& ok0, Eigen::Matrix<S, m, m>& A1, Eigen::Matrix<S, m, 1>& d1,
                     const S& tiny1, bool& ok1) noexcept {
  ok0 = ok1 = true;
  for (int c = 0; c < m; ++c) {
    const S p0 = A0(c, c), p1 = A1(c, c);
    if (!(p0 > tiny0)) ok0 = false;
    if (!(p1 > tiny1)) ok1 = false;
    const S r0 = ok0 ? S(1) / p0 : S(0), r1 = ok1 ? S(1) / p1 : S(0);
    d0(c) = r0;
    d1(c) = r1;
    for (int j = c + 1; j < m; ++j) {
      const S l0 = A0(j, c) * r0, l1 = A1(j, c) * r1;
      for (int i = j; i < m; ++i) A0(i, j) -= A0(i, c) * l0, A1(i, j) -= A1(i, c) * l1;
    }
    for (int i = c + 1; i < m; ++i) A0(i, c) *= r0, A1(i, c) *= r1;
  }
  for (int c = 0; c < m; ++c) {
    if (!is_finite(A0(c, c)) || !is_finite(d0(c))) ok0 = false;
    if (!is_finite(A1(c, c)) || !is_finite(d1(c))) ok1 = false;
  }
}

/// Solves L D L' z = b in place with the leading k x k block of an ldlt_lower factor.
/// Work: k^2 multiply-adds.
template <typename S, int m>
void ldlt_solve(const Eigen::Matrix<S, m, m>& L, const Eigen::Matrix<S, m, 1>& dinv, int k,
                Eigen::Matrix<S, m, 1>& b) noexcept {
  for (int c = 0; c < k; ++c) {  // L y = b, column oriented
    const S y = b(c);
    for (int i = c + 1; i < k; ++i) b(i) -= L(i, c) * y;
  }
  for (int c = 0; c < k; ++c) b(c) *= dinv(c);  // D
  for (int c = k - 1; c >= 0; --c) {            // L' z = y, row oriented (no reduction chain)
    const S z = b(c);
    for (int p = 0; p < c; ++p) b(p) -= L(c, p) * z;
  }
}

/// y = A x + b for small fixed sizes, as column updates (Eigen would call its GEMV kernel).
/// y must not alias x.
template <typename S, int m>
void mat_vec_add(const Eigen::Matrix<S, m, m>& A, const Eigen::Matrix<S, m, 1>& x,
                 const Eigen::Matrix<S, m, 1>& b, Eigen::Matrix<S, m, 1>& y) noexcept {
  y = b;
  for (int j = 0; j < m; ++j) y += A.col(j) * x(j);
}

}  // namespace detail
}  // namespace smcmpc
