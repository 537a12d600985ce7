/// @file
/// Construction-time field checks shared by every check() (layer 1, outside the API): finite,
/// positive, non-negative, symmetric positive (semi-)definite, and the number formatting of
/// their messages. Each appends ConfigIssues; none allocates outside the issue strings.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "smcmpc/config_error.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {
namespace detail {

/// `v` formatted like an ostream with precision `precision` (printf's %.<precision>g), for
/// diagnostic messages. Construction time only. The text is what snprintf left in the buffer,
/// not its return value: newlib-nano without `-u _printf_float` (a microcontroller build)
/// writes nothing for %g and returned a length of hundreds of megabytes on a Cortex-M7, which
/// std::string then tried to allocate (tests/embedded/run.sh); there the number is left out.
inline std::string fmt(double v, int precision = 4) {
  char buf[48] = {};
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  buf[sizeof buf - 1] = '\0';
  return std::string(buf);
}

/// Appends an issue when `value` is not finite; returns true when it is finite.
template <typename Scalar>
bool check_finite(ConfigIssues& out, const std::string& field, const Scalar& value) {
  if (is_finite(value)) return true;
  out.push_back({field, value_of(value), "must be finite"});
  return false;
}

/// Appends an issue unless value > 0 (and finite).
template <typename Scalar>
void check_positive(ConfigIssues& out, const std::string& field, const Scalar& value) {
  if (check_finite(out, field, value) && !(value_of(value) > 0.0)) {
    out.push_back({field, value_of(value), "must be > 0"});
  }
}

/// Appends an issue unless value >= 0 (and finite).
template <typename Scalar>
void check_nonnegative(ConfigIssues& out, const std::string& field, const Scalar& value) {
  if (check_finite(out, field, value) && !(value_of(value) >= 0.0)) {
    out.push_back({field, value_of(value), "must be >= 0"});
  }
}

/// Inertia test of a symmetric n x n matrix by LDL' with diagonal pivoting (Sylvester's law of
/// inertia: D has as many negative entries as the matrix has negative eigenvalues). Reads the
/// lower triangle of `a`, which it overwrites. Entries of magnitude <= `tol` count as zero.
/// Returns the first pivot (or 2 x 2 minor) that disproves `strict` definiteness (<= 0) or
/// semi-definiteness (< -tol), through `witness`; true when none does.
template <int n>
bool ldl_definite(Eigen::Matrix<double, n, n>& a, bool strict, double tol, double& witness) {
  for (int k = 0; k < n; ++k) {
    int p = k;  // the largest remaining diagonal entry as the pivot (diagonal pivoting)
    for (int i = k + 1; i < n; ++i) {
      if (a(i, i) > a(p, p)) p = i;
    }
    if (p != k) {  // symmetric swap of rows and columns k and p, lower triangle only
      for (int j = 0; j < n; ++j) {
        const int rk = std::max(k, j), ck = std::min(k, j), rp = std::max(p, j),
                  cp = std::min(p, j);
        if (j != k && j != p) std::swap(a(rk, ck), a(rp, cp));
      }
      std::swap(a(k, k), a(p, p));
    }
    const double d = a(k, k);
    if (!(d > tol)) {
      // Every remaining diagonal entry is <= tol. Negative: not semi-definite. About zero: the
      // remaining block must vanish (a PSD matrix with a zero diagonal entry has a zero row).
      if (strict || d < -tol) {
        witness = d;
        return false;
      }
      for (int j = k; j < n; ++j) {
        for (int i = j + 1; i < n; ++i) {
          if (std::abs(a(i, j)) > tol) {
            witness = a(i, i) * a(j, j) - a(i, j) * a(i, j);  // a negative 2 x 2 minor
            return false;
          }
        }
      }
      return true;
    }
    for (int j = k + 1; j < n; ++j) {  // Schur complement of the pivot, lower triangle
      const double l = a(j, k) / d;
      for (int i = j; i < n; ++i) a(i, j) -= l * a(i, k);
    }
  }
  return true;
}

/// Checks a square matrix for finiteness, symmetry and definiteness (computed in double, by
/// ldl_definite). `strict` asks for positive definite, otherwise positive semi-definite (a
/// pivot down to -1e-12 max(1, max |m_ij|) counts as zero).
template <typename Derived>
void check_symmetric_definite(ConfigIssues& out, const std::string& field,
                              const Eigen::MatrixBase<Derived>& m, bool strict) {
  constexpr int n = Derived::RowsAtCompileTime;
  static_assert(n > 0 && n == Derived::ColsAtCompileTime, "a fixed-size square matrix");
  Eigen::Matrix<double, n, n> md;
  bool finite = true;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      md(i, j) = value_of(m(i, j));
      if (!std::isfinite(md(i, j))) {
        out.push_back({field + "(" + std::to_string(i) + "," + std::to_string(j) + ")", md(i, j),
                       "must be finite"});
        finite = false;
      }
    }
  }
  if (!finite) return;
  double scale = 1.0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) scale = std::max(scale, std::abs(md(i, j)));
  }
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (std::abs(md(i, j) - md(j, i)) > 1e-12 * scale) {
        out.push_back({field + "(" + std::to_string(i) + "," + std::to_string(j) + ")", md(i, j),
                       "must equal " + field + "(" + std::to_string(j) + "," + std::to_string(i) +
                           ") = " + std::to_string(md(j, i)) + " (matrix must be symmetric)"});
        return;
      }
    }
  }
  double witness = 0.0;
  if (!ldl_definite<n>(md, strict, strict ? 0.0 : 1e-12 * scale, witness)) {
    out.push_back({field, witness,
                   strict ? "must be positive definite: a pivot <= 0 of its LDL' factorisation "
                            "is shown"
                          : "must be positive semi-definite: a negative pivot or 2x2 minor of its "
                            "LDL' factorisation is shown"});
  }
}

}  // namespace detail
}  // namespace smcmpc
