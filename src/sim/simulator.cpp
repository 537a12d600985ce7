// The multirate scheduler: see simulator.hpp.
#include "sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <utility>
#include <vector>

namespace smcmpc::sim {

const char* to_string(InnerMode m) noexcept {
  return m == InnerMode::kSampled ? "sampled" : "continuous";
}

StateD paper_initial_state() {
  StateD x = StateD::Zero();  // ERRATA E14: all velocities and rates zero
  x(state_index::kX) = -1.0;  // [m]
  x(state_index::kY) = 0.5;
  x(state_index::kZ) = 0.0;
  x(state_index::kPsi) = 0.5;  // [rad]
  return x;
}

bool restarts_at_input_jumps(const SimSettings& s) noexcept {
  // BDF's error test cannot step across the jump of the ZOH input at tight tolerances (at
  // rtol <= 1e-8 it fails at the first ticks, h -> 1e-10). ARKODE's ERK would start the step
  // after a jump from the derivative stored at its end (FSAL), which belongs to the old input;
  // its restart keeps the step size, so it costs one right-hand side.
  return s.restart_on_input_jumps || s.integrator.kind == IntegratorKind::kCvodeBdf ||
         s.integrator.kind == IntegratorKind::kArkodeErk;
}

ConfigIssues SimSettings::check(const std::string& prefix) const {
  ConfigIssues out = integrator.check(prefix + ".integrator");
  // No default length: a trajectory does not carry one (the paper's 60 s / 80 s, ERRATA E6, are
  // paper_case(c).duration_s).
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    out.push_back({prefix + ".duration_s", duration_s,
                   "must be > 0 and finite: the length of the run [s] (the paper cases: "
                   "paper_case(c).duration_s, 60 s helix / 80 s waypoints, ERRATA E6)"});
  }
  for (int i = 0; i < 12; ++i) {
    detail::check_finite(out, prefix + ".x0(" + std::to_string(i) + ")", x0(i));
  }
  detail::check_positive(out, prefix + ".divergence_limit_m", divergence_limit_m);
  return out;
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The plant as the integrator sees it. At the end of an integration segment the time-dependent
/// inputs (disturbance, and in continuous mode the trajectory) take their left limit, so a step
/// that ends on a discontinuity never sees the value after it.
class PlantSystem final : public OdeSystem {
 public:
  PlantSystem(const QuadParams<double>& quad, const DisturbanceProfile<double>& dist)
      : dyn_(quad), quad_(quad), dist_(dist) {}

  void rhs(double t, const StateD& x, StateD& dx) noexcept override {
    ++calls;
    if (t >= segment_end_s)
      t = std::nextafter(segment_end_s, -std::numeric_limits<double>::infinity());
    const DisturbanceAccel<double> d = disturbance_accel(dist_, quad_, t);  // ERRATA E12
    if (ctrl != nullptr) {
      // Continuous inner loop: SMC + mixer at the current state, MPC references held.
      (void)ctrl->inner(t, x, *traj, scratch_);
      dx = dyn_.derivative(x, scratch_.omega_rad_s, d);
    } else {
      dx = dyn_.derivative(x, omega_hold, d);  // ZOH rotor speeds
    }
  }

  Vec4<double> omega_hold = Vec4<double>::Zero();
  ControllerD* ctrl = nullptr;  ///< set: continuous mode
  const Trajectory<double>* traj = nullptr;
  double segment_end_s = std::numeric_limits<double>::infinity();
  long calls = 0;

