// Tests for src/sim/scenario/scenario.hpp: the issue's example (the plant, not the model, carries
// the mass change, and its IAE differs from the nominal run), the paper cases as files against the
// harness's own setup (same configuration, same IAE to the last bit), every kind of bad input
// (unknown key at the top and nested, wrong type, bad value per section) as a ScenarioError
// naming its JSON path, the trajectory and disturbance types, merge patches and relative CSV
// paths, a document nested deeper than 64 levels (issue 26), and that every example file in
// examples/scenarios/ parses.
#include "sim/scenario/scenario.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sim/trajectories/paths.hpp"

#ifndef SMCMPC_SOURCE_DIR
#error "SMCMPC_SOURCE_DIR must be defined by the build"
#endif

namespace smcmpc::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kExamples = fs::path(SMCMPC_SOURCE_DIR) / "examples" / "scenarios";
const std::string kMujocoPaper =
    (fs::path(SMCMPC_SOURCE_DIR) / "examples" / "mujoco" / "paper.xml").string();

/// The issue's example, verbatim.
const char* const kIssueExample =
    R"({"trajectory": {"type": "paper", "case": "waypoints"}, "controller": {"preset": )"
    R"("digital"}, "plant": {"mass_kg": 0.888}, "sim": {"duration_s": 20}})";

TEST(Scenario, IssueExampleChangesThePlantNotTheModel) {
  const Scenario s = parse_scenario(json::parse(kIssueExample));
  EXPECT_EQ(s.cfg.quad.mass_kg, 0.74);  // the controller's model: the paper's airframe
  EXPECT_EQ(s.vehicle.quad.mass_kg, 0.888);
  EXPECT_EQ(s.vehicle.quad.Ixx_kgm2, s.cfg.quad.Ixx_kgm2);  // the rest from the airframe
  EXPECT_EQ(s.vehicle.quad.Jr_kgm2, s.cfg.quad.Jr_kgm2);
  EXPECT_EQ(s.settings.duration_s, 20.0);
  EXPECT_EQ(s.preset, "digital");
  EXPECT_EQ(s.inner_mode, InnerMode::kSampled);
  ASSERT_TRUE(s.paper_case.has_value());
  EXPECT_EQ(*s.paper_case, PaperCase::kWaypoints);
  EXPECT_EQ(s.trajectory->breakpoint_count(), 4);
  EXPECT_EQ(s.disturbance->discontinuity_count(), 1);  // the paper's, by default
  EXPECT_EQ(s.name, "scenario");
  // The airframe key, by contrast, changes the model and (through it) the plant.
  const Scenario a = parse_scenario(json::parse(
      R"({"trajectory": {"type": "paper", "case": "helix"}, "airframe": {"mass_kg": 0.888}})"));
  EXPECT_EQ(a.cfg.quad.mass_kg, 0.888);
  EXPECT_EQ(a.vehicle.quad.mass_kg, 0.888);
  EXPECT_EQ(a.settings.duration_s, 60.0);  // the paper case's length (ERRATA E6)
}

TEST(Scenario, IssueExampleFliesAndDiffersFromNominal) {
  const Scenario heavy = parse_scenario(json::parse(kIssueExample));
  json nominal_doc = json::parse(kIssueExample);
  nominal_doc.erase("plant");
  const Scenario nominal = parse_scenario(nominal_doc);
  const RunResult rh = fly(heavy), rn = fly(nominal);
  ASSERT_TRUE(rh.ok) << rh.error;
  ASSERT_TRUE(rn.ok) << rn.error;
  EXPECT_NEAR(rh.stats.sim_time_s, 20.0, 1e-9);
  // A 20 % heavier vehicle than the model: z sags under the fixed-thrust model (ERRATA E7),
  // so the z IAE grows; x and y change too.
  EXPECT_GT(rh.iae[2], 1.05 * rn.iae[2]) << rh.iae[2] << " vs " << rn.iae[2];
  for (int i = 0; i < 3; ++i) EXPECT_NE(rh.iae[i], rn.iae[i]) << kIaeNames[i];
  std::cout << "mass +20 %: IAE z " << rh.iae[2] << " (nominal " << rn.iae[2] << "), x "
            << rh.iae[0] << " (" << rn.iae[0] << ")\n";
}

