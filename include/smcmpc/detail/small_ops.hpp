/// @file
/// Layer 1 helpers outside the API: products, sums and norms of small fixed-size matrices as
/// plain loops over coefficients. Construction-time code (the DARE of dare.hpp) uses them
/// instead of Eigen's product and reduction expressions, whose fixed-size evaluators each
/// instantiate their own unrolled kernels: the DARE written with them cost 1.7 s (clang) and
/// 2.6 s (GCC) of every user file's compile time, and 180 MB of GCC's memory (docs/build_cost.md).
/// `<Eigen/Core>` only, no allocation, no exceptions; any scalar with +, -, * and value_of().
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <utility>

#include "smcmpc/types.hpp"

namespace smcmpc {
namespace detail {

template <typename S, int r, int c>
using Mat = Eigen::Matrix<S, r, c>;

/// c (m x n) = op(a) op(b), or c += op(a) op(b) with kAdd. op(a) is m x k, op(b) is k x n; a
/// is stored column-major as m x k, or as k x m read transposed (kTa); b likewise (kTb). Each
/// entry is the sum over the inner index in ascending order, as Eigen's coefficient-based
/// product forms it. c must not overlap a or b.
template <bool kTa, bool kTb, bool kAdd, typename S, int m, int n, int k>
void mul_raw(const S* a, const S* b, S* c) noexcept {
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < m; ++i) {
      S s = (kTa ? a[i * k] : a[i]) * (kTb ? b[j] : b[j * k]);
      for (int l = 1; l < k; ++l) {
        s += (kTa ? a[i * k + l] : a[l * m + i]) * (kTb ? b[l * n + j] : b[j * k + l]);
      }
      if (kAdd) {
        c[j * m + i] += s;
      } else {
        c[j * m + i] = s;
      }
    }
  }
}

/// C = A B.
template <typename S, int m, int k, int n>
void mul(const Mat<S, m, k>& A, const Mat<S, k, n>& B, Mat<S, m, n>& C) noexcept {
  mul_raw<false, false, false, S, m, n, k>(A.data(), B.data(), C.data());
}

/// C = A' B.
template <typename S, int m, int k, int n>
void mul_tn(const Mat<S, k, m>& A, const Mat<S, k, n>& B, Mat<S, m, n>& C) noexcept {
  mul_raw<true, false, false, S, m, n, k>(A.data(), B.data(), C.data());
}

/// C = A B'.
template <typename S, int m, int k, int n>
void mul_nt(const Mat<S, m, k>& A, const Mat<S, n, k>& B, Mat<S, m, n>& C) noexcept {
  mul_raw<false, true, false, S, m, n, k>(A.data(), B.data(), C.data());
}

/// C += A B'.
template <typename S, int m, int k, int n>
void mul_nt_add(const Mat<S, m, k>& A, const Mat<S, n, k>& B, Mat<S, m, n>& C) noexcept {
  mul_raw<false, true, true, S, m, n, k>(A.data(), B.data(), C.data());
}

/// M = (M + M') / 2 (square M).
template <typename S, int n>
void symmetrize(Mat<S, n, n>& M) noexcept {
  for (int j = 0; j < n; ++j) {
    for (int i = j + 1; i < n; ++i) {
      const S v = S(0.5) * (M(i, j) + M(j, i));
      M(i, j) = v;
      M(j, i) = v;
    }
  }
}

/// Frobenius norm, as a double.
template <typename S, int r, int c>
double frobenius(const Mat<S, r, c>& M) noexcept {
  double s = 0.0;
  for (int i = 0; i < r * c; ++i) {
    const double v = value_of(M.data()[i]);
    s += v * v;
  }
  return std::sqrt(s);
}

/// Largest |entry|, as a double (NaN entries are skipped: check finiteness first).
template <typename S, int r, int c>
double max_abs(const Mat<S, r, c>& M) noexcept {
  double s = 0.0;
  for (int i = 0; i < r * c; ++i) {
    const double v = std::abs(value_of(M.data()[i]));
    if (v > s) s = v;
  }
  return s;
}

/// Largest |M_ij - M_ji| (square M), as a double.
template <typename S, int n>
double max_asymmetry(const Mat<S, n, n>& M) noexcept {
  double s = 0.0;
  for (int j = 0; j < n; ++j) {
    for (int i = j + 1; i < n; ++i) {
      const double v = std::abs(value_of(M(i, j)) - value_of(M(j, i)));
      if (std::isnan(v)) return v;  // a NaN entry makes the asymmetry NaN
      if (v > s) s = v;
    }
  }
  return s;
}

/// Infinity norm (largest row sum of |entries|) of a double matrix.
template <int r, int c>
double inf_norm(const Mat<double, r, c>& M) noexcept {
  double best = 0.0;
  for (int i = 0; i < r; ++i) {
    double s = 0.0;
    for (int j = 0; j < c; ++j) s += std::abs(M(i, j));
    if (std::isnan(s)) return s;  // a NaN entry makes the norm NaN
    if (s > best) best = s;
  }
  return best;
}

/// Every entry finite.
template <typename S, int r, int c>
bool finite_entries(const Mat<S, r, c>& M) noexcept {
  for (int i = 0; i < r * c; ++i) {
    if (!std::isfinite(value_of(M.data()[i]))) return false;
  }
  return true;
}

/// The values of M's entries as doubles (an AutoDiffScalar's value; a double unchanged).
template <typename S, int r, int c>
Mat<double, r, c> values(const Mat<S, r, c>& M) noexcept {
  Mat<double, r, c> out;
  for (int i = 0; i < r * c; ++i) out.data()[i] = value_of(M.data()[i]);
  return out;
}

/// Swaps rows p and q of M.
template <typename S, int r, int c>
void swap_rows(Mat<S, r, c>& M, int p, int q) noexcept {
  using std::swap;
  for (int j = 0; j < c; ++j) swap(M(p, j), M(q, j));
}

}  // namespace detail
}  // namespace smcmpc