 private:
  QuadDynamics<double> dyn_;
  QuadParams<double> quad_;
  const DisturbanceProfile<double>& dist_;
  ControllerOutput<double> scratch_;
};

/// Worst of two statuses: the first non-ok one.
Status worst(Status a, Status b) { return a != Status::kOk ? a : b; }

std::string fmt_time(double t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

}  // namespace

RunResult simulate(const ControllerConfigD& cfg, const Trajectory<double>& traj,
                   const DisturbanceProfile<double>& dist, const SimSettings& settings,
                   TickObserver* observer) {
  return simulate(cfg, VehicleParams::ideal(cfg.quad), traj, dist, settings, observer);
}

RunResult simulate(const ControllerConfigD& cfg, const VehicleParams& vehicle,
                   const Trajectory<double>& traj, const DisturbanceProfile<double>& dist,
                   const SimSettings& settings, TickObserver* observer) {
  {
    ConfigIssues issues = settings.check();
    const ConfigIssues v = vehicle.check();
    issues.insert(issues.end(), v.begin(), v.end());
    // Interim (this commit): only the airframe of the true vehicle is flown so far.
    if (!vehicle.adds_nothing()) {
      issues.push_back({"plant", 0.0,
                        "rotor lag, rotor limit, noise, delay and wind are not implemented yet "
                        "(only plant.<airframe field>)"});
    }
    throw_if_invalid(std::move(issues));
  }
  ControllerD ctrl(cfg);  // validates cfg (throws ConfigError naming the field)
  const double rate_hz = value_of(cfg.inner_rate_hz);
  const long ratio = std::lround(value_of(cfg.inner_rate_hz) / value_of(cfg.outer_rate_hz));
  const double duration_s = settings.duration_s;  // > 0, checked above
  const long ticks = static_cast<long>(std::floor(duration_s * rate_hz + 1e-6));
  const bool continuous = settings.inner_mode == InnerMode::kContinuous;
  const bool profile = settings.profile;
  const bool restart_at_input_jumps = restarts_at_input_jumps(settings);
  constexpr double kTimeEps = 1e-9;  // [s] a discontinuity this close to a tick is on it

  // Every time where the right-hand side may jump, inside (0, duration].
  std::vector<double> jumps;
  for (int i = 0; i < traj.breakpoint_count(); ++i) jumps.push_back(value_of(traj.breakpoint(i)));
  for (int i = 0; i < dist.discontinuity_count(); ++i) {
    jumps.push_back(value_of(dist.discontinuity(i)));
  }
  jumps.erase(std::remove_if(jumps.begin(), jumps.end(),
                             [&](double t) { return !(t > kTimeEps) || t > duration_s; }),
              jumps.end());
  std::sort(jumps.begin(), jumps.end());
  std::size_t next_jump = 0;

  PlantSystem plant(vehicle.quad, dist);
  if (continuous) {
    plant.ctrl = &ctrl;
    plant.traj = &traj;
  }
  auto integ = make_integrator(settings.integrator, plant);

  RunResult res;
  RunStats& st = res.stats;
  TickRecord rec;
  StateD x = settings.x0;
  long qp_sum = 0;
  const double b = vehicle.quad.b_Ns2;  // the true rotors
  const Clock::time_point wall0 = Clock::now();
  Clock::time_point tp;
  res.ok = true;
  try {
    for (long k = 0; k < ticks; ++k) {
      const double t = static_cast<double>(k) / rate_hz;  // from the tick counter
      if (settings.stop_request != nullptr &&
          settings.stop_request->load(std::memory_order_relaxed)) {
        res.ok = false;
        res.interrupted = true;
        res.error =
            "interrupted at t = " + fmt_time(t) + " s after " + std::to_string(k) + " ticks";
        break;
      }
      bool restart = false;
      if (profile) tp = Clock::now();
      Status status = Status::kOk;
      if (!continuous) {
        status = ctrl.step(t, x, traj, rec.ctrl);
        plant.omega_hold = rec.ctrl.omega_rad_s;  // held until the next tick
        // The rotor speeds jump here. CVODE always stops exactly at the tick; it restarts
        // (CVodeReInit, back to order 1) only if asked: its error test sees the jump anyway, and
        // restarting every tick costs more steps and accuracy (docs/sim.md).
        restart = (k == 0) || restart_at_input_jumps;
      } else {
        const bool due = (k % ratio == 0);
        if (due) {
          status = ctrl.outer_step(t, x, traj);          // MPC: new phi_r, theta_r from here on
          restart = (k == 0) || restart_at_input_jumps;  // the RHS jumps with them
        }
        const Status outer_status = status;
        status = worst(status, ctrl.inner(t, x, traj, rec.ctrl));
        rec.ctrl.outer_updated = due;
        rec.ctrl.qp_iterations = due ? ctrl.hold().qp_iterations : 0;
        rec.ctrl.outer_status = outer_status;
        rec.ctrl.status = status;
      }
      if (profile) {
        const double dt = seconds_since(tp);
        st.controller_time_s += dt;
        if (k % ratio == 0) st.controller_outer_ticks_time_s += dt;
      }
      if (k % ratio == 0) {
        ++st.mpc_steps;
        qp_sum += rec.ctrl.qp_iterations;
        st.qp_iterations_max = std::max(st.qp_iterations_max, rec.ctrl.qp_iterations);
      }

      // ERRATA E13: IAE sampled at the ticks, sum |e_k| * T.
      traj.evaluate(t, rec.ref);
      const double T = 1.0 / rate_hz;
      using namespace state_index;
      res.iae[0] += std::abs(x(kX) - rec.ref.pos_m(0)) * T;
      res.iae[1] += std::abs(x(kY) - rec.ref.pos_m(1)) * T;
      res.iae[2] += std::abs(x(kZ) - rec.ref.pos_m(2)) * T;
      res.iae[3] += std::abs(x(kPhi) - rec.ctrl.phi_r) * T;
      res.iae[4] += std::abs(x(kTheta) - rec.ctrl.theta_r) * T;
      res.iae[5] += std::abs(x(kPsi) - rec.ref.yaw_rad) * T;

      ++st.ticks;
      if ((rec.ctrl.saturated_low | rec.ctrl.saturated_high) != 0) ++st.saturated_ticks;
      if (status != Status::kOk) {
        if (st.non_ok_ticks == 0) {
          st.first_non_ok = status;
          st.first_non_ok_t_s = t;
        }
        ++st.non_ok_ticks;
      }
      if (observer != nullptr) {
        if (profile) tp = Clock::now();
        rec.tick = k;
        rec.t_s = t;
        rec.x = x;
        rec.status = status;
        rec.rotor_thrust_N = b * rec.ctrl.omega_rad_s.cwiseProduct(rec.ctrl.omega_rad_s);
        dist.evaluate(t, rec.dist_force_N, rec.dist_torque_Nm);
        try {
          observer->on_tick(rec);
        } catch (const std::exception& e) {  // e.g. the log's disk is full: stop, say why
          res.ok = false;
          res.error = std::string("at t = ") + fmt_time(t) + " s: " + e.what();
          break;
        }
        if (profile) st.observer_time_s += seconds_since(tp);
      }

      // Integrate to the next tick, stopping (and restarting) at every discontinuity.
      if (profile) tp = Clock::now();
      const double t_next = static_cast<double>(k + 1) / rate_hz;
      while (next_jump < jumps.size() && jumps[next_jump] <= t + kTimeEps) {
        restart = true;  // a jump exactly at this tick
        ++next_jump;
      }
      if (restart) {
        const double stop = (next_jump < jumps.size() && jumps[next_jump] < t_next - kTimeEps)
                                ? jumps[next_jump]
                                : t_next;
        integ->reset(t, x, stop - t);
      }
      while (next_jump < jumps.size() && jumps[next_jump] < t_next - kTimeEps) {
        const double tj = jumps[next_jump++];
        plant.segment_end_s = tj;
        integ->advance_to(tj, x);
        const double stop = (next_jump < jumps.size() && jumps[next_jump] < t_next - kTimeEps)
                                ? jumps[next_jump]
                                : t_next;
        integ->reset(tj, x, stop - tj);
      }
      plant.segment_end_s = t_next;
      integ->advance_to(t_next, x);
      if (profile) st.integrator_time_s += seconds_since(tp);
      st.sim_time_s = t_next;

      if (!all_finite(x)) {
        res.ok = false;
        res.error = "state became non-finite at t = " + fmt_time(t_next) + " s";
        break;
      }
      const double r = x.head<3>().cwiseAbs().maxCoeff();
      if (r > settings.divergence_limit_m) {
        res.ok = false;
        res.error = "state diverged at t = " + fmt_time(t_next) +
                    " s: |position| = " + std::to_string(r) + " m > " +
                    std::to_string(settings.divergence_limit_m) + " m";
        break;
      }
    }
  } catch (const IntegratorError& e) {
    res.ok = false;
    res.error = e.what();
    st.sim_time_s = e.time_s();
  }
  st.wall_time_s = seconds_since(wall0);
  st.integrator = integ->stats();
  st.rhs_evals = plant.calls;
  st.qp_iterations_mean = st.mpc_steps > 0 ? double(qp_sum) / double(st.mpc_steps) : 0.0;
  st.rotor_saturation_fraction = st.ticks > 0 ? double(st.saturated_ticks) / double(st.ticks) : 0.0;
  res.final_state = x;
  if (observer != nullptr) {
    try {
      observer->on_finish();
    } catch (const std::exception& e) {  // the final flush failed: the run's output is not whole
      res.error = res.ok ? std::string(e.what()) : res.error + "; " + e.what();
      res.ok = false;
    }
  }
  return res;
}

}  // namespace smcmpc::sim
