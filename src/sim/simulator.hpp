/// @file
/// The multirate closed loop: the plant (QuadDynamics) on an Integrator, the controller's inner
/// loop at inner_rate_hz and its outer MPC at outer_rate_hz, in one of two inner-loop modes:
///  - kSampled: Controller::step() once per inner tick, rotor speeds held (ZOH) until the next;
///  - kContinuous: the SMC and mixer (Controller::inner()) evaluated inside the right-hand side,
///    the MPC (Controller::outer_step()) still sampled (ERRATA E9: this reproduces the paper).
/// Time is k / inner_rate_hz from an integer tick counter k. The integrator stops exactly at
/// every tick and at every breakpoint of the trajectory and discontinuity of the disturbance,
/// and restarts at the latter (and, optionally, at every jump of the controller output).
#pragma once

#include <array>
#include <atomic>
#include <string>

#include "sim/integrator.hpp"
#include "sim/vehicle.hpp"
#include "smcmpc/controller.hpp"
#include "smcmpc/disturbance.hpp"
#include "smcmpc/trajectory.hpp"

namespace smcmpc::sim {

enum class InnerMode { kSampled, kContinuous };
const char* to_string(InnerMode m) noexcept;

using ControllerD = Controller<double, 10>;
using ControllerConfigD = ControllerConfig<double>;

/// ERRATA E14: position (-1, 0.5, 0) m, attitude (0, 0, 0.5) rad, at rest.
StateD paper_initial_state();

struct SimSettings {
  InnerMode inner_mode = InnerMode::kSampled;
  /// Length of the run [s]; must be set (> 0). The paper's flights: paper_case(c).duration_s.
  double duration_s = 0.0;
  IntegratorSettings integrator;
  StateD x0 = paper_initial_state();
  bool profile = false;  ///< time the controller, integrator and logging separately
  /// Restart the integrator (CVodeReInit) where the controller's output jumps: every tick in
  /// sampled mode, every outer step in continuous mode. Off by default: the integrator stops
  /// exactly there either way, and CVODE's error test handles the jump at lower cost and with
  /// a smaller global error than an order-1 restart every millisecond (see docs/sim.md).
  /// Trajectory breakpoints and disturbance discontinuities always restart, and so does every
  /// input jump with IntegratorKind::kCvodeBdf (its error test fails at the jump at tight
  /// tolerances: at rtol <= 1e-8 the step shrinks to ~1e-10 s and the run fails) and with
  /// IntegratorKind::kArkodeErk (see restarts_at_input_jumps()).
  bool restart_on_input_jumps = false;
  double divergence_limit_m = 1e3;  ///< |position| beyond this ends the run as failed
  /// Checked once per tick: when it reads true the run stops before the next tick, reports
  /// interrupted = true, and the observer's on_finish() still runs (a SIGINT handler may set
  /// it: std::atomic<bool> is lock-free here, so setting it is async-signal-safe).
  const std::atomic<bool>* stop_request = nullptr;
  ConfigIssues check(const std::string& prefix = "sim") const;
};

/// Whether simulate() restarts the integrator at every jump of the controller output with these
/// settings: restart_on_input_jumps, or an integrator that needs it (CVODE BDF, ARKODE ERK).
bool restarts_at_input_jumps(const SimSettings& s) noexcept;

/// Everything known at one inner tick, after the controller ran (what the CSV log holds).
struct TickRecord {
  long tick = 0;
  double t_s = 0.0;
  StateD x;
  TrajectoryPoint<double> ref;
  ControllerOutput<double> ctrl;
  Vec4<double> rotor_thrust_N;  ///< b w_i^2 per rotor [N]
  Vec3<double> dist_force_N, dist_torque_Nm;
  Status status = Status::kOk;
};

/// Receives every tick as the run goes (the CSV logger is one).
class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void on_tick(const TickRecord& r) = 0;
  /// Called once when the run ends, successfully or not.
  virtual void on_finish() {}
};

/// ERRATA E13: the six IAE values, [x, y, z, phi, theta, psi].
using Iae = std::array<double, 6>;
inline constexpr std::array<const char*, 6> kIaeNames = {"x", "y", "z", "phi", "theta", "psi"};

struct RunStats {
  long ticks = 0;
  long mpc_steps = 0;
  double qp_iterations_mean = 0.0;
  int qp_iterations_max = 0;
  long saturated_ticks = 0;                ///< ticks with any rotor clipped
  double rotor_saturation_fraction = 0.0;  ///< saturated_ticks / ticks
  long non_ok_ticks = 0;                   ///< ticks whose controller status was not kOk
  Status first_non_ok = Status::kOk;
  double first_non_ok_t_s = -1.0;
  double sim_time_s = 0.0;   ///< simulated time reached [s]
  double wall_time_s = 0.0;  ///< run() wall time [s]
  IntegratorStats integrator;
  // With SimSettings::profile: where the wall time went [s].
  double controller_time_s = 0.0;  ///< Controller::step / outer_step / inner at the ticks
  /// The part of controller_time_s spent on ticks that ran the MPC (MPC + SMC + mixer); the rest
  /// ran the SMC + mixer only. MPC ~ outer - (outer ticks) * (SMC-only time per tick).
  double controller_outer_ticks_time_s = 0.0;
  double integrator_time_s = 0.0;  ///< integrator, including inner() calls in continuous mode
  double observer_time_s = 0.0;    ///< logging
  long rhs_evals = 0;
};

struct RunResult {
  bool ok = false;
  bool interrupted = false;  ///< stopped by SimSettings::stop_request (ok is false)
  std::string error;         ///< why the run failed (empty if ok)
  Iae iae{};
  RunStats stats;
  StateD final_state = StateD::Zero();
};

/// Flies `traj` under `dist` with a Controller built from `cfg`. Throws ConfigError for bad
/// configuration; a failure during the run (integrator error, divergence, an exception from
/// the observer such as a log write error, an interrupt) is reported in RunResult (ok = false,
/// error) after `observer` has seen every completed tick and its on_finish() has run.
RunResult simulate(const ControllerConfigD& cfg, const Trajectory<double>& traj,
                   const DisturbanceProfile<double>& dist, const SimSettings& settings,
                   TickObserver* observer = nullptr);

/// The same, flying the true vehicle `vehicle` (its own airframe, rotors, sensors and wind; see
/// vehicle.hpp) instead of the controller's model. simulate(cfg, traj, ...) is
/// simulate(cfg, VehicleParams::ideal(cfg.quad), traj, ...). Throws ConfigError naming the
/// field (`plant.<field>`) for a bad vehicle.
RunResult simulate(const ControllerConfigD& cfg, const VehicleParams& vehicle,
                   const Trajectory<double>& traj, const DisturbanceProfile<double>& dist,
                   const SimSettings& settings, TickObserver* observer = nullptr);

}  // namespace smcmpc::sim
