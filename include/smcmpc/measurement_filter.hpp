/// @file
/// An optional low-pass filter of the measured state, run by Controller::step() before the MPC
/// and the SMC see it: a discrete first-order filter per state group at the inner rate,
/// y_k = y_{k-1} + a (x_k - y_{k-1}), a = 1 - exp(-2 pi f_c T). A cut-off of 0 leaves that group
/// unfiltered (the default: every group off, the paper's controller). Yaw is filtered on the
/// wrapped difference, so the filter does not jump at the +-pi seam. Only step() filters: the
/// continuous-mode inner() (evaluated inside an ODE right-hand side) sees the true state.
#pragma once

#include <cmath>
#include <string>

#include "smcmpc/angles.hpp"
#include "smcmpc/config_error.hpp"
#include "smcmpc/detail/checks.hpp"
#include "smcmpc/state.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

template <typename Scalar>
struct MeasurementFilterOptions {
  Scalar position_cutoff_hz = Scalar(0);  ///< x, y, z; 0: off
  Scalar velocity_cutoff_hz = Scalar(0);  ///< x_dot, y_dot, z_dot; 0: off
  Scalar angle_cutoff_hz = Scalar(0);     ///< phi, theta, psi; 0: off
  Scalar rate_cutoff_hz = Scalar(0);      ///< phi_dot, theta_dot, psi_dot; 0: off

  bool enabled() const noexcept {
    return value_of(position_cutoff_hz) > 0.0 || value_of(velocity_cutoff_hz) > 0.0 ||
           value_of(angle_cutoff_hz) > 0.0 || value_of(rate_cutoff_hz) > 0.0;
  }

  ConfigIssues check(const std::string& prefix = "measurement_filter") const {
    ConfigIssues out;
    detail::check_nonnegative(out, prefix + ".position_cutoff_hz", position_cutoff_hz);
    detail::check_nonnegative(out, prefix + ".velocity_cutoff_hz", velocity_cutoff_hz);
    detail::check_nonnegative(out, prefix + ".angle_cutoff_hz", angle_cutoff_hz);
    detail::check_nonnegative(out, prefix + ".rate_cutoff_hz", rate_cutoff_hz);
    return out;
  }
};

template <typename Scalar>
class MeasurementFilter {
 public:
  MeasurementFilter() = default;
  /// Gains for sample period `period_s` [s] (options already checked).
  MeasurementFilter(const MeasurementFilterOptions<Scalar>& o, const Scalar& period_s) {
    const Scalar f[4] = {o.position_cutoff_hz, o.angle_cutoff_hz, o.velocity_cutoff_hz,
                         o.rate_cutoff_hz};  // in state-group order: pos, angles, vel, rates
    for (int g = 0; g < 4; ++g) {
      using std::exp;
      gain_[g] = value_of(f[g]) > 0.0 ? Scalar(1) - exp(Scalar(-2 * EIGEN_PI) * f[g] * period_s)
                                      : Scalar(1);
      if (value_of(f[g]) > 0.0) enabled_ = true;
    }
  }

  bool enabled() const noexcept { return enabled_; }
  void reset() noexcept { primed_ = false; }

  /// Filters one sample (finite); returns the filtered state (x itself when disabled).
  const State<Scalar>& apply(const State<Scalar>& x) noexcept {
    if (!enabled_) return x;
    if (!primed_) {
      y_ = x;
      primed_ = true;
      return y_;
    }
    for (int g = 0; g < 4; ++g) {
      for (int i = 3 * g; i < 3 * g + 3; ++i) {
        const Scalar d = (i == state_index::kPsi) ? wrap_pi<Scalar>(x(i) - y_(i)) : x(i) - y_(i);
        y_(i) += gain_[g] * d;
      }
    }
    y_(state_index::kPsi) = wrap_pi<Scalar>(y_(state_index::kPsi));
    return y_;
  }

 private:
  Scalar gain_[4] = {Scalar(1), Scalar(1), Scalar(1), Scalar(1)};
  bool enabled_ = false;
  bool primed_ = false;
  State<Scalar> y_ = State<Scalar>::Zero();
};

}  // namespace smcmpc
