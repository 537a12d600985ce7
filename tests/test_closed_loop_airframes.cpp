// Closed-loop flights of the three example airframes (examples/airframes/: the paper's, a
// Crazyflie 2.x class micro quadcopter, a 1.3 kg X frame with unequal arms, thrust/weight 4,
// a product of inertia and rotor lag), each with the digital and the agile design for that
// airframe, in the harness with the true vehicle built from the same file (its geometry,
// per-rotor limits, full inertia tensor, rotor inertias and lag): hover, 1 m steps in x, y and
// z, yaw steps and yaw turns of +-3 rad, and figure-eights at 0.06 g and at 80 % of the
// airframe's horizontal capability (g tan of the agile design's tilt cap, from its real thrust
// limit). Each flight: the run completes, no tick reports kLossOfControl, and the position
// error stays within the bound the table below states (measured values are in
// docs/plant.md, "Example airframes"; the bounds are about twice them, rounded up).
// Also: a vehicle driven out of its envelope reports kLossOfControl within a stated time.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "flight_paths.hpp"
#include "sim/run/simulator.hpp"
#include "sim/scenario/airframe_file.hpp"
#include "smcmpc/controller.hpp"

namespace smcmpc {
namespace {

using sim::RunResult;
using sim::SimSettings;
using sim::StateD;
using sim::TickObserver;
using sim::TickRecord;
using sim::VehicleParams;
using test::StepTrajectory;
using test::YawTurnTrajectory;

std::string airframe_path(const std::string& name) {
  return std::string(SMCMPC_AIRFRAMES_DIR) + "/" + name + ".json";
}

/// The position error after `from_s` (RMS and max), the worst yaw error over the last second,
/// and whether any tick reported kLossOfControl.
class ErrorRecorder final : public TickObserver {
 public:
  ErrorRecorder(double from_s, double end_s) : from_(from_s), end_(end_s) {}
  void on_tick(const TickRecord& r) override {
    if (r.status == Status::kLossOfControl) lost = true;
    if (r.t_s < from_) return;
    const double e = (r.x.head<3>() - r.ref.pos_m).norm();
    sum_sq += e * e;
    ++n;
    max_m = std::max(max_m, e);
    if (r.t_s > end_ - 1.0) {
      yaw_err = std::max(yaw_err, std::abs(std::remainder(r.x(5) - r.ref.yaw_rad, 2 * M_PI)));
      final_err = std::max(final_err, e);
    }
  }
  double rms() const { return n > 0 ? std::sqrt(sum_sq / n) : 0.0; }
  bool lost = false;
  double sum_sq = 0.0, max_m = 0.0, yaw_err = 0.0, final_err = 0.0;
  long n = 0;

