// The run's statistics: see run_stats.hpp and docs/sim.md ("Run statistics").
#include "sim/run/run_stats.hpp"

#include <algorithm>
#include <cmath>

namespace smcmpc::sim {

RunStatsAccumulator::RunStatsAccumulator(long ticks, double tick_s, double rotor_limit_rad_s,
                                         double true_rotor_limit_rad_s)
    : T_(tick_s), w_limit_(rotor_limit_rad_s), w_true_limit_(true_rotor_limit_rad_s) {
  deltas_.reserve(static_cast<std::size_t>(std::max(0L, ticks - 1)) * 4);
}

void RunStatsAccumulator::tick(double t, const StateD& x, const TrajectoryPoint<double>& ref,
                               const ControllerOutput<double>& out, Status status,
                               bool outer) noexcept {
  using namespace state_index;
  // ERRATA E13: IAE sampled at the ticks, sum |e_k| * T.
  iae_[0] += std::abs(x(kX) - ref.pos_m(0)) * T_;
  iae_[1] += std::abs(x(kY) - ref.pos_m(1)) * T_;
  iae_[2] += std::abs(x(kZ) - ref.pos_m(2)) * T_;
  iae_[3] += std::abs(x(kPhi) - out.phi_r) * T_;
  iae_[4] += std::abs(x(kTheta) - out.theta_r) * T_;
  iae_[5] += std::abs(x(kPsi) - ref.yaw_rad) * T_;

  const double e2 = (x.segment<3>(kPos) - ref.pos_m).squaredNorm();  // |p - p_r|^2 [m^2]
  err_sq_sum_ += e2;
  err_max_ = std::max(err_max_, std::sqrt(e2));

  if (outer) {
    ++mpc_steps_;
    qp_sum_ += out.qp_iterations;
    qp_max_ = std::max(qp_max_, out.qp_iterations);
    if (out.envelope_limited) ++envelope_steps_;
    if (out.disturbance_frozen) ++frozen_steps_;
  }
  disturbance_[0] = out.disturbance_m_s2(0);
  disturbance_[1] = out.disturbance_m_s2(1);
  disturbance_z_ = out.disturbance_z_m_s2;
  for (int i = 0; i < 3; ++i) disturbance_attitude_[i] = out.disturbance_attitude_rad_s2(i);
  if ((out.saturated_low | out.saturated_high) != 0) ++saturated_;
  if (out.mixer_desaturated) ++desat_ticks_;

  // At a limit: clipped by the mixer, or a command at 0, at the mixer's w_max or at the true
  // rotors' limit (relative tolerance 1e-9: a rotor placed on its limit without a clip counts).
  bool at_limit = (out.saturated_low | out.saturated_high) != 0;
  for (int i = 0; i < 4; ++i) {
    const double w = out.omega_rad_s(i);
    at_limit = at_limit || w <= 0.0 || (w_limit_ > 0.0 && w >= w_limit_ * (1.0 - 1e-9)) ||
               (w_true_limit_ > 0.0 && w >= w_true_limit_ * (1.0 - 1e-9));
  }
  if (at_limit) ++limit_ticks_;

  if (ticks_ > 0 && deltas_.size() + 4 <= deltas_.capacity()) {  // never reallocates
    for (int i = 0; i < 4; ++i) {
      const double dw = std::abs(out.omega_rad_s(i) - prev_omega_(i));
      delta_sum_ += dw;
      deltas_.push_back(dw);
    }
  }
  prev_omega_ = out.omega_rad_s;

  if (status != Status::kOk) {
    if (non_ok_ == 0) {
      first_non_ok_ = status;
      first_non_ok_t_ = t;
    }
    ++non_ok_;
    if (detail::worse(worst_, status) != worst_) {  // the controller's severity order
      worst_ = status;
      worst_t_ = t;
    }
  }
  ++ticks_;
}

void RunStatsAccumulator::finish(RunStats& st, Iae& iae) {
  iae = iae_;
  st.ticks = ticks_;
  st.mpc_steps = mpc_steps_;
  st.qp_iterations_mean = mpc_steps_ > 0 ? double(qp_sum_) / double(mpc_steps_) : 0.0;
  st.qp_iterations_max = qp_max_;
  st.saturated_ticks = saturated_;
  const double n = ticks_ > 0 ? double(ticks_) : 1.0;
  st.rotor_saturation_fraction = ticks_ > 0 ? double(saturated_) / n : 0.0;
  st.non_ok_ticks = non_ok_;
  st.first_non_ok = first_non_ok_;
  st.first_non_ok_t_s = first_non_ok_t_;
  st.worst_status = worst_;
  st.worst_status_t_s = worst_t_;
  st.position_error_rms_m = ticks_ > 0 ? std::sqrt(err_sq_sum_ / n) : 0.0;
  st.position_error_max_m = err_max_;
  st.rotor_limit_fraction = ticks_ > 0 ? double(limit_ticks_) / n : 0.0;
  st.mixer_desaturated_fraction = ticks_ > 0 ? double(desat_ticks_) / n : 0.0;
  st.envelope_limited_fraction =
      mpc_steps_ > 0 ? double(envelope_steps_) / double(mpc_steps_) : 0.0;
  st.disturbance_frozen_fraction =
      mpc_steps_ > 0 ? double(frozen_steps_) / double(mpc_steps_) : 0.0;
  st.disturbance_final_m_s2[0] = disturbance_[0];
  st.disturbance_final_m_s2[1] = disturbance_[1];
  st.disturbance_final_z_m_s2 = disturbance_z_;
  for (int i = 0; i < 3; ++i) st.disturbance_final_attitude_rad_s2[i] = disturbance_attitude_[i];
  if (!deltas_.empty()) {
    st.rotor_delta_mean_rad_s = delta_sum_ / double(deltas_.size());
    // The nearest-rank 99th percentile: the ceil(99 n / 100)-th smallest sample.
    const std::size_t n_d = deltas_.size();
    const std::size_t rank = (99 * n_d + 99) / 100;  // >= 1 for n_d >= 1
    const auto nth = deltas_.begin() + static_cast<std::ptrdiff_t>(rank - 1);
    std::nth_element(deltas_.begin(), nth, deltas_.end());
    st.rotor_delta_p99_rad_s = *nth;
  } else {
    st.rotor_delta_mean_rad_s = 0.0;
    st.rotor_delta_p99_rad_s = 0.0;
  }
}

}  // namespace smcmpc::sim
