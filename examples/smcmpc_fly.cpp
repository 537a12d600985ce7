// smcmpc-fly: flies one of the paper's cases (Sec. IV) in the simulation harness and writes
// <case>.csv (every tick; or <case>.npy with --format npy) and <case>.json (IAE of ERRATA E13
// and run statistics) to --out.
//
//   smcmpc-fly --case helix                      # digital preset: sampled 1 kHz inner loop
//   smcmpc-fly --case waypoints --preset paper   # continuous inner loop, the paper's sign rule
//   smcmpc-fly --scenario examples/scenarios/mass_plus_20.json   # a scenario file
//                                                # (docs/scenarios.md); flags override it
//
// Exit codes (sim/cli/fly_cli.hpp): 0 ok, 1 the run failed (integrator error, divergence, a write
// error), 2 bad flags or values, or an output folder that cannot be written, 130 interrupted
// (SIGINT or SIGTERM: the run stops at the next tick, the CSV keeps every row, the JSON says so).
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "sim/cli/fly_cli.hpp"
#include "sim/output/output.hpp"
#include "sim/run/cases.hpp"
#include "sim/run/simulator.hpp"
#include "sim/scenario/airframe_file.hpp"
#include "sim/scenario/scenario.hpp"
#ifdef SMCMPC_HAVE_MUJOCO
#include "mujoco/mujoco_run.hpp"
#include "mujoco/mujoco_scenario.hpp"
#endif

namespace {

using namespace smcmpc;
using namespace smcmpc::sim;

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "smcmpc-fly: %s (see --help)\n", one_line(msg).c_str());
  return kFlyUsage;
}