// The paper cases as files are the harness's --case setup: same configuration, same IAE.
TEST(Scenario, PaperCaseFilesAreTheCaseSetupToTheLastBit) {
  for (const char* name : {"helix", "waypoints"}) {
    Scenario s = load_scenario((kExamples / (std::string(name) + ".json")).string());
    EXPECT_EQ(s.name, name);
    PaperCase pc;
    ASSERT_TRUE(parse_paper_case(name, pc));
    ASSERT_TRUE(s.paper_case.has_value());
    EXPECT_EQ(*s.paper_case, pc);
    EXPECT_EQ(s.settings.duration_s, paper_case(pc).duration_s);
    const FlightSetup setup = make_setup(Preset::kDigital);
    EXPECT_EQ(s.inner_mode, setup.inner_mode);
    EXPECT_EQ(s.cfg.smc_options.period_s, setup.cfg.smc_options.period_s);
    EXPECT_EQ(s.cfg.smc_options.size_band_from_period, setup.cfg.smc_options.size_band_from_period);
    EXPECT_EQ(s.cfg.attitude_mode, setup.cfg.attitude_mode);
    EXPECT_EQ(s.cfg.mpc.Q, setup.cfg.mpc.Q);
    EXPECT_EQ(s.cfg.mpc.u_max, setup.cfg.mpc.u_max);
    EXPECT_EQ(s.cfg.smc.mu, setup.cfg.smc.mu);
    EXPECT_EQ(s.settings.x0, paper_initial_state());
    EXPECT_TRUE(s.vehicle.adds_nothing());
    // 5 s of the helix, 20 s of the waypoints (through the 4 pi and 20 s breakpoints and the
    // disturbance onset): the same IAE, bit for bit, as simulate() on the case's own trajectory
    // and disturbance. (The whole runs: smcmpc-fly --case vs --scenario, docs/scenarios.md.)
    const double length_s = pc == PaperCase::kHelix ? 5.0 : 20.0;
    s.settings.duration_s = length_s;
    SimSettings settings;
    settings.duration_s = length_s;
    settings.inner_mode = setup.inner_mode;
    const RunResult a = fly(s);
    const RunResult b =
        simulate(setup.cfg, *make_trajectory(pc), PaperDisturbance<double>(), settings);
    ASSERT_TRUE(a.ok && b.ok) << a.error << b.error;
    for (int i = 0; i < 6; ++i) EXPECT_EQ(a.iae[i], b.iae[i]) << name << " " << kIaeNames[i];
  }
}

/// The error of parsing `doc` (empty if it parsed).
ScenarioError error_of(const std::string& doc) {
  try {
    parse_scenario(json::parse(doc));
  } catch (const ScenarioError& e) {
    return e;
  }
  return ScenarioError("", "");
}

