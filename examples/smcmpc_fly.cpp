// smcmpc-fly: flies one of the paper's cases (Sec. IV) in the simulation harness and writes
// <case>.csv (every tick) and <case>.json (IAE of ERRATA E13 and run statistics) to --out.
//
//   smcmpc-fly --case helix                      # digital preset: sampled 1 kHz inner loop
//   smcmpc-fly --case waypoints --preset paper   # continuous inner loop, the paper's sign rule
//
// Exit codes: 0 ok, 1 the run failed (integrator error, divergence), 2 bad flags or values, or
// an output folder that cannot be written.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "sim/cases.hpp"
#include "sim/output.hpp"
#include "sim/simulator.hpp"

namespace {

using namespace smcmpc;
using namespace smcmpc::sim;

/// One line: ConfigError lists its issues on separate lines.
std::string one_line(std::string s) {
  for (std::size_t p; (p = s.find(":\n  ")) != std::string::npos;) s.replace(p, 4, ": ");
  for (std::size_t p; (p = s.find("\n  ")) != std::string::npos;) s.replace(p, 3, "; ");
  for (auto& c : s) c = (c == '\n') ? ' ' : c;
  return s;
}

/// "must be > 0" without CLI11's long printed range.
CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& s) -> std::string {
        double v = 0;
        try {
          std::size_t used = 0;
          v = std::stod(s, &used);
          if (used != s.size()) return "not a number: " + s;
        } catch (const std::exception&) {
          return "not a number: " + s;
        }
        if (!std::isfinite(v) || (allow_zero ? v < 0 : v <= 0)) {
          return std::string(allow_zero ? "must be >= 0" : "must be > 0") + ", got " + s;
        }
        return std::string();
      },
      allow_zero ? "NONNEGATIVE" : "POSITIVE");
}

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "smcmpc-fly: %s (see --help)\n", one_line(msg).c_str());
  return 2;
}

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

 private:
  TickObserver* next_;
  std::string label_;
  double duration_s_;
  long every_;
  bool tty_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Fly one of the paper's two cases with the integrated SMC-MPC controller (inner SMC, outer "
      "MPC) on a CVODE-integrated 12-state plant. Prints the IAE table beside the paper's; with "
      "--out writes <case>.csv (one row per inner tick) and <case>.json (summary).",
      "smcmpc-fly"};
  std::string case_name = "helix", preset_name = "digital", inner_name, integrator_name;
  std::optional<double> inner_rate, outer_rate, duration, jr, rtol, atol, rk4_step;
  bool no_disturbance = false, quiet = false, restart_each = false;
  std::string out_dir;
  int log_every = 1, max_order = 0;
  long max_steps = 0;
  app.add_option("--case", case_name,
                 "helix (Case I, Eqs. (67)-(69), 60 s) or waypoints (Case II, Eqs. (70)-(72), "
                 "80 s); ERRATA E6")
      ->check(CLI::IsMember({"helix", "waypoints"}))
      ->capture_default_str();
  app.add_option("--preset", preset_name,
                 "digital: sampled inner loop at the inner rate with the library's stable sampled "
                 "SMC setting and the exact attitude inversion (ControllerConfig::digital()). "
                 "paper: continuous inner loop (SMC inside the integrator) with the paper's "
                 "arctan law and sign rule (ControllerConfig::paper()); ERRATA E9, E10")
      ->check(CLI::IsMember({"digital", "paper"}))
      ->capture_default_str();
  app.add_option("--inner", inner_name,
                 "override the inner-loop mode: sampled (SMC once per tick, rotor speeds held) or "
                 "continuous (SMC evaluated in the right-hand side, MPC sampled). --preset paper "
                 "--inner sampled is the plain sampled paper law, which chatters at 1 kHz (E9)")
      ->check(CLI::IsMember({"sampled", "continuous"}));
  app.add_option("--inner-rate", inner_rate, "inner (SMC) rate [Hz], default 1000")
      ->check(number_check(false));
  app.add_option("--outer-rate", outer_rate,
                 "outer (MPC) rate [Hz], default 100; inner/outer must be an integer. The MPC's "
                 "model step Delta t follows (1 / rate)")
      ->check(number_check(false));
  app.add_option("--duration", duration, "flight time [s], default the case's (60 / 80)")
      ->check(number_check(false));
  app.add_option("--jr", jr, "rotor inertia J_r [kg m^2], default 6e-5 (ERRATA E4)")
      ->check(number_check(true));
  app.add_flag("--no-disturbance", no_disturbance,
               "fly without the disturbance of Eqs. (65)-(66) (on from 20 s by default)");
  app.add_option("--rtol", rtol, "CVODE relative tolerance, default 1e-6")
      ->check(number_check(false));
  app.add_option("--atol", atol, "CVODE absolute tolerance (every state), default 1e-9")
      ->check(number_check(false));
  app.add_option("--integrator", integrator_name,
                 "cvode-adams (default: Adams + fixed point), cvode-bdf (BDF + dense Newton) or "
                 "rk4 (fixed step, see --rk4-step)")
      ->check(CLI::IsMember({"cvode-adams", "cvode-bdf", "rk4"}));
  app.add_option("--max-steps", max_steps,
                 "CVODE's internal step limit per tick (mxstep), default 20000")
      ->check(CLI::Range(1L, 100000000L));
  app.add_option("--max-order", max_order, "CVODE's largest order (0: its default)")
      ->check(CLI::Range(0, 12));
  app.add_option("--rk4-step", rk4_step, "RK4 step bound [s], default 1e-4")
      ->check(number_check(false));
  app.add_flag("--restart-at-input-jumps", restart_each,
               "CVodeReInit at every tick (sampled) or outer step (continuous), not only at the "
               "trajectory's breakpoints and the disturbance onset");
  app.add_option("--out", out_dir,
                 "folder for <case>.csv and <case>.json (created if missing); without it nothing "
                 "is written");
  app.add_option("--log-every", log_every, "write every n-th tick to the CSV, default 1")
      ->check(CLI::Range(1, 1000000));
  app.add_flag("--quiet", quiet, "no progress line");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usage_error(e.what());
  }

  PaperCase pc = PaperCase::kHelix;
  Preset preset = Preset::kDigital;
  parse_paper_case(case_name, pc);
  parse_preset(preset_name, preset);
  const PaperCaseInfo& info_case = paper_case(pc);

  std::unique_ptr<Trajectory<double>> traj;
  std::unique_ptr<DisturbanceProfile<double>> dist;
  FlightSetup setup = make_setup(preset);
  SimSettings settings;
  try {
    if (inner_rate) set_inner_rate(setup.cfg, *inner_rate);
    if (outer_rate) {
      setup.cfg.outer_rate_hz = *outer_rate;
      setup.cfg.mpc.dt_s = 1.0 / *outer_rate;  // the MPC's model step is its sample time
    }
    const double ratio = setup.cfg.inner_rate_hz / setup.cfg.outer_rate_hz;
    if (!(ratio >= 1.0) || std::abs(ratio - std::round(ratio)) > 1e-9) {
      return usage_error("--inner-rate / --outer-rate must be a whole number >= 1, got " +
                         std::to_string(ratio));
    }
    if (!inner_name.empty()) {
      set_inner_mode(setup, inner_name == "sampled" ? InnerMode::kSampled : InnerMode::kContinuous);
    }
    if (jr) setup.cfg.quad.Jr_kgm2 = *jr;
    if (rtol) settings.integrator.rtol = *rtol;
    if (atol) settings.integrator.atol = *atol;
    if (rk4_step) settings.integrator.rk4_step_s = *rk4_step;
    settings.integrator.max_order = max_order;
    if (max_steps > 0) settings.integrator.max_steps = max_steps;
    if (integrator_name == "cvode-bdf") settings.integrator.kind = IntegratorKind::kCvodeBdf;
    if (integrator_name == "rk4") settings.integrator.kind = IntegratorKind::kRk4;
    settings.inner_mode = setup.inner_mode;
    settings.restart_on_input_jumps = restart_each;
    settings.duration_s = duration ? *duration : info_case.duration_s;
    settings.profile = true;
    throw_if_invalid(settings.check());
    traj = make_trajectory(pc);
    if (no_disturbance) {
      dist = std::make_unique<NoDisturbance<double>>();
    } else {
      dist = std::make_unique<PaperDisturbance<double>>();
    }
    ControllerD probe(setup.cfg);  // rejects bad values now, with the field's name
  } catch (const std::exception& e) {
    return usage_error(e.what());
  }

  // Output files: a folder that cannot be written is a usage error (exit 2), found before flying.
  std::unique_ptr<CsvTickLogger> csv;
  std::string csv_path, json_path;
  if (!out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    csv_path = (std::filesystem::path(out_dir) / (std::string(info_case.name) + ".csv")).string();
    json_path = (std::filesystem::path(out_dir) / (std::string(info_case.name) + ".json")).string();
    try {
      csv = std::make_unique<CsvTickLogger>(csv_path, log_every);
      std::FILE* probe = std::fopen(json_path.c_str(), "w");
      if (probe == nullptr) throw std::runtime_error("cannot write " + json_path);
      std::fclose(probe);
    } catch (const std::exception& e) {
      return usage_error(std::string("output folder ") + out_dir + ": " + e.what());
    }
  }

  const std::string label =
      std::string(info_case.name) + "/" + to_string(preset) + "/" + to_string(setup.inner_mode);
  Progress progress(csv.get(), label, settings.duration_s, setup.cfg.inner_rate_hz, !quiet);
  RunResult res;
  try {
    res = simulate(setup.cfg, *traj, *dist, settings, &progress);
  } catch (const std::exception& e) {  // configuration rejected late, or an output write error
    std::fprintf(stderr, "smcmpc-fly: run failed: %s\n", one_line(e.what()).c_str());
    return 1;
  }

  RunInfo info;
  info.case_name = info_case.name;
  info.preset = (preset == Preset::kPaper && setup.inner_mode == InnerMode::kSampled)
                    ? "paper-sampled"
                    : to_string(preset);
  info.inner_mode = setup.inner_mode;
  info.inner_rate_hz = setup.cfg.inner_rate_hz;
  info.outer_rate_hz = setup.cfg.outer_rate_hz;
  info.duration_s = settings.duration_s;
  info.disturbance = !no_disturbance;
  info.Jr_kgm2 = setup.cfg.quad.Jr_kgm2;
  info.integrator = settings.integrator;
  info.restart_on_input_jumps = restart_each;
  info.paper_iae = info_case.paper_iae;
  info.paper_table = info_case.table;
  info.u_min = setup.cfg.mpc.u_min;
  info.u_max = setup.cfg.mpc.u_max;
  info.rotor_thrust_max_N = setup.cfg.quad.b_Ns2 * setup.cfg.quad.omega_sq_max();
  info.csv_path = csv_path;
  if (!json_path.empty()) {
    try {
      write_summary_json(json_path, info, res);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "smcmpc-fly: %s\n", e.what());
      return 1;
    }
  }

  const RunStats& s = res.stats;
  std::printf("%s", iae_table(res.iae, info_case.paper_iae,
                              std::string(info_case.title) + ", preset " + info.preset + " (" +
                                  to_string(setup.inner_mode) + " inner loop at " +
                                  std::to_string(static_cast<int>(setup.cfg.inner_rate_hz)) +
                                  " Hz), IAE over " + std::to_string(s.sim_time_s) + " s",
                              std::string("paper T") + (pc == PaperCase::kHelix ? "4" : "5"))
                        .c_str());
  std::printf(
      "  rotors saturated on %.2f %% of %ld ticks; %ld MPC steps, QP iterations mean %.2f max %d\n",
      100.0 * s.rotor_saturation_fraction, s.ticks, s.mpc_steps, s.qp_iterations_mean,
      s.qp_iterations_max);
  std::printf(
      "  wall %.3f s (%.0fx real time): controller %.3f s, integrator %.3f s (%ld steps, %ld rhs), "
      "logging %.3f s\n",
      s.wall_time_s, s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0.0, s.controller_time_s,
      s.integrator_time_s, s.integrator.steps, s.rhs_evals, s.observer_time_s);
  if (s.non_ok_ticks > 0) {
    std::printf("  %ld ticks with a non-ok controller status (first: %s at t = %.3f s)\n",
                s.non_ok_ticks, to_string(s.first_non_ok), s.first_non_ok_t_s);
  }
  if (!csv_path.empty()) std::printf("  wrote %s and %s\n", csv_path.c_str(), json_path.c_str());
  if (!res.ok) {
    std::fprintf(stderr, "smcmpc-fly: run failed: %s\n", res.error.c_str());
    return 1;
  }
  return 0;
}