 private:
  double from_, end_;
};

struct Flight {
  const char* name;
  double duration_s;
  double from_s;  ///< the error is measured from here
};

struct Outcome {
  bool ok = false, lost = false;
  double rms_m = 0.0, max_m = 0.0, final_m = 0.0, yaw_rad = 0.0;
};

Outcome fly(const ControllerConfig<double>& cfg, const Airframe<double>& af,
            const Trajectory<double>& traj, double duration_s, double from_s) {
  VehicleParams v = VehicleParams::ideal(af.model());
  v.airframe = af;  // the true vehicle from the same file
  SimSettings s;
  s.duration_s = duration_s;
  s.x0 = StateD::Zero();
  s.x0(2) = 1.0;
  ErrorRecorder rec(from_s, duration_s);
  const NoDisturbance<double> none;
  const RunResult r = sim::simulate(cfg, v, traj, none, s, &rec);
  Outcome o;
  o.ok = r.ok;
  o.lost = rec.lost;
  o.rms_m = rec.rms();
  o.max_m = rec.max_m;
  o.final_m = rec.final_err;
  o.yaw_rad = rec.yaw_err;
  return o;
}

/// Every flight of the issue on one airframe and preset; returns the outcomes by flight name.
enum class Design { kDigital, kAgile, kFlight };
const char* name_of(Design d) {
  return d == Design::kDigital ? "digital" : d == Design::kAgile ? "agile" : "flight";
}

void fly_all(const std::string& file, Design design, const std::vector<double>& rms_bounds_m) {
  const Airframe<double> af = sim::read_airframe_file(airframe_path(file));
  const ControllerConfig<double> cfg =
      design == Design::kDigital ? ControllerConfig<double>::digital(af)
      : design == Design::kAgile ? ControllerConfig<double>::agile(af)
                                 : ControllerConfig<double>::flight(af);
  const ControllerConfig<double> agile_cfg = ControllerConfig<double>::agile(af);
  const double g = af.g_m_s2;
  const double cap_m_s2 = g * std::tan(agile_cfg.envelope.max_tilt_rad);
  const Vec3<double> c(0, 0, 1);
  const double L = 2.0, W = 1.0;  // figure-eight 2 m x 1 m at 1 m
  const double T_gentle = figure_eight_period_for_peak_acc_s(L, W, 0.06 * g);
  const double T_fast = figure_eight_period_for_peak_acc_s(L, W, 0.8 * cap_m_s2);
  const LissajousTrajectory<double> eight_gentle(figure_eight(L, W, T_gentle, c));
  const LissajousTrajectory<double> eight_fast(figure_eight(L, W, T_fast, c));
  const StepTrajectory hover(c, c, 1e9), sx(c, c + Vec3<double>(1, 0, 0), 1.0),
      sy(c, c + Vec3<double>(0, 1, 0), 1.0), sz(c, c + Vec3<double>(0, 0, 1), 1.0),
      yaw_p(c, c, 1.0, 3.0), yaw_m(c, c, 1.0, -3.0);
  const YawTurnTrajectory turn_p(c, 3.0, 1.0, 3.0), turn_m(c, -3.0, 1.0, 3.0);
  struct Case {
    const char* name;
    const Trajectory<double>* traj;
    double duration_s, from_s;
  };
  const Case cases[] = {
      {"hover", &hover, 6.0, 0.0},
      {"step x 1 m", &sx, 8.0, 0.0},
      {"step y 1 m", &sy, 8.0, 0.0},
      {"step z 1 m", &sz, 8.0, 0.0},
      {"yaw step +3 rad", &yaw_p, 8.0, 0.0},
      {"yaw step -3 rad", &yaw_m, 8.0, 0.0},
      {"yaw turn +3 rad", &turn_p, 8.0, 0.0},
      {"yaw turn -3 rad", &turn_m, 8.0, 0.0},
      {"figure-eight 0.06 g", &eight_gentle, T_gentle + 3.0, 3.0},
      {"figure-eight 80 % of capability", &eight_fast, T_fast + 3.0, 3.0},
  };
  ASSERT_EQ(rms_bounds_m.size(), std::size(cases));
  const bool print = std::getenv("SMCMPC_PRINT_FLIGHTS") != nullptr;
  for (std::size_t k = 0; k < std::size(cases); ++k) {
    const Case& cs = cases[k];
    if (rms_bounds_m[k] < 0) continue;  // left out (see the bounds' comment)
    const Outcome o = fly(cfg, af, *cs.traj, cs.duration_s, cs.from_s);
    const std::string what = file + " " + name_of(design) + " " + cs.name;
    if (print) {
      std::printf("| %s | %s | %s | %.4f | %.4f | %.4f | %.3f |%s\n", file.c_str(), name_of(design),
                  cs.name, o.rms_m, o.max_m, o.final_m, o.yaw_rad, o.ok ? "" : " FAILED");
    }
    EXPECT_TRUE(o.ok) << what;
    EXPECT_FALSE(o.lost) << what << ": kLossOfControl";
    EXPECT_LE(o.rms_m, rms_bounds_m[k]) << what << " (max " << o.max_m << " m)";
    // Every flight ends where its reference does (the eights: within their RMS bound).
    if (k < 8) {
      EXPECT_LE(o.final_m, 0.05) << what << ": not settled in the last second";
      EXPECT_LE(o.yaw_rad, 0.05) << what << ": yaw not settled in the last second";
    }
  }
}

// The bounds [m] on the position-error RMS of the ten flights above, per airframe and preset
// (hover, steps x y z, yaw steps +-, yaw turns +-, eights 0.06 g and 80 %); a negative bound
// leaves that flight out (below). Measured (docs/plant.md, "Example airframes"): hover 0,
// steps 0.14-0.30 m (the step itself), yaw flights < 0.5 mm, eights at 0.06 g 1.5-2.2 mm
// (digital); digital's 80 % eights 1.19 m: its box |u| <= 0.2 caps it near 0.2 g, so it flies
// that path off the reference but held (no divergence), which is what is asserted there.
// The agile design on the two files with rotor lag (12.5 ms, micro_30g and x_1300g_unequal)
// allows for it ((E6'): lambda <= 0.2 / tau_r, docs/envelope.md): before, its lambda (E6)
// ignored the lag and on the 1.3 kg frame the attitude loop chattered through it (x step RMS
// 0.65 m with 85 % overshoot, the 0.06 g eight lost), and the micro's 80 % eight was 1.4 m
// off. Measured with the caps (E6'), (E6''): 1.3 kg frame steps 0.23 m, eights 27 mm and
// 0.22 m; micro eights 11 mm and 82 mm (the slower loop lags the 0.06 g eight more than E6's
// did: 5 mm before). flight() on the same: the led input reference takes the lag of the eights
// away (0.06 g eights 0.1-0.5 mm, 80 % eights 5.0-21.5 mm, against agile()'s 11-27 mm and
// 82-223 mm).
const std::vector<double> kDigital = {1e-3, 0.4, 0.4, 0.25, 2e-3, 2e-3, 1e-3, 1e-3, 5e-3, 1.5};
TEST(ClosedLoopAirframes, PaperAirframeDigital) { fly_all("paper", Design::kDigital, kDigital); }
TEST(ClosedLoopAirframes, PaperAirframeAgile) {
  fly_all("paper", Design::kAgile, {1e-3, 0.3, 0.3, 0.25, 2e-3, 2e-3, 1e-3, 1e-3, 0.03, 0.2});
}
TEST(ClosedLoopAirframes, MicroDigital) { fly_all("micro_30g", Design::kDigital, kDigital); }
TEST(ClosedLoopAirframes, MicroAgile) {
  fly_all("micro_30g", Design::kAgile, {1e-3, 0.3, 0.3, 0.25, 2e-3, 2e-3, 1e-3, 1e-3, 0.015, 0.12});
}
TEST(ClosedLoopAirframes, UnequalXDigital) {
  fly_all("x_1300g_unequal", Design::kDigital, kDigital);
}
TEST(ClosedLoopAirframes, UnequalXAgile) {
  fly_all("x_1300g_unequal", Design::kAgile,
          {1e-3, 0.3, 0.3, 0.25, 2e-3, 2e-3, 1e-3, 1e-3, 0.04, 0.35});
}
TEST(ClosedLoopAirframes, PaperAirframeFlight) {
  fly_all("paper", Design::kFlight, {1e-3, 0.3, 0.3, 0.25, 2e-3, 2e-3, 1e-3, 1e-3, 1e-3, 0.01});
}
// The micro's 80 % eight: 10.3 mm since the offset-free move is the exact thrust direction
// of the planned acceleration (Controller::move_from_plan), 6.3 mm with the linear map before
// it (the paper airframe's went 4.6 -> 3.7 mm, the 1.3 kg frame's 21.2 -> 20.8 mm); held at
// 12 mm.
TEST(ClosedLoopAirframes, MicroFlight) {
  fly_all("micro_30g", Design::kFlight,
          {1e-3, 0.3, 0.3, 0.25, 2e-3, 2e-3, 1e-3, 1e-3, 1e-3, 0.012});
}
TEST(ClosedLoopAirframes, UnequalXFlight) {
  fly_all("x_1300g_unequal", Design::kFlight,
          {1e-3, 0.3, 0.3, 0.25, 2e-3, 2e-3, 1e-3, 1e-3, 2e-3, 0.04});
}

// Driven out of its envelope: the paper's airframe under digital(), whose box |u| <= 0.2 caps
// the tilt near 0.2 g, hovering in a constant wind of 0.4 g along x. The MPC's move sits on its
// bound while the wind carries the vehicle off; kLossOfControl (position criterion: 1 m off for
// 2 s with the move on its bound) must be reported within 4 s, and not in the first second.
TEST(ClosedLoopAirframes, AWindBeyondTheEnvelopeIsReportedAsLossOfControl) {
  const auto cfg = ControllerConfig<double>::digital();
  VehicleParams v = VehicleParams::ideal(cfg.quad);
  v.wind.constant_m_s2 << 0.4 * kGravity_m_s2, 0.0, 0.0;
  SimSettings s;
  s.duration_s = 6.0;
  s.x0 = StateD::Zero();
  s.x0(2) = 1.0;
  struct FirstLost final : TickObserver {
    double t = -1.0;
    void on_tick(const TickRecord& r) override {
      if (r.status == Status::kLossOfControl && t < 0) t = r.t_s;
    }
  } rec;
  const StepTrajectory hover(Vec3<double>(0, 0, 1), Vec3<double>(0, 0, 1), 1e9);
  const NoDisturbance<double> none;
  const RunResult r = sim::simulate(cfg, v, hover, none, s, &rec);
  EXPECT_GE(rec.t, 1.0);
  EXPECT_LE(rec.t, 4.0);
  EXPECT_GT(r.stats.non_ok_ticks, 0);
  // The same wind inside the envelope (0.1 g) is held: never reported.
  v.wind.constant_m_s2 << 0.1 * kGravity_m_s2, 0.0, 0.0;
  rec.t = -1.0;
  const RunResult ok = sim::simulate(cfg, v, hover, none, s, &rec);
  EXPECT_TRUE(ok.ok);
  EXPECT_LT(rec.t, 0.0) << "reported at " << rec.t << " s";
}

}  // namespace
}  // namespace smcmpc