TEST(Scenario, BadInputIsAnErrorNamingItsPath) {
  struct Bad {
    std::string doc;   // inside {"trajectory": {paper helix}, ...}
    std::string path;  // ScenarioError::path
    std::string says;  // a fragment of what()
  };
  const std::string t = R"("trajectory": {"type": "paper", "case": "helix"})";
  const std::vector<Bad> cases = {
      // unknown keys, at the top and nested at every depth
      {t + R"(, "plnt": {})", "scenario.plnt", "scenario.plnt: unknown key"},
      {t + R"(, "controller": {"smc": {"muu": 3}})", "scenario.controller.smc.muu",
       "scenario.controller.smc.muu: unknown key"},
      {t + R"(, "controller": {"mpc_options": {"dare": {"tol2": 1}}})",
       "scenario.controller.mpc_options.dare.tol2", "unknown key"},
      {t + R"(, "plant": {"noise": {"pos": 1}})", "scenario.plant.noise.pos", "unknown key"},
      {t + R"(, "sim": {"integrator": {"rtl": 1}})", "scenario.sim.integrator.rtl", "unknown key"},
      {R"("trajectory": {"type": "paper", "case": "helix", "radius": 2})",
       "scenario.trajectory.radius", "unknown key"},
      {R"("trajectory": {"type": "waypoints", "points": [{"t_s": 0, "pos_m": [0,0,0], "v": 1}]})",
       "scenario.trajectory.points[0].v", "unknown key"},
      {t + R"(, "disturbance": {"type": "paper", "wind": {"gusts": 1}})",
       "scenario.disturbance.wind.gusts", "unknown key"},
      // wrong types
      {t + R"(, "sim": {"duration_s": "abc"})", "scenario.sim.duration_s",
       R"(scenario.sim.duration_s: expected a number, got "abc")"},
      {t + R"(, "plant": {"mass_kg": true})", "scenario.plant.mass_kg", "expected a number"},
      {t + R"(, "plant": {"measurement_delay_ticks": 1.5})",
       "scenario.plant.measurement_delay_ticks", "expected an integer"},
      {t + R"(, "plant": {"seed": -1})", "scenario.plant.seed", "expected an integer >= 0"},
      {t + R"(, "controller": {"mpc": {"Q": [1, 2, 3, 4]}})", "scenario.controller.mpc.Q[0]",
       "expected an array of 4 numbers"},
      {t + R"(, "controller": {"smc_options": {"allow_unstable_sampling": 1}})",
       "scenario.controller.smc_options.allow_unstable_sampling", "expected true or false"},
      {t + R"(, "sim": {"x0": [1, 2, 3]})", "scenario.sim.x0", "expected an array of 12"},
      {t + R"(, "controller": "digital")", "scenario.controller", "expected an object"},
      {R"("trajectory": "helix")", "scenario.trajectory", "expected an object"},
      // bad values, per section
      {t + R"(, "airframe": {"mass_kg": -1})", "scenario.airframe.mass_kg",
       "scenario.airframe.mass_kg = -1: must be > 0"},
      {t + R"(, "plant": {"mass_kg": -1})", "scenario.plant.mass_kg",
       "scenario.plant.mass_kg = -1: must be > 0"},
      {t + R"(, "plant": {"rotor_time_constant_s": -0.01})", "scenario.plant.rotor_time_constant_s",
       "scenario.plant.rotor_time_constant_s = -0.01"},
      {t + R"(, "plant": {"noise": {"angle_rad": -1}})", "scenario.plant.noise.angle_rad",
       "must be >= 0"},
      {t + R"(, "controller": {"preset": "fast"})", "scenario.controller.preset = \"fast\"",
       "unknown value"},
      {t + R"(, "controller": {"preset": "paper", "noise": {"position_m": 0.01}})",
       "scenario.controller.noise", "only with preset digital"},
      {t + R"(, "controller": {"smc": {"mu": -1}})", "scenario.controller.smc.mu",
       "scenario.controller.smc.mu = -1: must be > 0"},
      {t + R"(, "controller": {"inner_rate_hz": 0})", "scenario.controller.inner_rate_hz",
       "must be > 0"},
      {t + R"(, "controller": {"outer_rate_hz": 300})", "scenario.controller.outer_rate_hz",
       "must divide scenario.controller.inner_rate_hz"},
      {t + R"(, "controller": {"mpc": {"R": [[1, 0], [0, -1]]}})", "scenario.controller.mpc.R",
       "scenario.controller.mpc.R"},
      {t + R"(, "controller": {"mixer_mode": "soft"})", "scenario.controller.mixer_mode = \"soft\"",
       "unknown value (one of clip, desaturate)"},
      {t + R"(, "controller": {"envelope": {"max_tilt_rad": 2}})",
       "scenario.controller.envelope.max_tilt_rad", "must lie in (0, pi/2)"},
      {t + R"(, "controller": {"offset_free": {"enabled": true, "time_constant_s": -1}})",
       "scenario.controller.offset_free.time_constant_s", "must be > 0"},
      {t + R"(, "controller": {"offset_free": {"enabled": 1}})",
       "scenario.controller.offset_free.enabled", "expected true or false"},
      {t + R"(, "controller": {"rotor_layout": "h"})", "scenario.controller.rotor_layout = \"h\"",
       "unknown value (one of plus, x, airframe)"},
      {R"("trajectory": {"type": "spiral"})", "scenario.trajectory.type = \"spiral\"",
       "unknown value"},
      {R"("trajectory": {"type": "paper", "case": "loop"})", "scenario.trajectory.case = \"loop\"",
       "unknown value (one of helix, waypoints)"},
      {R"("sim": {"duration_s": 5})", "scenario.trajectory", "missing"},
      {R"("trajectory": {"type": "lissajous", "amplitude_m": [1, -1, 0]}, "sim": {"duration_s": 5})",
       "scenario.trajectory.amplitude_m[1]", "must be >= 0"},
      {R"("trajectory": {"type": "figure_eight", "length_m": 2, "period_s": -3}, "sim": {"duration_s": 5})",
       "scenario.trajectory.period_s", "must be > 0"},
      {R"("trajectory": {"type": "figure_eight", "length_m": 2}, "sim": {"duration_s": 5})",
       "scenario.trajectory.period_s", "exactly one of period_s and peak_lateral_acc_m_s2"},
      {R"("trajectory": {"type": "waypoints", "points": [{"t_s": 1, "pos_m": [0,0,0]}, {"t_s": 1, "pos_m": [1,0,0]}]}, "sim": {"duration_s": 5})",
       "scenario.trajectory.points[1].t_s", "must be > scenario.trajectory.points[0].t_s"},
      {R"("trajectory": {"type": "csv", "path": "no_such_file.csv"}, "sim": {"duration_s": 5})",
       "scenario.trajectory.path", "cannot be read"},
      {R"("trajectory": {"type": "lissajous"})", "scenario.sim.duration_s", "missing"},
      {t + R"(, "disturbance": "wind")", "scenario.disturbance = \"wind\"", "unknown value"},
      // a MuJoCo model as the true vehicle: the file must exist, and it is the whole plant
      {t + R"(, "plant": {"mujoco_model": "no_such_model.xml"})", "scenario.plant.mujoco_model",
       "cannot be read"},
      {t + R"(, "plant": {"mujoco_model": ")" + kMujocoPaper +
           R"(", "rotor_time_constant_s": 0.01})",
       "scenario.plant.rotor_time_constant_s", "not with scenario.plant.mujoco_model"},
      {t + R"(, "plant": {"mujoco_model": ")" + kMujocoPaper +
           R"("}, "disturbance": {"type": "none", "wind": {"gust_sigma_m_s2": [0.1, 0, 0]}})",
       "scenario.disturbance.wind.gust_sigma_m_s2", "not with scenario.plant.mujoco_model"},
      {t + R"(, "disturbance": {"type": "paper", "wind": {"gust_time_constant_s": -1}})",
       "scenario.disturbance.wind.gust_time_constant_s", "scenario.disturbance.wind"},
      {t + R"(, "sim": {"duration_s": -1})", "scenario.sim.duration_s", "must be > 0"},
      {t + R"(, "sim": {"integrator": {"rtol": -1}})", "scenario.sim.integrator.rtol",
       "scenario.sim.integrator.rtol = -1"},
      {t + R"(, "sim": {"integrator": {"kind": "euler"}})",
       "scenario.sim.integrator.kind = \"euler\"", "unknown value"},
      {t + R"(, "sim": {"inner_mode": "fast"})", "scenario.sim.inner_mode = \"fast\"",
       "unknown value (one of sampled, continuous)"},
      {t + R"(, "sim": {"x0": {"zz": 1}})", "scenario.sim.x0.zz", "unknown key"},
      {t + R"(, "sim": {"duration_s": 1e300})", "scenario.sim.duration_s", "ticks"},
      // What the continuous inner mode needs of the plant: refused here, not by simulate()
      // (smcmpc-fly exited 1, "run failed", with the library's plant.* name).
      {t + R"(, "controller": {"preset": "paper"}, "plant": {"measurement_delay_ticks": 1})",
       "scenario.plant.measurement_delay_ticks",
       "scenario.plant.measurement_delay_ticks = 1: must be 0 in the continuous inner mode"},
      {t + R"(, "sim": {"inner_mode": "continuous"}, "plant": {"noise": {"angle_rad": 1e-3}})",
       "scenario.plant.noise.angle_rad", "must be 0 in the continuous inner mode"},
  };
  for (const Bad& b : cases) {
    const std::string doc = "{" + b.doc + "}";
    const ScenarioError e = error_of(doc);
    EXPECT_EQ(e.path, b.path) << doc << "\n  -> " << e.what();
    EXPECT_NE(std::string(e.what()).find(b.says), std::string::npos)
        << doc << "\n  -> " << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
  // Not an object at all.
  EXPECT_EQ(error_of("[1, 2]").path, "scenario");
}

