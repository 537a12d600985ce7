/// @file
/// The paper's two flights (Sec. IV-A, IV-B) and the controller presets the harness offers.
#pragma once

#include <memory>
#include <string>

#include "sim/run/simulator.hpp"

namespace smcmpc::sim {

/// The paper's two flights: Case I (helix, Eqs. (66)-(69)) and Case II (waypoints, Eqs. (70)-(72)).
enum class PaperCase { kHelix, kWaypoints };

/// What the paper says about one case.
struct PaperCaseInfo {
  /// The case.
  PaperCase id;
  const char* name;   ///< "helix" / "waypoints" (the CLI's --case and the output file names)
  const char* title;  ///< "Case I (helix)"
  const char* table;  ///< "Table 4" / "Table 5"
  Iae paper_iae;      ///< the paper's SMC-MPC column (psi of Ref. [5] is unusable, ERRATA E16)
  double duration_s;  ///< ERRATA E6: 60 s / 80 s
};

/// The paper's data of case `c`.
const PaperCaseInfo& paper_case(PaperCase c) noexcept;
/// "helix" or "waypoints" (also "case1"/"case2", "I"/"II"); false if unknown.
bool parse_paper_case(const std::string& s, PaperCase& out) noexcept;
/// The reference path of case `c` (HelixTrajectory or WaypointTrajectory).
std::unique_ptr<Trajectory<double>> make_trajectory(PaperCase c);

/// The controller configurations the harness flies (make_setup()).
enum class Preset {
  kDigital,       ///< sampled inner loop, SmcOptions::sampled(T), exact attitude inversion
  kPaper,         ///< continuous inner loop, the paper's arctan law and sign rule
  kPlainSampled,  ///< the paper's law (mu = 10) sampled at the inner rate: it chatters (E9)
  kAgile,         ///< ControllerConfig::agile(): digital + the envelope-aware design, sampled
  kFlight,        ///< ControllerConfig::flight(): the preset to fly (design.hpp), sampled
};
/// "digital", "paper", "plain-sampled", "agile", "flight".
const char* to_string(Preset p) noexcept;
/// Also accepts "paper-sampled" and "plain" for kPlainSampled; false if unknown.
bool parse_preset(const std::string& s, Preset& out) noexcept;

/// A controller configuration and an inner-loop mode.
struct FlightSetup {
  /// The controller configuration.
  ControllerConfigD cfg;
  /// Sampled or continuous inner loop.
  InnerMode inner_mode;
};

/// The preset's design (design.hpp): paper-sampled is the paper's.
ControllerDesign<double> design_of(Preset p);
/// The preset at its default rates (inner 1 kHz, outer 100 Hz).
FlightSetup make_setup(Preset p);
/// The preset's configuration from `d` (the preset's design with the vehicle, rates or noise
/// changed), with the preset's inner mode (paper: continuous; paper-sampled: the paper's law
/// sampled, set_inner_mode()).
FlightSetup make_setup(Preset p, const ControllerDesign<double>& d);
/// The preset's design redone for airframe `a` at s's rates (the vehicle a MuJoCo model
/// describes); s's inner mode, offset-free estimate and input reference are kept if set.
void redesign_for_airframe(FlightSetup& s, Preset p, const Airframe<double>& a);
/// Changes the inner rate [Hz]: the SMC's sample period follows when the law is sampled.
void set_inner_rate(ControllerConfigD& cfg, double inner_rate_hz);
/// Switches the inner-loop mode. A sampled paper law (period 0 before) gets the inner period and
/// allow_unstable_sampling, so that it runs (and chatters) rather than being rejected.
void set_inner_mode(FlightSetup& s, InnerMode mode);

}  // namespace smcmpc::sim
