// Scenario files: parser and validation (see scenario.hpp; the schema is docs/scenarios.md).
// The sections' readers are in controller_sections.cpp and flight_sections.cpp.
#include "sim/scenario/scenario.hpp"

#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <vector>

#include "sim/scenario/airframe_file.hpp"
#include "sim/scenario/sections.hpp"

namespace smcmpc::sim {

using namespace scenario_detail;  // NOLINT(google-build-using-namespace): the file's own readers

namespace {
/// Arrays and objects nested deeper than this are refused before anything reads the document:
/// nlohmann::json's copy, dump() and comparison recurse once per level, so a document nested
/// 100,000 deep overflowed the stack (issue 26). No scenario key needs more than 6 levels.
constexpr std::size_t kMaxDepth = 64;

/// Throws for the first array or object nested more than kMaxDepth levels deep (the document
/// itself is level 1), naming its path. Walks with its own stack: no recursion.
void check_depth(const json& doc) {
  struct Level {
    const json* v;
    json::const_iterator it;  // the child being looked at
    std::size_t index;        // its index, in an array
  };
  if (!doc.is_structured()) return;
  std::vector<Level> stack{{&doc, doc.cbegin(), 0}};
  while (!stack.empty()) {
    Level& l = stack.back();
    if (l.it == l.v->cend()) {
      stack.pop_back();
      if (!stack.empty()) ++stack.back().it, ++stack.back().index;
      continue;
    }
    const json& child = *l.it;
    if (!child.is_structured()) {
      ++l.it, ++l.index;
      continue;
    }
    if (stack.size() >= kMaxDepth) {
      std::string path = "scenario";
      for (const Level& p : stack) {
        path += p.v->is_object() ? "." + p.it.key() : "[" + std::to_string(p.index) + "]";
      }
      fail(path, "nested too deep: arrays and objects at most " + std::to_string(kMaxDepth) +
                     " levels deep");
    }
    stack.push_back({&child, child.cbegin(), 0});
  }
}

}  // namespace

Scenario parse_scenario(const nlohmann::json& doc, const std::string& base_dir) {
  check_depth(doc);  // first: copying or quoting a deeper value could overflow the stack
  Scenario s;
  s.document = doc;
  Obj top(doc, "scenario");
  top.skip("sweep");  // H-sweep's: read by smcmpc-sweep, accepted here
  top.string("name", s.name);
  if (s.name.empty()) s.name = "scenario";

  // The controller's model: QuadParams fields (the + or X frame of rotor_layout), or a whole
  // airframe (an airframe file's name, or its object inline with "rotors").
  QuadParams<double> airframe = QuadParams<double>::paper();
  std::optional<Airframe<double>> full_airframe;
  if (const json* aj = top.get("airframe")) {
    if (aj->is_string() || (aj->is_object() && aj->contains("rotors"))) {
      full_airframe = airframe_from_scenario(*aj, "scenario.airframe", base_dir);
      airframe = full_airframe->model();
    } else {
      Obj o(*aj, "scenario.airframe");
      read_quad(o, airframe);
      o.finish();
    }
  }
  throw_issues(airframe.check("airframe"), {{"airframe", "scenario.airframe"}});

  // The controller: preset (on the airframe and rates), design, then explicit overrides.
  std::string preset_name = "digital";
  FlightSetup setup = make_setup(Preset::kDigital);
  const json* cj = top.get("controller");
  std::optional<Obj> co;
  if (cj != nullptr) co.emplace(*cj, "scenario.controller");
  Preset preset = Preset::kDigital;
  if (co) {
    if (co->string("preset", preset_name) && !parse_preset(preset_name, preset)) {
      fail(co->at("preset") + " = \"" + preset_name + "\"",
           "unknown value (one of digital, paper, paper-sampled, agile, flight)");
    }
    if (preset_name == "plain-sampled" || preset_name == "plain") preset_name = "paper-sampled";
  }
  std::optional<SensorNoise<double>> design_noise;
  if (co) {
    co->object("noise", [&](Obj& o) {
      SensorNoise<double> n;
      read_noise(o, n);
      throw_issues(n.check(o.path()), {});
      design_noise = n;
    });
    if (design_noise && preset != Preset::kDigital && preset != Preset::kFlight) {
      fail(co->at("noise"),
           "only with preset digital (digital(noise)) or flight (flight(noise)), not " +
               preset_name);
    }
  }
  // The preset's design (design.hpp) at the scenario's airframe, rates and noise, built as
  // ControllerConfig's factories build it on the paper's. An airframe's presets: its mixer,
  // its limits; paper() keeps the clipping of Eq. (37), every other preset desaturates.
  ControllerDesign<double> design = design_of(preset);
  design.quad = airframe;
  if (full_airframe) design.airframe = *full_airframe;
  if (co) {
    const json* ir = co->get("inner_rate_hz");
    if (ir != nullptr) design.inner_rate_hz = Obj::as_number(*ir, co->at("inner_rate_hz"));
    const json* orate = co->get("outer_rate_hz");
    if (orate != nullptr) design.outer_rate_hz = Obj::as_number(*orate, co->at("outer_rate_hz"));
    // The rotors' time constant the envelope design allows for ((E6'); default: the
    // airframe's, or none).
    const json* tau = co->get("rotor_time_constant_s");
    if (tau != nullptr) {
      design.rotor_time_constant_s = Obj::as_number(*tau, co->at("rotor_time_constant_s"));
    }
  }
  if (design_noise) design.noise = *design_noise;
  throw_issues(design.check(), {{"design", "scenario.controller"}});
  setup = make_setup(preset, design);
  ControllerConfigD& cfg = setup.cfg;
  if (co) {
    co->object("smc", [&](Obj& o) { read_smc(o, cfg.smc); });
    co->object("smc_options", [&](Obj& o) { read_smc_options(o, cfg.smc_options); });
    co->object("mpc", [&](Obj& o) { read_mpc(o, cfg.mpc); });
    co->object("mpc_options", [&](Obj& o) { read_mpc_options(o, cfg.mpc_options); });
    co->object("measurement_filter", [&](Obj& o) { read_filter(o, cfg.measurement_filter); });
    co->choice<RotorLayout>("rotor_layout", cfg.rotor_layout,
                            {{"plus", RotorLayout::kPlus},
                             {"x", RotorLayout::kX},
                             {"airframe", RotorLayout::kAirframe}});
    if (cfg.rotor_layout == RotorLayout::kAirframe && !full_airframe) {
      fail(co->at("rotor_layout") + " = \"airframe\"",
           "needs scenario.airframe to be an airframe (a file name, or an object with rotors)");
    }
    co->choice<MixerMode>("mixer_mode", cfg.mixer_mode,
                          {{"clip", MixerMode::kClip}, {"desaturate", MixerMode::kDesaturate}});
    co->object("envelope", [&](Obj& o) {
      o.boolean("enabled", cfg.envelope.enabled);
      o.number("thrust_reserve", cfg.envelope.thrust_reserve);
      o.number("max_tilt_rad", cfg.envelope.max_tilt_rad);
      o.number("min_axis_share", cfg.envelope.min_axis_share);
      o.number("min_half_width", cfg.envelope.min_half_width);
    });
    co->object("offset_free", [&](Obj& o) {
      o.boolean("enabled", cfg.offset_free.enabled);
      o.number("time_constant_s", cfg.offset_free.time_constant_s);
      o.number("bound_fraction", cfg.offset_free.bound_fraction);
      o.boolean("altitude", cfg.offset_free.altitude);
      o.boolean("attitude", cfg.offset_free.attitude);
      o.number("attitude_time_constant_s", cfg.offset_free.attitude_time_constant_s);
    });
    co->choice<AttitudeMode>(
        "attitude_mode", cfg.attitude_mode,
        {{"exact", AttitudeMode::kExact}, {"paper_sign_rule", AttitudeMode::kPaperSignRule}});
    co->choice<ReferenceRates>("reference_rates", cfg.reference_rates,
                               {{"zero", ReferenceRates::kZero},
                                {"from_plan", ReferenceRates::kFromPlan},
                                {"from_yaw", ReferenceRates::kFromYaw}});
    co->boolean("allow_mpc_dt_mismatch", cfg.allow_mpc_dt_mismatch);
    co->boolean("acceleration_feedforward", cfg.acceleration_feedforward);
    co->number("feedforward_lead_s", cfg.feedforward_lead_s);
    co->finish();
  }
  s.preset = preset_name;

  // The true vehicle: the airframe, then the plant's overrides and its own fields.
  s.vehicle = VehicleParams::ideal(airframe);
  top.object("plant", [&](Obj& o) {
    // A MuJoCo model as the true vehicle (docs/mujoco.md): the file is the vehicle, so the
    // plant's own fields (and a wind, below) do not apply.
    if (o.string("mujoco_model", s.mujoco_model)) {
      const std::filesystem::path f(s.mujoco_model);
      s.mujoco_model = (f.is_absolute() ? f : std::filesystem::path(base_dir) / f).string();
      std::error_code ec;
      if (!std::filesystem::is_regular_file(s.mujoco_model, ec)) {
        fail(o.at("mujoco_model"), "cannot be read: " + s.mujoco_model + " is not a file");
      }
      for (const auto& kv : doc.at("plant").items()) {
        const std::string& k = kv.key();
        if (k != "mujoco_model" && k != "seed" && k != "mass_kg" && k != "Ixx_kgm2" &&
            k != "Iyy_kgm2" && k != "Izz_kgm2") {
          fail(o.at(k),
               "not with scenario.plant.mujoco_model: the true vehicle is the MuJoCo model's "
               "(a study may set mass_kg and Ixx/Iyy/Izz_kgm2, through the model's fields)");
        }
      }
    }
    // The plant's own airframe (else the controller's, with the mass and moments below).
    if (const json* pa = o.get("airframe")) {
      s.vehicle.airframe = airframe_from_scenario(*pa, o.at("airframe"), base_dir);
      s.vehicle.quad = s.vehicle.airframe->model();
      for (const char* key : {"b_Ns2", "d_f_Nms2", "l_m", "Jr_kgm2"}) {
        if (o.has(key)) {
          fail(o.at(key),
               "not with scenario.plant.airframe: its rotors have their own (mass_kg, "
               "I.._kgm2 and g_m_s2 still apply)");
        }
      }
    }
    read_quad(o, s.vehicle.quad);
    if (s.vehicle.airframe) {
      // mass, principal moments and g onto the plant's airframe (a sweep varies them there too).
      s.vehicle.airframe = with_mass_and_moments(*s.vehicle.airframe, s.vehicle.quad);
    }
    o.number("rotor_time_constant_s", s.vehicle.rotor_time_constant_s);
    o.number("rotor_speed_max_rad_s", s.vehicle.rotor_speed_max_rad_s);
    o.object("noise", [&](Obj& n) { read_noise(n, s.vehicle.noise); });
    o.integer("measurement_delay_ticks", s.vehicle.measurement_delay_ticks);
    RotorLayout layout = RotorLayout::kPlus;
    const bool has_layout = o.has("rotor_layout");
    o.choice<RotorLayout>("rotor_layout", layout,
                          {{"plus", RotorLayout::kPlus}, {"x", RotorLayout::kX}});
    if (has_layout) s.vehicle.rotor_layout = layout;
    const json* seed = o.get("seed");
    if (seed != nullptr) {
      if (!seed->is_number_unsigned()) wrong_type(o.at("seed"), "an integer >= 0", *seed);
      s.vehicle.seed = seed->get<std::uint64_t>();
    }
  });

  // Trajectory (required) and disturbance (default: the paper's).
  const json* tj = top.get("trajectory");
  if (tj == nullptr) fail("scenario.trajectory", "missing");
  {
    Obj o(*tj, "scenario.trajectory");
    read_trajectory(o, s, base_dir);
    o.finish();
  }
  s.disturbance = std::make_shared<PaperDisturbance<double>>();
  if (const json* dj = top.get("disturbance")) read_disturbance(*dj, "scenario.disturbance", s);

  // Simulator settings.
  s.settings.inner_mode = setup.inner_mode;
  s.settings.duration_s = s.paper_case ? paper_case(*s.paper_case).duration_s : 0.0;
  bool has_duration = s.paper_case.has_value();
  top.object("sim", [&](Obj& o) {
    has_duration = has_duration || o.has("duration_s");
    o.number("duration_s", s.settings.duration_s);
    InnerMode mode = setup.inner_mode;
    o.choice<InnerMode>("inner_mode", mode,
                        {{"sampled", InnerMode::kSampled}, {"continuous", InnerMode::kContinuous}});
    if (mode != setup.inner_mode) set_inner_mode(setup, mode);
    s.settings.inner_mode = setup.inner_mode;
    o.object("integrator", [&](Obj& i) {
      IntegratorSettings& in = s.settings.integrator;
      std::string kind;
      if (i.string("kind", kind) && !parse_integrator_kind(kind, in.kind)) {
        fail(i.at("kind") + " = \"" + kind + "\"",
             "unknown value (one of cvode-adams, cvode-bdf, rk4, arkode-erk)");
      }
      i.number("rtol", in.rtol);
      i.number("atol", in.atol);
      i.integer("max_steps", in.max_steps);
      i.integer("fixed_point_accel", in.fixed_point_accel);
      i.number("rk4_step_s", in.rk4_step_s);
      i.number("initial_step_s", in.initial_step_s);
      i.integer("max_order", in.max_order);
      i.boolean("fast_vector_kernels", in.fast_vector_kernels);
      i.boolean("refresh_at_input_jumps", in.refresh_at_input_jumps);
      i.string("erk_method", in.erk_method);
    });
    if (const json* x0 = o.get("x0")) read_x0(*x0, o.at("x0"), s.settings.x0);
    o.number("divergence_limit_m", s.settings.divergence_limit_m);
    o.boolean("restart_on_input_jumps", s.settings.restart_on_input_jumps);
  });
  if (!has_duration) {
    fail("scenario.sim.duration_s", "missing (required unless the trajectory is a paper case)");
  }
  if (!s.mujoco_model.empty()) {
    if (s.vehicle.wind.has_gusts()) {
      fail("scenario.disturbance.wind.gust_sigma_m_s2",
           "not with scenario.plant.mujoco_model (its constant wind is applied as a force; "
           "gusts are the harness's own model)");
    }
    // The study's vehicle through MuJoCo's model fields (MujocoPlantOptions).
    const json& pj = doc.at("plant");
    if (pj.contains("mass_kg")) s.mujoco_mass_kg = s.vehicle.quad.mass_kg;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.mujoco_inertia_diag_kgm2 =
        Vec3<double>(pj.contains("Ixx_kgm2") ? s.vehicle.quad.Ixx_kgm2 : nan,
                     pj.contains("Iyy_kgm2") ? s.vehicle.quad.Iyy_kgm2 : nan,
                     pj.contains("Izz_kgm2") ? s.vehicle.quad.Izz_kgm2 : nan);
  }
  top.finish();
  s.cfg = setup.cfg;
  s.inner_mode = setup.inner_mode;

  // The library's own checks, renamed into the scenario's paths.
  throw_issues(ControllerD::check(s.cfg), {{"controller.quad.", "scenario.airframe."},
                                           {"controller.", "scenario.controller."}});
  throw_issues(s.vehicle.check("plant"),
               {{"plant.wind.", "scenario.disturbance.wind."}, {"plant.", "scenario.plant."}});
  throw_issues(check_vehicle_for_mode(s.vehicle, s.inner_mode), {{"plant.", "scenario.plant."}});
  // The true airframe as flown: the plant's, or the controller's with the plant's mass and
  // moments (a heavier plant may not hover on the same rotors): refused here, not at the flight.
  if (const auto ta = Vehicle::true_airframe(s.vehicle, s.cfg.rotor_layout, &s.cfg.airframe)) {
    throw_issues(ta->check("plant.airframe"), {{"plant.airframe", "scenario.plant.airframe"}});
  }
  throw_issues(s.settings.check("sim"), {{"sim.", "scenario.sim."}});
  const double ticks = s.settings.duration_s * s.cfg.inner_rate_hz;
  if (!(ticks < 1e12)) {
    fail("scenario.sim.duration_s",
         "duration x inner rate is " + detail::fmt(ticks) + " ticks; at most 1e12");
  }
  return s;
}

nlohmann::json read_scenario_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path, path + ": cannot be read");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw ScenarioError(path, path + ": not valid JSON: " + e.what());
  }
}

Scenario load_scenario(const std::string& path, const nlohmann::json& patch) {
  json doc = read_scenario_json(path);
  if (!patch.is_null() && doc.is_object()) doc.merge_patch(patch);
  const std::filesystem::path fp(path);
  Scenario s = parse_scenario(doc, fp.has_parent_path() ? fp.parent_path().string() : ".");
  if (!doc.contains("name")) s.name = fp.stem().string();
  return s;
}

Scenario load_scenario(const std::string& path) { return load_scenario(path, json()); }

RunResult fly(const Scenario& s, TickObserver* observer) {
  if (!s.mujoco_model.empty()) {
    throw ScenarioError("scenario.plant.mujoco_model",
                        "scenario.plant.mujoco_model: sim::fly() flies the harness's own plant; a "
                        "MuJoCo model flies with mujoco::simulate() (docs/mujoco.md)");
  }
  return simulate(s.cfg, s.vehicle, *s.trajectory, *s.disturbance, s.settings, observer);
}

}  // namespace smcmpc::sim
