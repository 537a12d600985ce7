#include "sim/run/cases.hpp"

#include <algorithm>
#include <cctype>

namespace smcmpc::sim {
namespace {

const PaperCaseInfo kCases[2] = {
    // Table 4 (Case I), SMC-MPC column.
    {PaperCase::kHelix, "helix", "Case I (helix)", "Table 4",
     Iae{2.7935, 0.5029, 0.00024845, 0.2243, 0.4060, 0.1463}, 60.0},
    // Table 5 (Case II), SMC-MPC column.
    {PaperCase::kWaypoints, "waypoints", "Case II (waypoints)", "Table 5",
     Iae{2.5280, 0.6298, 0.3809, 1.3073, 1.0141, 0.3763}, 80.0},
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

const PaperCaseInfo& paper_case(PaperCase c) noexcept {
  return kCases[c == PaperCase::kHelix ? 0 : 1];
}

bool parse_paper_case(const std::string& s, PaperCase& out) noexcept {
  const std::string l = lower(s);
  if (l == "helix" || l == "case1" || l == "i" || l == "1") {
    out = PaperCase::kHelix;
    return true;
  }
  if (l == "waypoints" || l == "case2" || l == "ii" || l == "2") {
    out = PaperCase::kWaypoints;
    return true;
  }
  return false;
}

std::unique_ptr<Trajectory<double>> make_trajectory(PaperCase c) {
  if (c == PaperCase::kHelix) return std::make_unique<HelixTrajectory<double>>();
  return std::make_unique<WaypointTrajectory<double>>();
}

const char* to_string(Preset p) noexcept {
  switch (p) {
    case Preset::kDigital:
      return "digital";
    case Preset::kPaper:
      return "paper";
    case Preset::kPlainSampled:
      return "plain-sampled";
    case Preset::kAgile:
      return "agile";
    case Preset::kFlight:
      return "flight";
  }
  return "unknown";
}

bool parse_preset(const std::string& s, Preset& out) noexcept {
  const std::string l = lower(s);
  if (l == "digital") {
    out = Preset::kDigital;
  } else if (l == "paper") {
    out = Preset::kPaper;
  } else if (l == "plain-sampled" || l == "plain" || l == "paper-sampled") {
    out = Preset::kPlainSampled;
  } else if (l == "agile") {
    out = Preset::kAgile;
  } else if (l == "flight") {
    out = Preset::kFlight;
  } else {
    return false;
  }
  return true;
}

void set_inner_rate(ControllerConfigD& cfg, double inner_rate_hz) {
  cfg.set_inner_rate(inner_rate_hz);  // a sampled SMC follows (the library's rule)
}

void set_inner_mode(FlightSetup& s, InnerMode mode) {
  s.inner_mode = mode;
  if (mode == InnerMode::kSampled && !(s.cfg.smc_options.period_s > 0.0)) {
    // A continuous-time law run sampled: tell the SMC its period, and let it run even though its
    // sampled-data check finds it unstable (ERRATA E9): this is the chattering 1 kHz law.
    s.cfg.smc_options.period_s = 1.0 / s.cfg.inner_rate_hz;
    s.cfg.smc_options.allow_unstable_sampling = true;
  }
}

ControllerDesign<double> design_of(Preset p) {
  switch (p) {
    case Preset::kPaper:
    case Preset::kPlainSampled:
      return ControllerDesign<double>::paper();
    case Preset::kAgile:
      return ControllerDesign<double>::agile();
    case Preset::kFlight:
      return ControllerDesign<double>::flight();
    case Preset::kDigital:
      break;
  }
  return ControllerDesign<double>::digital();
}

FlightSetup make_setup(Preset p, const ControllerDesign<double>& d) {
  FlightSetup s{ControllerConfigD::design(d), p == Preset::kPaper || p == Preset::kPlainSampled
                                                  ? InnerMode::kContinuous
                                                  : InnerMode::kSampled};
  if (p == Preset::kPlainSampled) set_inner_mode(s, InnerMode::kSampled);
  return s;
}

FlightSetup make_setup(Preset p) { return make_setup(p, design_of(p)); }

void redesign_for_airframe(FlightSetup& s, Preset p, const Airframe<double>& a) {
  ControllerDesign<double> d = design_of(p);
  d.airframe = a;
  d.inner_rate_hz = s.cfg.inner_rate_hz;
  d.outer_rate_hz = s.cfg.outer_rate_hz;
  d.offset_free = d.offset_free || s.cfg.offset_free.enabled;
  d.acceleration_feedforward = d.acceleration_feedforward || s.cfg.acceleration_feedforward;
  const InnerMode mode = s.inner_mode;
  s = make_setup(p, d);
  if (s.inner_mode != mode) set_inner_mode(s, mode);
}

}  // namespace smcmpc::sim
