/// @file
/// Scenario files: one JSON document that poses a whole flight (the controller's model and
/// preset with overrides, the true vehicle, the trajectory, the disturbance and wind, and the
/// simulator's settings), parsed into the harness's own types and validated by the library's
/// checks. docs/scenarios.md is the schema: every key is the C++ field it sets.
///
/// Bad input is an error, never ignored: an unknown key at any level, a wrong type, or a bad
/// value throws ScenarioError, whose what() names the JSON path and the reason, e.g.
/// `scenario.plant.mass_kg = -1: must be > 0` or `scenario.controller.smc.muu: unknown key`.
#pragma once

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "sim/plant/vehicle.hpp"
#include "sim/run/cases.hpp"
#include "sim/run/simulator.hpp"

namespace smcmpc::sim {

/// A scenario that cannot be flown: what() is one line, "<path>: <reason>" or
/// "<path> = <value>: <reason>", with path starting "scenario." (or the file name for a file
/// that cannot be read or is not JSON).
struct ScenarioError : std::runtime_error {
  /// The JSON path of the offending value, e.g. "scenario.plant.mass_kg".
  std::string path;
  /// The error `message` about the value at `path_`.
  ScenarioError(std::string path_, const std::string& message)
      : std::runtime_error(message), path(std::move(path_)) {}
};

/// Everything one flight needs, as parsed from a scenario document.
struct Scenario {
  std::string name;    ///< "name", or the file's stem (load_scenario), or "scenario"
  std::string preset;  ///< "digital", "paper", "paper-sampled", "agile" or "flight"
  /// The controller configuration (the preset with the overrides).
  ControllerConfigD cfg;
  /// Sampled or continuous inner loop.
  InnerMode inner_mode = InnerMode::kSampled;
  VehicleParams vehicle;  ///< the true vehicle: airframe + plant overrides + lag, noise, wind
  /// The reference path.
  std::shared_ptr<const Trajectory<double>> trajectory;
  /// The disturbance profile.
  std::shared_ptr<const DisturbanceProfile<double>> disturbance;
  SimSettings settings;  ///< inner_mode is the same as the field above
  /// Set for {"type": "paper"} trajectories: the paper's IAE column applies (when the paper's
  /// disturbance and a plant equal to the model are flown too; the caller decides).
  std::optional<PaperCase> paper_case;
  /// plant.mujoco_model: an MJCF file flown as the true vehicle (docs/mujoco.md) by a binary
  /// built with MuJoCo (smcmpc-fly), resolved against the scenario's folder; "" for the
  /// harness's own plant (`vehicle`). With it, plant takes no other key but seed, mass_kg and
  /// Ixx/Iyy/Izz_kgm2 (below), and the wind no gusts.
  std::string mujoco_model;
  /// With mujoco_model: plant.mass_kg if given (the vehicle's mass set in the model's fields).
  std::optional<double> mujoco_mass_kg;
  /// With mujoco_model: plant.Ixx/Iyy/Izz_kgm2, NaN where not given (the diagonal of the
  /// vehicle's inertia tensor set in the model's fields).
  Vec3<double> mujoco_inertia_diag_kgm2 = Vec3<double>::Constant(std::nan(""));
  nlohmann::json document;  ///< the document as read, including "sweep" (not read here)
};

/// Parses and validates a scenario document. Relative paths in it (trajectory.path of a CSV
/// trajectory) are taken against `base_dir`. Throws ScenarioError.
Scenario parse_scenario(const nlohmann::json& doc, const std::string& base_dir = ".");

/// Reads `path` and parses it (base_dir = the file's folder; name defaults to the file's stem).
/// Throws ScenarioError, also for a file that cannot be read or is not valid JSON.
Scenario load_scenario(const std::string& path);

/// The same, with `patch` applied to the document first as a JSON merge patch (RFC 7386: an
/// object's keys replace or, with null, remove the document's; nested objects merge). This is
/// how smcmpc-fly's flags override a file. The Scenario's document is the patched one.
Scenario load_scenario(const std::string& path, const nlohmann::json& patch);

/// The document in `path`, as JSON (no validation). Throws ScenarioError when the file cannot be
/// read or is not valid JSON.
nlohmann::json read_scenario_json(const std::string& path);

/// Flies the scenario: simulate(s.cfg, s.vehicle, *s.trajectory, *s.disturbance, s.settings,
/// observer). Throws ScenarioError for a scenario with plant.mujoco_model (that is
/// mujoco::simulate()'s, src/mujoco/mujoco_run.hpp).
RunResult fly(const Scenario& s, TickObserver* observer = nullptr);

}  // namespace smcmpc::sim