TEST(Scenario, SweepKeyIsAcceptedUnread) {
  json doc = json::parse(kIssueExample);
  doc["sweep"] = {{"runs", 10}, {"anything", {{"goes", true}}}};
  const Scenario s = parse_scenario(doc);
  EXPECT_EQ(s.document.at("sweep").at("runs"), 10);
}

TEST(Scenario, ControllerOverrides) {
  const Scenario s = parse_scenario(json::parse(R"({
    "trajectory": {"type": "paper", "case": "helix"},
    "controller": {"preset": "digital", "inner_rate_hz": 500, "outer_rate_hz": 50,
                   "smc": {"lambda_z": 4}, "mpc": {"u_max": 0.3, "u_min": -0.3,
                   "Q": [[50,0,0,0],[0,50,0,0],[0,0,50,0],[0,0,0,50]]},
                   "mpc_options": {"thrust_model": "scheduled"},
                   "rotor_layout": "x", "reference_rates": "from_plan",
                   "mixer_mode": "desaturate", "envelope": {"max_tilt_rad": 0.5},
                   "offset_free": {"enabled": true, "time_constant_s": 0.3,
                                   "bound_fraction": 0.8},
                   "acceleration_feedforward": true,
                   "measurement_filter": {"position_cutoff_hz": 30}},
    "sim": {"inner_mode": "sampled", "x0": {"z": 2, "psi": 0}, "duration_s": 1,
            "integrator": {"kind": "rk4", "rk4_step_s": 2e-4}}})"));
  EXPECT_EQ(s.cfg.inner_rate_hz, 500.0);
  EXPECT_EQ(s.cfg.smc_options.period_s, 1.0 / 500.0);  // the sampled SMC follows the rate
  EXPECT_EQ(s.cfg.outer_rate_hz, 50.0);
  EXPECT_EQ(s.cfg.mpc.dt_s, 1.0 / 50.0);  // the MPC's step follows the outer rate
  EXPECT_EQ(s.cfg.smc.lambda_z, 4.0);
  EXPECT_EQ(s.cfg.smc.lambda_phi, 5.0);
  EXPECT_EQ(s.cfg.mpc.u_max, 0.3);
  EXPECT_EQ(s.cfg.mpc.Q(2, 2), 50.0);
  EXPECT_EQ(s.cfg.mpc_options.thrust_model, ThrustModel::kScheduled);
  EXPECT_EQ(s.cfg.rotor_layout, RotorLayout::kX);
  EXPECT_EQ(s.cfg.mixer_mode, MixerMode::kDesaturate);
  EXPECT_EQ(s.cfg.envelope.max_tilt_rad, 0.5);
  EXPECT_TRUE(s.cfg.offset_free.enabled);
  EXPECT_EQ(s.cfg.offset_free.time_constant_s, 0.3);
  EXPECT_EQ(s.cfg.offset_free.bound_fraction, 0.8);
  EXPECT_TRUE(s.cfg.acceleration_feedforward);
  EXPECT_EQ(s.cfg.reference_rates, ReferenceRates::kFromPlan);
  EXPECT_EQ(s.cfg.measurement_filter.position_cutoff_hz, 30.0);
  EXPECT_EQ(s.settings.integrator.kind, IntegratorKind::kRk4);
  EXPECT_EQ(s.settings.integrator.rk4_step_s, 2e-4);
  EXPECT_EQ(s.settings.x0(2), 2.0);
  EXPECT_EQ(s.settings.x0(0), -1.0);  // the other fields: the paper's initial state (E14)
  EXPECT_EQ(s.settings.x0(5), 0.0);
  EXPECT_EQ(s.settings.duration_s, 1.0);  // explicit beats the paper case's 60 s
}

