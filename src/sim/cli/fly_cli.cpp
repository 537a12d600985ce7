// smcmpc-fly's argument parser: see fly_cli.hpp.
#include "sim/cli/fly_cli.hpp"

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

namespace smcmpc::sim {

std::string one_line(std::string s) {
  for (std::size_t p; (p = s.find(":\n  ")) != std::string::npos;) s.replace(p, 4, ": ");
  for (std::size_t p; (p = s.find("\n  ")) != std::string::npos;) s.replace(p, 3, "; ");
  for (auto& c : s) c = (c == '\n' || c == '\r') ? ' ' : c;
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string FlyOptions::preset_label() const {
  if (scenario) return scenario->preset;
  if (preset == Preset::kPaper && setup.inner_mode == InnerMode::kSampled) return "paper-sampled";
  return to_string(preset);
}

std::string FlyOptions::run_name() const {
  return scenario ? scenario->name : std::string(sim::paper_case(paper_case).name);
}

namespace {

/// "must be > 0" without CLI11's long printed range. Rejects NaN, Inf and trailing junk.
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

std::string fmt_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

FlyParse usage(const std::string& msg) {
  return FlyParse{false, kFlyUsage, "smcmpc-fly: " + one_line(msg) + " (see --help)"};
}

/// The flags' raw values before they are applied to a preset.
struct RawFlags {
  std::string case_name = "helix", preset_name = "digital", inner_name, integrator_name, erk_method,
              format = "csv";
  std::optional<double> inner_rate, outer_rate, duration, jr, rtol, atol, rk4_step;
  bool no_disturbance = false, quiet = false, restart_each = false, library_kernels = false;
  bool keep_derivative = false, profile = false, offset_free = false, feedforward = false;
  std::string out_dir, scenario, plant = "own", model;
  int log_every = 1, max_order = 0;
  long max_steps = 0;
};

void add_flags(CLI::App& app, RawFlags& f) {
  app.add_option("--case", f.case_name,
                 "helix (Case I, Eqs. (67)-(69), 60 s) or waypoints (Case II, Eqs. (70)-(72), "
                 "80 s); ERRATA E6")
      ->check(CLI::IsMember({"helix", "waypoints"}))
      ->capture_default_str();
  app.add_option("--preset", f.preset_name,
                 "digital: sampled inner loop at the inner rate with the library's stable sampled "
                 "SMC setting and the exact attitude inversion (ControllerConfig::digital()). "
                 "paper: continuous inner loop (SMC inside the integrator) with the paper's "
                 "arctan law and sign rule (ControllerConfig::paper()); ERRATA E9, E10. "
                 "agile: digital with the envelope-aware outer loop (ControllerConfig::agile()). "
                 "flight: the preset to fly, agile with the path's acceleration as input "
                 "reference read ahead by the attitude loop's lag, roll/pitch reference rates "
                 "from the path's yaw and the offset-free estimate (ControllerConfig::flight(), "
                 "docs/presets.md)")
      ->check(CLI::IsMember({"digital", "paper", "agile", "flight"}))
      ->capture_default_str();
  app.add_option("--scenario", f.scenario,
                 "fly a scenario file (JSON, docs/scenarios.md) instead of a --case. Explicit "
                 "flags override the file: --preset (controller.preset), --inner "
                 "(sim.inner_mode), --inner-rate / --outer-rate (controller.inner_rate_hz / "
                 "outer_rate_hz), --duration (sim.duration_s), --jr (the airframe's and the "
                 "plant's Jr_kgm2), --no-disturbance (disturbance type none; the wind stays), "
                 "--offset-free (controller.offset_free.enabled), --feedforward "
                 "(controller.acceleration_feedforward), "
                 "--rtol, --atol, --integrator, --erk-method, --max-steps, --max-order, "
                 "--rk4-step, --restart-at-input-jumps, --no-jump-refresh, "
                 "--sundials-vector-kernels (sim.integrator / sim.restart_on_input_jumps). A bad "
                 "file exits 2 with the JSON path. The output files are <name>.csv / <name>.json");
  app.add_option("--inner", f.inner_name,
                 "override the inner-loop mode: sampled (SMC once per tick, rotor speeds held) or "
                 "continuous (SMC evaluated in the right-hand side, MPC sampled). --preset paper "
                 "--inner sampled is the plain sampled paper law, which chatters at 1 kHz (E9)")
      ->check(CLI::IsMember({"sampled", "continuous"}));
  app.add_option("--inner-rate", f.inner_rate, "inner (SMC) rate [Hz], default 1000")
      ->check(number_check(false));
  app.add_option("--outer-rate", f.outer_rate,
                 "outer (MPC) rate [Hz], default 100; inner/outer must be an integer. The MPC's "
                 "model step Delta t follows (1 / rate)")
      ->check(number_check(false));
  app.add_option("--duration", f.duration, "flight time [s], default the case's (60 / 80)")
      ->check(number_check(false));
  app.add_option("--jr", f.jr, "rotor inertia J_r [kg m^2], default 6e-5 (ERRATA E4)")
      ->check(number_check(true));
  app.add_flag("--no-disturbance", f.no_disturbance,
               "fly without the disturbance of Eqs. (65)-(66) (on from 20 s by default)");
  app.add_flag("--offset-free", f.offset_free,
               "the offset-free outer loop: the MPC cancels an estimated constant horizontal "
               "acceleration disturbance (controller.offset_free.enabled, docs/offset-free.md)");
  app.add_option("--plant", f.plant,
                 "the true vehicle: own (the harness's plant, CVODE) or mujoco (the MJCF model of "
                 "--model, stepped by MuJoCo; needs a build with SMCMPC_WITH_MUJOCO). The "
                 "controller's model is then the airframe derived from the file unless a "
                 "scenario gives one (docs/mujoco.md)")
      ->check(CLI::IsMember({"own", "mujoco"}))
      ->capture_default_str();
  app.add_option("--model", f.model,
                 "with --plant mujoco: the MJCF file (scenario key plant.mujoco_model)");
  app.add_flag("--feedforward", f.feedforward,
               "the path's acceleration as the MPC's input reference "
               "(controller.acceleration_feedforward, docs/mpc.md)");
  app.add_option("--rtol", f.rtol, "CVODE relative tolerance, default 1e-6")
      ->check(number_check(false));
  app.add_option("--atol", f.atol, "CVODE absolute tolerance (every state), default 1e-9")
      ->check(number_check(false));
  app.add_option("--integrator", f.integrator_name,
                 "cvode-adams (default: Adams + fixed point), cvode-bdf (BDF + dense Newton), "
                 "arkode-erk (ARKODE's adaptive explicit Runge-Kutta, see --erk-method) or rk4 "
                 "(fixed step, see --rk4-step)")
      ->check(CLI::IsMember({"cvode-adams", "cvode-bdf", "arkode-erk", "rk4"}));
  app.add_option("--erk-method", f.erk_method,
                 "ARKODE's Butcher table for --integrator arkode-erk, by its ARKODE name, "
                 "default " +
                     IntegratorSettings{}.erk_method)
      ->check(CLI::IsMember(erk_methods()));
  app.add_option("--max-steps", f.max_steps,
                 "CVODE's internal step limit per tick (mxstep), default 20000")
      ->check(CLI::Range(1L, 100000000L));
  app.add_option("--max-order", f.max_order, "CVODE's largest order (0: its default)")
      ->check(CLI::Range(0, 12));
  app.add_option("--rk4-step", f.rk4_step, "RK4 step bound [s], default 1e-4")
      ->check(number_check(false));
  app.add_flag("--restart-at-input-jumps", f.restart_each,
               "CVodeReInit at every tick (sampled) or outer step (continuous), not only at the "
               "trajectory's breakpoints and the disturbance onset");
  app.add_flag("--no-jump-refresh", f.keep_derivative,
               "CVODE keeps the old input's derivative in its history at every jump of the held "
               "input instead of replacing it by the new one (more steps, the same accuracy; "
               "for comparison, docs/sim.md)");
  app.add_flag("--sundials-vector-kernels", f.library_kernels,
               "CVODE with libsundials' own serial vector kernels rather than the inlined ones "
               "(same arithmetic, slower; for comparison)");
  app.add_option("--out", f.out_dir,
                 "folder for <case>.csv (or .npy, see --format) and <case>.json (created if "
                 "missing); without it nothing is written");
  app.add_option("--format", f.format,
                 "the tick log's format: csv (<case>.csv, text) or npy (<case>.npy, NumPy's "
                 "binary format: a structured array of float64 columns with the CSV's names, "
                 "numpy.load() reads it; status as its numeric code)")
      ->check(CLI::IsMember({"csv", "npy"}))
      ->capture_default_str();
  app.add_option("--log-every", f.log_every, "write every n-th tick to the log, default 1")
      ->check(CLI::Range(1, 1000000));
  app.add_flag("--quiet", f.quiet, "no progress line");
  app.add_flag("--profile", f.profile,
               "time the controller, the integrator and the logging separately (printed and in "
               "the JSON's time_breakdown_s): six clock reads a tick, about +10 % CPU on a CVODE "
               "run and +25 % on RK4 at 1 ms");
}

/// --plant / --model: the MJCF file's absolute path for --plant mujoco, "" for the own plant;
/// throws naming the flag when one comes without the other.
std::string mujoco_model_flag(const RawFlags& f) {
  if (f.plant == "mujoco") {
    if (f.model.empty()) throw std::invalid_argument("--plant mujoco needs --model FILE.xml");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(f.model, ec)) {
      throw std::invalid_argument("--model: " + f.model + " is not a file");
    }
    return std::filesystem::absolute(f.model).string();
  }
  if (!f.model.empty()) throw std::invalid_argument("--model needs --plant mujoco");
  return std::string();
}

/// Applies the parsed flags to the preset; throws (ConfigError, std::invalid_argument) naming
/// the bad value.
void apply(const RawFlags& f, FlyOptions& o) {
  if (!parse_paper_case(f.case_name, o.paper_case)) {
    throw std::invalid_argument("--case: unknown case " + f.case_name);
  }
  if (!parse_preset(f.preset_name, o.preset)) {
    throw std::invalid_argument("--preset: unknown preset " + f.preset_name);
  }
  o.setup = make_setup(o.preset);
  ControllerConfigD& cfg = o.setup.cfg;
  if (f.inner_rate) set_inner_rate(cfg, *f.inner_rate);
  if (f.outer_rate) {
    cfg.outer_rate_hz = *f.outer_rate;
    cfg.mpc.dt_s = 1.0 / *f.outer_rate;  // the MPC's model step is its sample time
  }
  const double ratio = cfg.inner_rate_hz / cfg.outer_rate_hz;
  if (!(ratio >= 1.0 && ratio < 1e9) || std::abs(ratio - std::round(ratio)) > 1e-9) {
    throw std::invalid_argument("--inner-rate / --outer-rate must be a whole number >= 1, got " +
                                fmt_g(ratio));
  }
  if (!f.inner_name.empty()) {
    set_inner_mode(o.setup,
                   f.inner_name == "sampled" ? InnerMode::kSampled : InnerMode::kContinuous);
  }
  if (f.jr) cfg.quad.Jr_kgm2 = *f.jr;
  if (f.offset_free) cfg.offset_free.enabled = true;
  if (f.feedforward) cfg.acceleration_feedforward = true;
  o.mujoco_model = mujoco_model_flag(f);
  IntegratorSettings& integ = o.settings.integrator;
  if (f.rtol) integ.rtol = *f.rtol;
  if (f.atol) integ.atol = *f.atol;
  if (f.rk4_step) integ.rk4_step_s = *f.rk4_step;
  integ.max_order = f.max_order;
  integ.fast_vector_kernels = !f.library_kernels;
  integ.refresh_at_input_jumps = !f.keep_derivative;
  if (f.max_steps > 0) integ.max_steps = f.max_steps;
  if (!f.integrator_name.empty() && !parse_integrator_kind(f.integrator_name, integ.kind)) {
    throw std::invalid_argument("--integrator: unknown integrator " + f.integrator_name);
  }
  if (!f.erk_method.empty()) integ.erk_method = f.erk_method;
  o.settings.inner_mode = o.setup.inner_mode;
  o.settings.restart_on_input_jumps = f.restart_each;
  o.settings.duration_s = f.duration ? *f.duration : paper_case(o.paper_case).duration_s;
  // Bounded work: a duration whose tick count overflows a long is a usage error, not a hang.
  const double ticks = o.settings.duration_s * cfg.inner_rate_hz;
  if (!(ticks < 1e12)) {
    throw std::invalid_argument("--duration x --inner-rate is " + fmt_g(ticks) +
                                " ticks; at most 1e12");
  }
  o.settings.profile = f.profile;
  throw_if_invalid(o.settings.check());
  o.disturbance = !f.no_disturbance;
  o.quiet = f.quiet;
  o.out_dir = f.out_dir;
  o.log_every = f.log_every;
  if (!parse_log_format(f.format, o.log_format)) {
    throw std::invalid_argument("--format: unknown format " + f.format);
  }
  ControllerD probe(cfg);  // rejects bad values now, with the field's name
  (void)probe;
}

/// --scenario: the file with the explicit flags applied as a merge patch of the document.
void apply_scenario(const RawFlags& f, const CLI::App& app, FlyOptions& o) {
  using nlohmann::json;
  if (app.count("--case") > 0) {
    throw std::invalid_argument("--case and --scenario: give one (the scenario has a trajectory)");
  }
  json patch = json::object();
  auto given = [&app](const char* flag) { return app.count(flag) > 0; };
  if (given("--preset")) patch["controller"]["preset"] = f.preset_name;
  if (given("--inner")) patch["sim"]["inner_mode"] = f.inner_name;
  if (f.inner_rate) patch["controller"]["inner_rate_hz"] = *f.inner_rate;
  if (f.outer_rate) patch["controller"]["outer_rate_hz"] = *f.outer_rate;
  if (f.duration) patch["sim"]["duration_s"] = *f.duration;
  if (f.offset_free) patch["controller"]["offset_free"]["enabled"] = true;
  if (f.feedforward) patch["controller"]["acceleration_feedforward"] = true;
  const std::string model = mujoco_model_flag(f);
  if (!model.empty()) patch["plant"]["mujoco_model"] = model;
  if (f.jr) {
    patch["airframe"]["Jr_kgm2"] = *f.jr;
    patch["plant"]["Jr_kgm2"] = *f.jr;
  }
  json& integ = patch["sim"]["integrator"];
  integ = json::object();
  if (f.rtol) integ["rtol"] = *f.rtol;
  if (f.atol) integ["atol"] = *f.atol;
  if (f.rk4_step) integ["rk4_step_s"] = *f.rk4_step;
  if (given("--max-order")) integ["max_order"] = f.max_order;
  if (f.library_kernels) integ["fast_vector_kernels"] = false;
  if (f.keep_derivative) integ["refresh_at_input_jumps"] = false;
  if (f.max_steps > 0) integ["max_steps"] = f.max_steps;
  if (!f.integrator_name.empty()) integ["kind"] = f.integrator_name;
  if (!f.erk_method.empty()) integ["erk_method"] = f.erk_method;
  if (integ.empty()) patch["sim"].erase("integrator");
  if (patch["sim"].empty()) patch.erase("sim");
  if (f.restart_each) patch["sim"]["restart_on_input_jumps"] = true;
  if (f.no_disturbance) {
    const json doc = read_scenario_json(f.scenario);
    const auto d = doc.is_object() ? doc.find("disturbance") : doc.end();
    if (doc.is_object() && d != doc.end() && d->is_object()) {
      // Keep the wind; drop what only the other types have.
      patch["disturbance"] = {
          {"type", "none"}, {"onset_s", nullptr}, {"force_N", nullptr}, {"torque_Nm", nullptr}};
    } else {
      patch["disturbance"] = "none";
    }
  }
  auto sc = std::make_shared<Scenario>(load_scenario(f.scenario, patch));
  o.scenario_path = f.scenario;
  o.scenario_patch = patch;
  o.mujoco_model = sc->mujoco_model;
  o.paper_case = sc->paper_case.value_or(PaperCase::kHelix);
  parse_preset(sc->preset, o.preset);
  o.setup = FlightSetup{sc->cfg, sc->inner_mode};
  o.settings = sc->settings;
  o.settings.profile = f.profile;
  o.disturbance = dynamic_cast<const NoDisturbance<double>*>(sc->disturbance.get()) == nullptr;
  o.scenario = std::move(sc);
  o.quiet = f.quiet;
  o.out_dir = f.out_dir;
  o.log_every = f.log_every;
  if (!parse_log_format(f.format, o.log_format)) {
    throw std::invalid_argument("--format: unknown format " + f.format);
  }
}

}  // namespace

FlyParse parse_fly_args(int argc, const char* const* argv, FlyOptions& out) noexcept {
  try {
    CLI::App app{
        "Fly one of the paper's two cases (--case) or a scenario file (--scenario) with the "
        "integrated SMC-MPC controller (inner SMC, outer MPC) on a CVODE-integrated 12-state "
        "plant. Prints the IAE table (beside the paper's for its cases); with --out writes "
        "<case>.csv (one row per inner tick) and <case>.json (summary). Exit codes: 0 ok, 1 the "
        "run failed, 2 bad flags or values or an output "
        "folder that cannot be written, 130 interrupted (SIGINT; the log is flushed).",
        "smcmpc-fly"};
    RawFlags flags;
    add_flags(app, flags);
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
      return FlyParse{false, kFlyOk, app.help()};
    } catch (const CLI::CallForAllHelp&) {
      return FlyParse{false, kFlyOk, app.help("", CLI::AppFormatMode::All)};
    } catch (const CLI::ParseError& e) {
      return usage(e.what());
    }
    FlyOptions parsed;
    if (!flags.scenario.empty()) {
      try {
        apply_scenario(flags, app, parsed);
      } catch (const ScenarioError& e) {
        return FlyParse{false, kFlyUsage, "smcmpc-fly: " + one_line(e.what())};
      }
    } else {
      apply(flags, parsed);
    }
    out = std::move(parsed);
    return FlyParse{true, kFlyOk, std::string()};
  } catch (const std::exception& e) {
    return usage(e.what());
  } catch (...) {
    return usage("unexpected error while reading the arguments");
  }
}

}  // namespace smcmpc::sim
