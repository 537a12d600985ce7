/// @file
/// The run's statistics: the IAE of ERRATA E13, position error, rotor activity and limits, the
/// controller's flags and statuses, integrator counters and timing. RunStatsAccumulator gathers
/// them tick by tick (no allocation per tick: the one buffer it needs, for the rotor-step
/// percentile, is reserved at construction) with one status rule, the controller's severity
/// order (detail::worse in smcmpc/controller.hpp).
#pragma once

#include <array>
#include <vector>

#include "sim/integrators/integrator.hpp"
#include "smcmpc/controller.hpp"
#include "smcmpc/trajectory.hpp"

namespace smcmpc::sim {

/// ERRATA E13: the six IAE values, [x, y, z, phi, theta, psi].
using Iae = std::array<double, 6>;
/// The names of Iae's entries, in order.
inline constexpr std::array<const char*, 6> kIaeNames = {"x", "y", "z", "phi", "theta", "psi"};

/// What one run did besides the IAE: statuses, tracking, rotor activity, time.
struct RunStats {
  /// Inner ticks run.
  long ticks = 0;
  /// Outer (MPC) steps run.
  long mpc_steps = 0;
  /// QP iterations per MPC step: their mean.
  double qp_iterations_mean = 0.0;
  /// ... and their largest value.
  int qp_iterations_max = 0;
  long saturated_ticks = 0;                ///< ticks with any rotor clipped by the mixer
  double rotor_saturation_fraction = 0.0;  ///< saturated_ticks / ticks
  long non_ok_ticks = 0;                   ///< ticks whose controller status was not kOk
  Status first_non_ok = Status::kOk;       ///< the status of the first non-ok tick
  /// Its time [s] (-1 if every tick was ok).
  double first_non_ok_t_s = -1.0;
  /// @{
  /// The most severe status of the run (the controller's order, detail::severity) and the time
  /// of its first tick (-1 if every tick was ok).
  Status worst_status = Status::kOk;
  double worst_status_t_s = -1.0;
  /// @}
  // Tracking, at the ticks: the 3-D distance |p - p_r| of the true position to the reference.
  double position_error_rms_m = 0.0;  ///< sqrt(mean |p_k - p_r,k|^2) [m]
  double position_error_max_m = 0.0;  ///< max |p_k - p_r,k| [m]
  // Rotor activity: |w_i,k - w_i,k-1| of the commanded rotor speeds, over ticks k >= 1 and
  // rotors i (4 (ticks - 1) samples).
  double rotor_delta_mean_rad_s = 0.0;  ///< their mean [rad/s]
  double rotor_delta_p99_rad_s = 0.0;   ///< their 99th percentile (nearest rank) [rad/s]
  /// Ticks with any commanded rotor at 0 or at a limit (the mixer's w_max, Eq. (37), or the true
  /// rotors' rotor_speed_max_rad_s), over ticks.
  double rotor_limit_fraction = 0.0;
  /// Outer steps whose MPC move lies on its bound (ControllerOutput::envelope_limited), over
  /// outer steps.
  double envelope_limited_fraction = 0.0;
  /// Ticks where the mixer gave up part of the wrench (ControllerOutput::mixer_desaturated),
  /// over ticks.
  double mixer_desaturated_fraction = 0.0;
  /// The offset-free loop's disturbance estimate at the last tick, x and y [m/s^2]
  /// (ControllerOutput::disturbance_m_s2; 0 when controller.offset_free is off).
  double disturbance_final_m_s2[2] = {0.0, 0.0};
  /// The vertical estimate at the last tick [m/s^2] (ControllerOutput::disturbance_z_m_s2).
  double disturbance_final_z_m_s2 = 0.0;
  /// The attitude estimate at the last tick, roll, pitch, yaw [rad/s^2]
  /// (ControllerOutput::disturbance_attitude_rad_s2).
  double disturbance_final_attitude_rad_s2[3] = {0.0, 0.0, 0.0};
  /// Outer steps whose disturbance estimate was frozen (anti-windup), over outer steps.
  double disturbance_frozen_fraction = 0.0;
  double sim_time_s = 0.0;   ///< simulated time reached [s]
  double wall_time_s = 0.0;  ///< run() wall time [s]
  /// The integrator's counters.
  IntegratorStats integrator;
  // With SimSettings::profile: where the wall time went [s].
  double controller_time_s = 0.0;  ///< Controller::step / outer_step / inner at the ticks
  /// The part of controller_time_s spent on ticks that ran the MPC (MPC + SMC + mixer); the rest
  /// ran the SMC + mixer only. MPC ~ outer - (outer ticks) * (SMC-only time per tick).
  double controller_outer_ticks_time_s = 0.0;
  double integrator_time_s = 0.0;  ///< integrator, including inner() calls in continuous mode
  double observer_time_s = 0.0;    ///< logging
  /// Calls of the plant's right-hand side.
  long rhs_evals = 0;
};

/// Gathers RunStats and the IAE over the ticks of one run.
class RunStatsAccumulator {
 public:
  /// `ticks` is the most the run will have (reserves the rotor-step buffer once), `tick_s` the
  /// inner period T [s], `rotor_limit_rad_s` the mixer's w_max (Eq. (37)) and
  /// `true_rotor_limit_rad_s` the true rotors' (0: none).
  RunStatsAccumulator(long ticks, double tick_s, double rotor_limit_rad_s,
                      double true_rotor_limit_rad_s);

  /// One tick at time t: the TRUE state x, the reference, the controller's output and the
  /// tick's status. `outer` marks a tick that ran the MPC. No allocation.
  void tick(double t_s, const StateD& x, const TrajectoryPoint<double>& ref,
            const ControllerOutput<double>& out, Status status, bool outer) noexcept;

  /// Writes the totals into `stats` (the counters and fractions; integrator and timing fields
  /// are the caller's) and the IAE into `iae`. Call once, after the last tick.
  void finish(RunStats& stats, Iae& iae);

 private:
  double T_;
  double w_limit_, w_true_limit_;
  Iae iae_{};
  long ticks_ = 0, mpc_steps_ = 0, qp_sum_ = 0;
  int qp_max_ = 0;
  long saturated_ = 0, non_ok_ = 0, limit_ticks_ = 0, envelope_steps_ = 0, desat_ticks_ = 0;
  long frozen_steps_ = 0;
  double disturbance_[2] = {0.0, 0.0};
  double disturbance_z_ = 0.0;
  double disturbance_attitude_[3] = {0.0, 0.0, 0.0};
  Status first_non_ok_ = Status::kOk, worst_ = Status::kOk;
  double first_non_ok_t_ = -1.0, worst_t_ = -1.0;
  double err_sq_sum_ = 0.0, err_max_ = 0.0;
  double delta_sum_ = 0.0;
  Vec4<double> prev_omega_ = Vec4<double>::Zero();
  std::vector<double> deltas_;  ///< |dw| samples, capacity 4 (ticks - 1), reserved once
};

}  // namespace smcmpc::sim