// plant.mujoco_model with a study's mass and inertia (set in the MuJoCo model's fields by the
// binaries, docs/mujoco.md) and a constant wind: read into the Scenario, NaN where not given.
TEST(Scenario, MujocoModelTakesAStudysMassInertiaAndConstantWind) {
  const Scenario s = parse_scenario(json::parse(
      R"({"trajectory": {"type": "paper", "case": "helix"},
          "plant": {"mujoco_model": ")" +
      kMujocoPaper + R"(", "mass_kg": 0.8, "Izz_kgm2": 0.0075, "seed": 4},
          "disturbance": {"type": "none", "wind": {"constant_m_s2": [0.5, 0, 0]}}})"));
  EXPECT_EQ(s.mujoco_model, kMujocoPaper);
  ASSERT_TRUE(s.mujoco_mass_kg.has_value());
  EXPECT_EQ(*s.mujoco_mass_kg, 0.8);
  EXPECT_TRUE(std::isnan(s.mujoco_inertia_diag_kgm2(0)));
  EXPECT_TRUE(std::isnan(s.mujoco_inertia_diag_kgm2(1)));
  EXPECT_EQ(s.mujoco_inertia_diag_kgm2(2), 0.0075);
  EXPECT_EQ(s.vehicle.wind.constant_m_s2(0), 0.5);
  // sim::fly() flies the harness's own plant: it refuses rather than fly it in the model's place.
  EXPECT_THROW((void)fly(s), ScenarioError);
}

TEST(Scenario, PresetsPaperAndPaperSampled) {
  const Scenario p =
      parse_scenario(json::parse(R"({"trajectory": {"type": "paper", "case": "helix"},
                      "controller": {"preset": "paper"}})"));
  EXPECT_EQ(p.inner_mode, InnerMode::kContinuous);
  EXPECT_EQ(p.cfg.attitude_mode, AttitudeMode::kPaperSignRule);
  const Scenario ps =
      parse_scenario(json::parse(R"({"trajectory": {"type": "paper", "case": "helix"},
                      "controller": {"preset": "paper-sampled"}})"));
  EXPECT_EQ(ps.inner_mode, InnerMode::kSampled);
  EXPECT_EQ(ps.preset, "paper-sampled");
  EXPECT_TRUE(ps.cfg.smc_options.allow_unstable_sampling);
}

TEST(Scenario, PresetAgileIsControllerConfigAgile) {
  const Scenario ag =
      parse_scenario(json::parse(R"({"trajectory": {"type": "paper", "case": "helix"},
                      "controller": {"preset": "agile"}})"));
  const ControllerConfigD agile = ControllerConfigD::agile();
  EXPECT_EQ(ag.preset, "agile");
  EXPECT_EQ(ag.inner_mode, InnerMode::kSampled);
  EXPECT_EQ(ag.cfg.mpc_options.thrust_model, agile.mpc_options.thrust_model);
  EXPECT_EQ(ag.cfg.mpc.u_max, agile.mpc.u_max);
}

TEST(Scenario, ControllerNoiseIsDigitalOfThatNoise) {
  // digital(noise): the same as ControllerConfig::digital(noise) on the paper airframe.
  const Scenario dn =
      parse_scenario(json::parse(R"({"trajectory": {"type": "paper", "case": "helix"},
                      "controller": {"preset": "digital", "noise": {"position_m": 0.005,
                      "velocity_m_s": 0.02, "angle_rad": 0.002, "rate_rad_s": 0.01}}})"));
  const ControllerConfigD noisy = ControllerConfigD::digital(SensorNoise<double>::typical());
  EXPECT_EQ(dn.cfg.smc.mu, noisy.smc.mu);
  EXPECT_EQ(dn.cfg.smc.lambda_phi, noisy.smc.lambda_phi);
  EXPECT_EQ(dn.cfg.measurement_filter.rate_cutoff_hz, noisy.measurement_filter.rate_cutoff_hz);
}