/// Set by SIGINT / SIGTERM; the simulator polls it once per tick (SimSettings::stop_request).
std::atomic<bool> g_stop_request{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
extern "C" void on_interrupt(int /*signal*/) { g_stop_request.store(true); }

/// Forwards ticks to the CSV logger and shows progress.
class Progress final : public TickObserver {
 public:
  Progress(TickObserver* next, std::string label, double duration_s, double rate_hz, bool show)
      : next_(next),
        label_(std::move(label)),
        duration_s_(duration_s),
        every_(static_cast<long>(rate_hz)),
        tty_(show && isatty(2) != 0) {}
  void on_tick(const TickRecord& r) override {
    if (next_ != nullptr) next_->on_tick(r);
    if (tty_ && r.tick % every_ == 0) {
      std::fprintf(stderr, "\r%s: t = %5.1f / %.0f s", label_.c_str(), r.t_s, duration_s_);
      std::fflush(stderr);
    }
  }
  void on_finish() override {
    if (next_ != nullptr) next_->on_finish();
    if (tty_) std::fprintf(stderr, "\r\033[K");
  }
  /// Whether on_tick() does anything: with no log and no progress line to show, simulate()
  /// need not assemble a TickRecord at every tick for it.
  bool active() const noexcept { return next_ != nullptr || tty_; }

 private:
  TickObserver* next_;
  std::string label_;
  double duration_s_;
  long every_;
  bool tty_;
};

#ifdef SMCMPC_HAVE_MUJOCO
/// --plant mujoco / plant.mujoco_model (docs/mujoco.md): loads the model as the true vehicle
/// and, unless a scenario gives the controller's airframe, builds the preset for the airframe
/// derived from the file (--case: the preset's design on it; a scenario: the file's airframe
/// as its "airframe", the document parsed again). 0, or the usage exit code with the message.
int setup_mujoco(FlyOptions& opt, std::unique_ptr<mujoco::MujocoPlant>& plant) {
  const double tick_s = 1.0 / opt.setup.cfg.inner_rate_hz;
  try {
    if (opt.scenario == nullptr) {
      mujoco::MujocoPlantOptions po;
      po.tick_s = tick_s;
      plant = std::make_unique<mujoco::MujocoPlant>(opt.mujoco_model, po);
      redesign_for_airframe(opt.setup, opt.preset, plant->airframe());
      ControllerD probe(opt.setup.cfg);  // rejects a configuration the file's airframe cannot fly
      (void)probe;
    } else {
      if (!opt.scenario->document.contains("airframe")) {
        // The controller's model: the file's airframe as drawn (a study's mass or inertia is
        // the true vehicle's only).
        nlohmann::json patch = opt.scenario_patch;
        patch["airframe"] =
            airframe_to_json(mujoco::nominal_airframe(opt.scenario->mujoco_model, tick_s));
        auto sc = std::make_shared<Scenario>(load_scenario(opt.scenario_path, patch));
        const bool profile = opt.settings.profile;
        opt.setup = FlightSetup{sc->cfg, sc->inner_mode};
        opt.settings = sc->settings;
        opt.settings.profile = profile;
        opt.scenario = std::move(sc);
      }
      plant = std::make_unique<mujoco::MujocoPlant>(opt.scenario->mujoco_model,
                                                    mujoco::plant_options(*opt.scenario));
    }
  } catch (const std::exception& e) {
    return usage_error(opt.mujoco_model + ": " + e.what());
  }
  if (opt.setup.inner_mode != InnerMode::kSampled) {
    return usage_error(
        "--plant mujoco flies the sampled inner loop only (MuJoCo holds each tick's command): "
        "use --inner sampled, or the digital or agile preset");
  }
  return 0;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  FlyOptions opt;
  const FlyParse parsed = parse_fly_args(argc, argv, opt);
  if (!parsed.run) {
    std::fprintf(parsed.exit_code == kFlyOk ? stdout : stderr, "%s\n", parsed.text.c_str());
    return parsed.exit_code;
  }
#ifdef SMCMPC_HAVE_MUJOCO
  std::unique_ptr<mujoco::MujocoPlant> mujoco_plant;
  if (!opt.mujoco_model.empty()) {
    const int rc = setup_mujoco(opt, mujoco_plant);
    if (rc != 0) return rc;
  }
#else
  if (!opt.mujoco_model.empty()) {
    return usage_error(
        "--plant mujoco (plant.mujoco_model): this smcmpc-fly was built without MuJoCo "
        "(install libmujoco-dev and configure again: SMCMPC_WITH_MUJOCO)");
  }
#endif
  const PaperCase pc = opt.paper_case;
  const PaperCaseInfo& info_case = paper_case(pc);
  const FlightSetup& setup = opt.setup;
  SimSettings& settings = opt.settings;
  // A scenario brings its own trajectory, disturbance and vehicle; --case flies the paper's,
  // on the controller's own model.
  const Scenario* scenario = opt.scenario.get();
  const bool paper_column = scenario == nullptr || scenario->paper_case.has_value();
  std::shared_ptr<const Trajectory<double>> traj;
  std::shared_ptr<const DisturbanceProfile<double>> dist;
  if (scenario != nullptr) {
    traj = scenario->trajectory;
    dist = scenario->disturbance;
  } else {
    traj = make_trajectory(pc);
    if (opt.disturbance) {
      dist = std::make_shared<PaperDisturbance<double>>();
    } else {
      dist = std::make_shared<NoDisturbance<double>>();
    }
  }
  const std::string run_name = opt.run_name();
  const std::string& out_dir = opt.out_dir;

  // Output files: a folder that cannot be written is a usage error (exit 2), found before flying.
  std::unique_ptr<TickObserver> csv;  // the tick log, CSV or .npy
  std::string csv_path, json_path;
  if (!out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    csv_path =
        (std::filesystem::path(out_dir) / (run_name + "." + to_string(opt.log_format))).string();
    json_path = (std::filesystem::path(out_dir) / (run_name + ".json")).string();
    try {
      csv = make_tick_logger(opt.log_format, csv_path, opt.log_every);
      std::FILE* probe = std::fopen(json_path.c_str(), "w");
      if (probe == nullptr) throw std::runtime_error("cannot write " + json_path);
      std::fclose(probe);
    } catch (const std::exception& e) {
      return usage_error(std::string("output folder ") + out_dir + ": " + e.what());
    }
  }

  const std::string label = run_name + "/" + opt.preset_label() + "/" + to_string(setup.inner_mode);
  Progress progress(csv.get(), label, settings.duration_s, setup.cfg.inner_rate_hz, !opt.quiet);
  TickObserver* const observer = progress.active() ? &progress : nullptr;
  // Ctrl-C ends the run at the next tick; the CSV is flushed and the JSON written as usual.
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  settings.stop_request = &g_stop_request;
  RunResult res;
  try {
#ifdef SMCMPC_HAVE_MUJOCO
    if (mujoco_plant) {
      // A scenario's constant wind as a force on the MuJoCo vehicle's mass.
      const Vec3<double> wind =
          scenario != nullptr ? scenario->vehicle.wind.constant_m_s2 : Vec3<double>::Zero();
      const mujoco::WithConstantWind d(*dist, mujoco_plant->airframe().mass_kg * wind);
      res = mujoco::simulate(setup.cfg, *mujoco_plant, *traj, d, settings, observer);
    } else
#endif
        if (scenario != nullptr) {
      res = simulate(setup.cfg, scenario->vehicle, *traj, *dist, settings, observer);
    } else {
      res = simulate(setup.cfg, *traj, *dist, settings, observer);
    }
  } catch (const std::exception& e) {  // configuration rejected late, or an output write error
    std::fprintf(stderr, "smcmpc-fly: run failed: %s\n", one_line(e.what()).c_str());
    return kFlyRunFailed;
  }

  RunInfo info;
  info.mujoco_model = opt.mujoco_model;
  info.case_name = run_name;
  info.preset = opt.preset_label();
  info.inner_mode = setup.inner_mode;
  info.inner_rate_hz = setup.cfg.inner_rate_hz;
  info.outer_rate_hz = setup.cfg.outer_rate_hz;
  info.duration_s = settings.duration_s;
  info.disturbance = opt.disturbance;
  info.Jr_kgm2 = setup.cfg.quad.Jr_kgm2;
  info.integrator = settings.integrator;
  info.restart_on_input_jumps = restarts_at_input_jumps(settings);
  info.profiled = settings.profile;
  if (paper_column) {
    info.paper_iae = info_case.paper_iae;
    info.paper_table = info_case.table;
  }
  info.u_min = setup.cfg.mpc.u_min;
  info.u_max = setup.cfg.mpc.u_max;
  info.rotor_thrust_max_N = setup.cfg.quad.b_Ns2 * setup.cfg.quad.omega_sq_max();
  info.csv_path = csv_path;
  info.log_format = opt.log_format;
  if (!json_path.empty()) {
    try {
      if (scenario != nullptr) {
        // The summary names the scenario: its name, file and the document as flown.
        nlohmann::json j = summary_json(info, res);
        j["scenario"] = {{"name", scenario->name},
                         {"file", opt.scenario_path},
                         {"document", scenario->document}};
        std::FILE* f = std::fopen(json_path.c_str(), "w");
        const std::string text = j.dump(2) + "\n";
        bool written = f != nullptr && std::fwrite(text.data(), 1, text.size(), f) == text.size();
        if (f != nullptr && std::fclose(f) != 0) written = false;
        if (!written) throw std::runtime_error("cannot write " + json_path);
      } else {
        write_summary_json(json_path, info, res);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "smcmpc-fly: %s\n", one_line(e.what()).c_str());
      return kFlyRunFailed;
    }
  }

  const RunStats& s = res.stats;
  const std::string title =
      scenario != nullptr ? "scenario " + run_name : std::string(info_case.title);
  std::printf("%s", iae_table(res.iae, info.paper_iae,
                              title + ", preset " + info.preset + " (" +
                                  to_string(setup.inner_mode) + " inner loop at " +
                                  std::to_string(static_cast<int>(setup.cfg.inner_rate_hz)) +
                                  " Hz), IAE over " + std::to_string(s.sim_time_s) + " s",
                              std::string("paper T") + (pc == PaperCase::kHelix ? "4" : "5"))
                        .c_str());
  std::printf(
      "  rotors saturated on %.2f %% of %ld ticks; %ld MPC steps, QP iterations mean %.2f max %d\n",
      100.0 * s.rotor_saturation_fraction, s.ticks, s.mpc_steps, s.qp_iterations_mean,
      s.qp_iterations_max);
  // Issue 15's "telling the user" and issue 17's rotor activity, also in the JSON summary.
  std::printf(
      "  MPC move on its bound on %.2f %% of MPC steps, mixer gave up part of the wrench on %.2f "
      "%% of ticks; "
      "rotor |dw| per tick mean %.2f, p99 %.2f rad/s; position error RMS %.4f m, max %.4f m\n",
      100.0 * s.envelope_limited_fraction, 100.0 * s.mixer_desaturated_fraction,
      s.rotor_delta_mean_rad_s, s.rotor_delta_p99_rad_s, s.position_error_rms_m,
      s.position_error_max_m);
  if (setup.cfg.offset_free.enabled) {
    std::printf(
        "  offset-free: disturbance estimate at the end (%.4f, %.4f) m/s^2, frozen on %.2f %% of "
        "MPC steps\n",
        s.disturbance_final_m_s2[0], s.disturbance_final_m_s2[1],
        100.0 * s.disturbance_frozen_fraction);
  }
  const double realtime = s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0.0;
  if (settings.profile) {
    std::printf(
        "  wall %.3f s (%.0fx real time): controller %.3f s, integrator %.3f s (%ld steps, %ld "
        "rhs), logging %.3f s\n",
        s.wall_time_s, realtime, s.controller_time_s, s.integrator_time_s, s.integrator.steps,
        s.rhs_evals, s.observer_time_s);
  } else if (!opt.mujoco_model.empty()) {
    std::printf("  wall %.3f s (%.0fx real time): the true vehicle is MuJoCo's, %s\n",
                s.wall_time_s, realtime, opt.mujoco_model.c_str());
  } else {
    std::printf(
        "  wall %.3f s (%.0fx real time): integrator %ld steps, %ld rhs (--profile: where "
        "the time goes)\n",
        s.wall_time_s, realtime, s.integrator.steps, s.rhs_evals);
  }
  if (s.non_ok_ticks > 0) {
    std::printf("  %ld ticks with a non-ok controller status (first: %s at t = %.3f s)\n",
                s.non_ok_ticks, to_string(s.first_non_ok), s.first_non_ok_t_s);
  }
  if (!csv_path.empty()) std::printf("  wrote %s and %s\n", csv_path.c_str(), json_path.c_str());
  if (!res.ok) {
    // "interrupted at t = ..." says what happened by itself; other failures get a prefix.
    std::fprintf(stderr, "smcmpc-fly: %s%s\n",
                 res.interrupted ? "" : "run failed: ", one_line(res.error).c_str());
    return res.interrupted ? kFlyInterrupted : kFlyRunFailed;
  }
  return kFlyOk;
}
