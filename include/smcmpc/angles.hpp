/// @file
/// Angle helpers (layer 1): wrapping an angle difference to (-pi, pi].
#pragma once

#include <cmath>

#include "smcmpc/types.hpp"

namespace smcmpc {

/// `a` [rad] wrapped to (-pi, pi]: a - 2 pi n for the integer n that lands there, with pi the
/// scalar type's own pi (float(pi) for float). Any finite `a` is reduced; NaN and +-Inf give NaN.
/// For float, double and AutoDiff (the derivative passes through unchanged: the shift is
/// piecewise constant). Give the scalar type explicitly for an AutoDiff expression:
/// wrap_pi<Scalar>(a - b). noexcept, no allocation, bounded work.
template <typename Scalar>
Scalar wrap_pi(const Scalar& a) noexcept {
  const double v = value_of(a);
  const double pi = value_of(Scalar(EIGEN_PI));  // the type's own pi: the interval's ends
  if (v > -pi && v <= pi) return a;              // the common case: unchanged (also keeps -0)
  if (!std::isfinite(v)) return a - a;           // NaN
  constexpr double kTwoPi = 2.0 * EIGEN_PI;
  // In [-pi, pi) up to rounding; the end -pi moves to pi.
  Scalar r = a - Scalar(std::floor((v + EIGEN_PI) / kTwoPi) * kTwoPi);
  if (value_of(r) <= -pi) {
    r = r + Scalar(kTwoPi);
  } else if (value_of(r) > pi) {
    r = r - Scalar(kTwoPi);
  }
  return r;
}

}  // namespace smcmpc