TEST(Scenario, FlightPresetIsControllerConfigFlight) {
  // "flight" with noise: ControllerConfig::flight(noise) on the paper airframe, field by field
  // where the designs write (the weights, slopes, bands, filter, estimate, input reference).
  const Scenario f =
      parse_scenario(json::parse(R"({"trajectory": {"type": "paper", "case": "helix"},
                      "controller": {"preset": "flight", "noise": {"position_m": 0.005,
                      "velocity_m_s": 0.02, "angle_rad": 0.002, "rate_rad_s": 0.01}}})"));
  const ControllerConfigD ref = ControllerConfigD::flight(SensorNoise<double>::typical());
  EXPECT_EQ(f.preset, "flight");
  EXPECT_EQ(f.inner_mode, InnerMode::kSampled);
  EXPECT_EQ(f.cfg.mpc.Q, ref.mpc.Q);
  EXPECT_EQ(f.cfg.mpc.R, ref.mpc.R);
  EXPECT_EQ(f.cfg.smc.lambda_phi, ref.smc.lambda_phi);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(f.cfg.smc_options.band_slope_max_1_s(i), ref.smc_options.band_slope_max_1_s(i));
  }
  EXPECT_EQ(f.cfg.measurement_filter.velocity_cutoff_hz, ref.measurement_filter.velocity_cutoff_hz);
  EXPECT_TRUE(f.cfg.offset_free.enabled);
  EXPECT_TRUE(f.cfg.acceleration_feedforward);
  EXPECT_EQ(f.cfg.envelope.thrust_reserve, ref.envelope.thrust_reserve);
  // Without noise: flight() itself; the agile preset still refuses a noise.
  const Scenario plain = parse_scenario(json::parse(
      R"({"trajectory": {"type": "paper", "case": "helix"}, "controller": {"preset": "flight"}})"));
  EXPECT_EQ(plain.cfg.mpc.R, ControllerConfigD::flight().mpc.R);
  EXPECT_EQ(plain.cfg.measurement_filter.velocity_cutoff_hz, 0.0);
  EXPECT_THROW((void)parse_scenario(json::parse(
                   R"({"trajectory": {"type": "paper", "case": "helix"},
                       "controller": {"preset": "agile", "noise": {"position_m": 0.01}}})")),
               ScenarioError);
  // The design's rotor time constant ((E6')), the lead and the reference rates by name.
  const Scenario slow = parse_scenario(json::parse(
      R"({"trajectory": {"type": "paper", "case": "helix"},
          "controller": {"preset": "flight", "rotor_time_constant_s": 0.03}})"));
  EXPECT_NEAR(slow.cfg.smc.lambda_phi, 0.2 / 0.03, 1e-12);
  EXPECT_NEAR(slow.cfg.feedforward_lead_s, 2.4 * 0.03 / 0.2, 1e-12);
  const Scenario set = parse_scenario(json::parse(
      R"({"trajectory": {"type": "paper", "case": "helix"},
          "controller": {"preset": "digital", "feedforward_lead_s": 0.1,
                         "reference_rates": "from_yaw"}})"));
  EXPECT_EQ(set.cfg.feedforward_lead_s, 0.1);
  EXPECT_EQ(set.cfg.reference_rates, ReferenceRates::kFromYaw);
  EXPECT_EQ(plain.cfg.reference_rates, ReferenceRates::kFromYaw);
  const ScenarioError e = error_of(
      R"({"trajectory": {"type": "paper", "case": "helix"},
          "controller": {"preset": "flight", "rotor_time_constant_s": -1}})");
  EXPECT_NE(std::string(e.what()).find("scenario.controller.rotor_time_constant_s"),
            std::string::npos)
      << e.what();
}

TEST(Scenario, VehicleAndDisturbanceFields) {
  const Scenario s = parse_scenario(json::parse(R"({
    "trajectory": {"type": "lissajous", "center_m": [0, 0, 1], "amplitude_m": [1, 1, 0.2],
                   "omega_rad_s": [0.5, 1, 0.25], "phase_rad": [0, 1.5707963267948966, 0]},
    "plant": {"Jr_kgm2": 1e-4, "rotor_time_constant_s": 0.02, "rotor_speed_max_rad_s": 300,
              "rotor_layout": "x",
              "noise": {"position_m": 0.005}, "measurement_delay_ticks": 3, "seed": 42},
    "disturbance": {"type": "constant", "force_N": [0.1, 0, 0], "torque_Nm": [0, 0, 0.001],
                    "onset_s": 2,
                    "wind": {"constant_m_s2": [0.5, 0, 0], "gust_sigma_m_s2": [0.2, 0.2, 0],
                             "gust_time_constant_s": 2}},
    "sim": {"duration_s": 10}})"));
  EXPECT_EQ(s.vehicle.quad.Jr_kgm2, 1e-4);
  EXPECT_EQ(s.cfg.quad.Jr_kgm2, 6e-5);
  EXPECT_EQ(s.vehicle.rotor_time_constant_s, 0.02);
  EXPECT_EQ(s.vehicle.rotor_speed_max_rad_s, 300.0);
  EXPECT_EQ(s.vehicle.noise.position_m, 0.005);
  EXPECT_EQ(s.vehicle.measurement_delay_ticks, 3);
  EXPECT_EQ(s.vehicle.seed, 42u);
  ASSERT_TRUE(s.vehicle.rotor_layout.has_value());
  EXPECT_EQ(*s.vehicle.rotor_layout, RotorLayout::kX);
  EXPECT_EQ(s.vehicle.wind.constant_m_s2, Eigen::Vector3d(0.5, 0, 0));
  EXPECT_EQ(s.vehicle.wind.gust_time_constant_s, 2.0);
  EXPECT_FALSE(s.paper_case.has_value());
  Vec3<double> f, tq;
  s.disturbance->evaluate(1.0, f, tq);
  EXPECT_EQ(f, Eigen::Vector3d::Zero());
  s.disturbance->evaluate(2.0, f, tq);
  EXPECT_EQ(f, Eigen::Vector3d(0.1, 0, 0));
  EXPECT_EQ(tq(2), 0.001);
  TrajectoryPoint<double> p;
  s.trajectory->evaluate(0.0, p);
  EXPECT_NEAR(p.pos_m(1), 1.0, 1e-15);  // phase pi/2 on y
  // "none", and an onset for the paper's disturbance.
  const Scenario n = parse_scenario(
      json::parse(R"({"trajectory": {"type": "paper", "case": "helix"}, "disturbance": "none"})"));
  n.disturbance->evaluate(25.0, f, tq);
  EXPECT_EQ(f, Eigen::Vector3d::Zero());
  const Scenario late = parse_scenario(json::parse(
      R"({"trajectory": {"type": "paper", "case": "helix"},
          "disturbance": {"type": "paper", "onset_s": 30}})"));
  EXPECT_EQ(late.disturbance->discontinuity(0), 30.0);
  // A figure-eight by its peak lateral acceleration (0.6 g) instead of its period.
  const Scenario e = parse_scenario(json::parse(
      R"({"trajectory": {"type": "figure_eight", "length_m": 4, "width_m": 2,
          "peak_lateral_acc_m_s2": 5.886}, "sim": {"duration_s": 5}})"));
  const auto* eight = dynamic_cast<const LissajousTrajectory<double>*>(e.trajectory.get());
  ASSERT_NE(eight, nullptr);
  const double T = 2 * EIGEN_PI / eight->params().omega_rad_s(0);
  EXPECT_NEAR(figure_eight_peak_lateral_acc_m_s2(4.0, 2.0, T), 5.886, 1e-12);
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("smcmpc_scenario_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Scenario, CsvPathIsRelativeToTheFileAndPatchesApply) {
  const fs::path d = scratch("csv");
  fs::create_directories(d / "paths");
  std::vector<PathSample> samples;
  for (int k = 0; k <= 10; ++k) samples.push_back({0.5 * k, Eigen::Vector3d(0.1 * k, 0, 1), 0.0});
  write_path_csv((d / "paths" / "line.csv").string(), samples);
  std::ofstream(d / "run.json")
      << R"({"trajectory": {"type": "csv", "path": "paths/line.csv"}, "sim": {"duration_s": 5}})";
  const Scenario s = load_scenario((d / "run.json").string());
  EXPECT_EQ(s.name, "run");  // the file's stem
  const auto* tr = dynamic_cast<const SampledTrajectory*>(s.trajectory.get());
  ASSERT_NE(tr, nullptr);
  ASSERT_EQ(tr->samples().size(), samples.size());
  TrajectoryPoint<double> p;
  tr->evaluate(2.25, p);
  EXPECT_NEAR(p.pos_m(0), 0.45, 1e-14);  // a line sampled is a line
  EXPECT_NEAR(p.vel_m_s(0), 0.2, 1e-14);
  // A merge patch (as smcmpc-fly's flags): replaces, adds and (null) removes.
  const Scenario q = load_scenario(
      (d / "run.json").string(),
      json::parse(R"({"sim": {"duration_s": 2}, "plant": {"mass_kg": 0.8}, "name": "patched"})"));
  EXPECT_EQ(q.settings.duration_s, 2.0);
  EXPECT_EQ(q.vehicle.quad.mass_kg, 0.8);
  EXPECT_EQ(q.name, "patched");
  EXPECT_EQ(q.document.at("sim").at("duration_s"), 2);
  // Unreadable and malformed files.
  try {
    load_scenario((d / "missing.json").string());
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be read"), std::string::npos) << e.what();
  }
  std::ofstream(d / "broken.json") << R"({"trajectory": )";
  try {
    load_scenario((d / "broken.json").string());
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
    EXPECT_EQ(e.path, (d / "broken.json").string());
  }
}

/// `n` arrays nested in each other.
std::string nested_arrays(std::size_t n) { return std::string(n, '[') + std::string(n, ']'); }

// Issue 26: a trajectory nested 100,000 deep overflowed the stack (copying and quoting it
// recurse once per level). Past 64 levels of arrays and objects a document is refused, first,
// with the path of the first value too deep; 64 levels are accepted (the sweep key is not read).
TEST(Scenario, DocumentsNestedDeeperThan64LevelsAreRefused) {
  const ScenarioError deep =
      error_of(R"({"trajectory": )" + nested_arrays(100000) + R"(, "name": "deep"})");
  std::string path = "scenario.trajectory";
  for (int i = 0; i < 63; ++i) path += "[0]";
  EXPECT_EQ(deep.path, path);
  EXPECT_EQ(std::string(deep.what()),
            path + ": nested too deep: arrays and objects at most 64 levels deep");
  // The same from a file, as smcmpc-fly and smcmpc-sweep read it.
  const fs::path d = scratch("deep");
  std::ofstream(d / "deep.json") << R"({"trajectory": )" << nested_arrays(100000) << "}";
  try {
    load_scenario((d / "deep.json").string());
    ADD_FAILURE() << "a document 100,000 deep was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path, path);
  }
  // The limit: the document is level 1, the sweep key's outermost array level 2.
  const std::string t = R"({"trajectory": {"type": "paper", "case": "helix"}, "sweep": )";
  EXPECT_NO_THROW(parse_scenario(json::parse(t + nested_arrays(63) + "}")));
  const ScenarioError one_more = error_of(t + nested_arrays(64) + "}");
  path = "scenario.sweep";
  for (int i = 0; i < 63; ++i) path += "[0]";
  EXPECT_EQ(one_more.path, path);
  // Objects count as arrays do, and the path names keys and indices.
  std::string objects = R"({"trajectory": {"type": "paper", "case": "helix"}, "sweep": [1, )";
  for (int i = 0; i < 70; ++i) objects += R"({"k": )";
  objects += "0" + std::string(70, '}') + "]}";
  path = "scenario.sweep[1]";
  for (int i = 0; i < 62; ++i) path += ".k";
  EXPECT_EQ(error_of(objects).path, path);
}

TEST(Scenario, EveryExampleFileParses) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(kExamples)) {
    if (entry.path().extension() != ".json") continue;
    const Scenario s = load_scenario(entry.path().string());
    EXPECT_GT(s.settings.duration_s, 0.0) << entry.path();
    EXPECT_NE(s.trajectory, nullptr);
    ++n;
  }
  EXPECT_GE(n, 7);
  // typical_noise.json: the plant's noise is SensorNoise::typical(), and so is the design's.
  const Scenario tn = load_scenario((kExamples / "typical_noise.json").string());
  const SensorNoise<double> typ = SensorNoise<double>::typical();
  EXPECT_EQ(tn.vehicle.noise.position_m, typ.position_m);
  EXPECT_EQ(tn.vehicle.noise.velocity_m_s, typ.velocity_m_s);
  EXPECT_EQ(tn.vehicle.noise.angle_rad, typ.angle_rad);
  EXPECT_EQ(tn.vehicle.noise.rate_rad_s, typ.rate_rad_s);
  EXPECT_EQ(tn.cfg.smc.mu, ControllerConfigD::digital(typ).smc.mu);
}

// An airframe (issue 23): a file named by the scenario (relative to it) or inline, the
// controller's preset for it and the true vehicle from it; errors name the path inside the
// file, and a plant airframe with rotor fields beside it is refused.
TEST(Scenario, AirframeFilesAreTheControllersAndThePlantsAirframe) {
  const Scenario s = load_scenario((kExamples / "x_frame_yaw_step.json").string());
  EXPECT_EQ(s.cfg.rotor_layout, RotorLayout::kAirframe);
  EXPECT_EQ(s.cfg.mixer_mode, MixerMode::kDesaturate);
  EXPECT_EQ(s.cfg.quad.mass_kg, 1.3);
  EXPECT_EQ(s.cfg.airframe.inertia_kgm2(0, 2), -0.002);
  EXPECT_FALSE(s.vehicle.airframe.has_value());  // the true vehicle is the controller's airframe
  const std::string file = (kExamples.parent_path() / "airframes" / "micro_30g.json").string();
  const json af = json::parse(std::ifstream(file));
  // Inline, as the plant's own airframe beside a paper-airframe controller.
  json doc = json::parse(R"({"trajectory": {"type": "paper", "case": "helix"}})");
  doc["plant"]["airframe"] = af;
  const Scenario p = parse_scenario(doc);
  ASSERT_TRUE(p.vehicle.airframe.has_value());
  EXPECT_EQ(p.vehicle.airframe->mass_kg, af["mass_kg"].get<double>());
  EXPECT_EQ(p.cfg.rotor_layout, RotorLayout::kPlus);
  // Errors name the path inside the airframe.
  json bad = doc;
  bad["plant"]["airframe"]["rotors"][2]["spin"] = "up";
  EXPECT_THROW(
      {
        try {
          parse_scenario(bad);
        } catch (const ScenarioError& e) {
          EXPECT_EQ(e.path, "scenario.plant.airframe.rotors[2].spin = \"up\"") << e.what();
          throw;
        }
      },
      ScenarioError);
  json noyaw = doc;
  noyaw["plant"]["airframe"]["rotors"][2]["spin"] = "cw";  // front pair alike
  noyaw["plant"]["airframe"]["rotors"][1]["spin"] = "ccw";
  try {
    parse_scenario(noyaw);
    ADD_FAILURE() << "an airframe that cannot yaw was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("scenario.plant.airframe.rotors[*].spin"),
              std::string::npos)
        << e.what();
  }
  json rotor_field = doc;
  rotor_field["plant"]["b_Ns2"] = 1e-5;
  EXPECT_THROW(parse_scenario(rotor_field), ScenarioError);
  json missing = doc;
  missing["plant"]["airframe"] = "no_such_airframe.json";
  EXPECT_THROW(parse_scenario(missing), ScenarioError);
}

}  // namespace
}  // namespace smcmpc::sim
