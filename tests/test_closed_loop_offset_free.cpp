// The offset-free outer loop (ControllerConfig::offset_free, disturbance_observer.hpp) flown in
// the harness on the paper's airframe: hovers in a constant wind along x, along y and
// diagonally (0.15 g with digital() and agile(), 0.3 g with agile(), whose envelope holds it),
// a wind step (how fast the estimate settles), payloads of -30 % and +30 %, a burst beyond
// what the envelope holds (windup), figure-eights in wind against the same flight without, and
// both paper cases (offset-free must not cost what the presets give there). Each flight's
// numbers are printed with SMCMPC_PRINT_FLIGHTS=1; docs/offset-free.md has them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "closed_loop_checks.hpp"
#include "flight_paths.hpp"
#include "flight_records.hpp"
#include "sim/run/cases.hpp"
#include "sim/run/simulator.hpp"
#include "smcmpc/controller.hpp"

namespace smcmpc {
namespace {

using sim::RunResult;
using sim::SimSettings;
using sim::StateD;
using sim::TickObserver;
using sim::TickRecord;
using sim::VehicleParams;
using test::HoldPoint;
using test::PushX;
using test::Recorder;

constexpr double kG = 9.81;  // [m/s^2]

bool print() { return std::getenv("SMCMPC_PRINT_FLIGHTS") != nullptr; }

ControllerConfig<double> preset(bool agile, bool offset_free) {
  ControllerConfig<double> c =
      agile ? ControllerConfig<double>::agile() : ControllerConfig<double>::digital();
  c.offset_free.enabled = offset_free;
  return c;
}

SimSettings hover_settings(double duration_s) {
  SimSettings s;
  s.duration_s = duration_s;
  s.x0 = StateD::Zero();
  s.x0(2) = 1.0;
  return s;
}

struct Hover {
  bool ok = false, lost = false;
  Vec3<double> offset = Vec3<double>::Zero();
  double rms = 0.0;
};

/// 20 s hover at (0, 0, 1) m in a constant wind `wind_m_s2`, the vehicle's mass times
/// `mass_factor`; offset and RMS over the last 5 s.
Hover hover(const ControllerConfig<double>& cfg, const Vec3<double>& wind_m_s2,
            double mass_factor = 1.0) {
  VehicleParams v = VehicleParams::ideal(cfg.quad);
  v.quad.mass_kg *= mass_factor;
  v.wind.constant_m_s2 = wind_m_s2;
  Recorder rec(15.0);
  const HoldPoint hold;
  const NoDisturbance<double> none;
  const RunResult r = sim::simulate(cfg, v, hold, none, hover_settings(20.0), &rec);
  return Hover{r.ok, rec.lost, rec.offset(), rec.rms()};
}

// Constant wind along x, y and the diagonal: offset-free, the mean position error over the
// last 5 s and the altitude error are below 5 mm each with digital() at 0.15 g and agile() at
// 0.15 g and 0.3 g (more than the paper's box of 0.2 g holds: only the envelope does). Without
// the estimate the same hovers hold an offset (digital 0.15 g: 24 mm; agile 0.15 g: 112 mm,
// 0.3 g: 229 mm, measured), checked to be above 15 mm here.
TEST(ClosedLoopOffsetFree, HoversInAConstantWindWithoutAnOffset) {
  struct Case {
    bool agile;
    double g;
  };
  const double s = std::sqrt(0.5);
  for (const Case c : {Case{false, 0.15}, Case{true, 0.15}, Case{true, 0.3}}) {
    for (const Vec3<double>& dir :
         {Vec3<double>(1, 0, 0), Vec3<double>(0, 1, 0), Vec3<double>(s, s, 0)}) {
      const Vec3<double> wind = c.g * kG * dir;
      const Hover on = hover(preset(c.agile, true), wind);
      const Hover off = hover(preset(c.agile, false), wind);
      const std::string what = std::string(c.agile ? "agile" : "digital") + " wind " +
                               std::to_string(c.g) + " g along (" + std::to_string(dir(0)) + ", " +
                               std::to_string(dir(1)) + ")";
      if (print()) {
        std::printf("| %s | %.3f | %.3f | %.4f | %.1f |\n", what.c_str(),
                    1e3 * on.offset.head<2>().norm(), 1e3 * std::abs(on.offset(2)), 1e3 * on.rms,
                    1e3 * off.offset.head<2>().norm());
      }
      EXPECT_TRUE(on.ok && off.ok) << what;
      EXPECT_FALSE(on.lost) << what;
      EXPECT_LT(on.offset.head<2>().norm(), 0.005) << what;
      EXPECT_LT(std::abs(on.offset(2)), 0.005) << what;
      EXPECT_GT(off.offset.head<2>().norm(), 0.015) << what << ": no offset to remove?";
    }
  }
}

// On noisy sensors (typical: 5 mm, 2 cm/s, 2 mrad, 0.01 rad/s) with the noise-aware
// digital(SensorNoise) in a 0.15 g wind along x: the estimate takes the offset from 27 mm to a
// few millimetres (below 5 mm) without making the rotors busier (limit on < 2 % of ticks, mean
// |dw| < 5 rad/s per tick; measured 3.0 mm, 0 %, 2.85 rad/s against 2.83 without). What is
// left is the paper's box, not the estimate: the noisy move swings about -0.15 with a sigma of
// 0.05 and sits on the box's -0.2 on 40 % of the outer steps, so its mean needs a small error
// to hold (seeds 1-7: 1.9-4.2 mm, all toward the wind).
TEST(ClosedLoopOffsetFree, HoversInWindOnNoisySensors) {
  const SensorNoise<double> noise = SensorNoise<double>::typical();
  for (const bool on : {false, true}) {
    ControllerConfig<double> cfg = ControllerConfig<double>::digital(noise);
    cfg.offset_free.enabled = on;
    VehicleParams v = VehicleParams::ideal(cfg.quad);
    v.noise = noise;
    v.seed = 1;
    v.wind.constant_m_s2 << 0.15 * kG, 0.0, 0.0;
    Recorder rec(15.0);
    const NoDisturbance<double> none;
    const RunResult r = sim::simulate(cfg, v, HoldPoint(), none, hover_settings(20.0), &rec);
    ASSERT_TRUE(r.ok);
    if (print()) {
      std::printf("| noisy, offset-free %s | offset %.2f mm | limit %.4f | mean |dw| %.2f |\n",
                  on ? "on" : "off", 1e3 * rec.offset().head<2>().norm(),
                  r.stats.rotor_limit_fraction, r.stats.rotor_delta_mean_rad_s);
    }
    if (on) {
      EXPECT_LT(rec.offset().head<2>().norm(), 0.005);
      EXPECT_LT(r.stats.rotor_limit_fraction, 0.02);
      EXPECT_LT(r.stats.rotor_delta_mean_rad_s, 5.0);
    } else {
      EXPECT_GT(rec.offset().head<2>().norm(), 0.015);
    }
  }
}

// Payloads of -30 % and +30 % (the plant's mass; the controller keeps its model): offset-free
// hovers hold the point within 5 mm, altitude included, with and without a 0.15 g wind.
TEST(ClosedLoopOffsetFree, HoversWithAPayload) {
  for (const bool agile : {false, true}) {
    for (const double m : {0.7, 1.3}) {
      for (const double w : {0.0, 0.15}) {
        const Hover h = hover(preset(agile, true), Vec3<double>(w * kG, 0, 0), m);
        const std::string what = std::string(agile ? "agile" : "digital") + " mass x" +
                                 std::to_string(m) + " wind " + std::to_string(w) + " g";
        if (print()) {
          std::printf("| %s | %.3f | %.3f |\n", what.c_str(), 1e3 * h.offset.head<2>().norm(),
                      1e3 * std::abs(h.offset(2)));
        }
        EXPECT_TRUE(h.ok) << what;
        EXPECT_LT(h.offset.head<2>().norm(), 0.005) << what;
        EXPECT_LT(std::abs(h.offset(2)), 0.005) << what;
      }
    }
  }
}

// A wind step of 0.15 g at t = 2 s: the estimate is within 5 % of it from 3 s after the step
// on (time constant 0.5 s: 5 % after 1.5 s on the model itself).
TEST(ClosedLoopOffsetFree, TheEstimateSettlesWithinThreeSecondsOfAWindStep) {
  for (const bool agile : {false, true}) {
    const ControllerConfig<double> cfg = preset(agile, true);
    const VehicleParams v = VehicleParams::ideal(cfg.quad);
    const double a = 0.15 * kG;
    const PushX step(v.quad.mass_kg * a, 2.0, std::numeric_limits<double>::infinity());
    Recorder rec(15.0);
    const RunResult r = sim::simulate(cfg, v, HoldPoint(), step, hover_settings(10.0), &rec);
    ASSERT_TRUE(r.ok);
    const double settled = rec.settled_s(a, 0.05 * a);
    if (print()) {
      std::printf("| %s wind step: estimate within 5 %% from %.3f s after the step |\n",
                  agile ? "agile" : "digital", settled - 2.0);
    }
    EXPECT_GE(settled, 2.0);
    EXPECT_LE(settled - 2.0, 3.0) << (agile ? "agile" : "digital");
  }
}

// Windup: a hover in 0.15 g of wind with 2 s of more wind along x on top, beyond what the box
// holds: agile() 0.45 g more (0.6 g in all; its envelope holds about 0.5 g), digital() 0.1 g
// more (0.25 g against the paper's box of 0.2 g; a 0.6 g burst blows digital() away whatever
// the estimate does: 2 s at 0.4 g net leave it at 7.8 m/s with 0.05 g to brake). After the
// burst the vehicle does not overshoot past the point (to -x) by more than 0.3 m (the estimate,
// bounded by the box, has nothing to unwind) and is back within 1 cm of it within 5 s (agile;
// digital: 10 s, its box leaves 0.05 g beside the wind to brake the 1 m/s the burst gave it;
// measured 2.5 s and 8.6 s).
TEST(ClosedLoopOffsetFree, ABurstBeyondTheEnvelopeDoesNotWindUp) {
  for (const bool agile : {false, true}) {
    const ControllerConfig<double> cfg = preset(agile, true);
    VehicleParams v = VehicleParams::ideal(cfg.quad);
    v.wind.constant_m_s2 << 0.15 * kG, 0.0, 0.0;
    const PushX burst(v.quad.mass_kg * (agile ? 0.45 : 0.1) * kG, 8.0, 10.0);
    Recorder rec(19.0, 10.0);
    const RunResult r = sim::simulate(cfg, v, HoldPoint(), burst, hover_settings(20.0), &rec);
    const std::string what = agile ? "agile" : "digital";
    ASSERT_TRUE(r.ok) << what << ": " << r.error;
    if (print()) {
      std::printf(
          "| %s burst: back within 1 cm %.3f s after it, overshoot %.4f m, final %.4f m |\n",
          what.c_str(), rec.last_outside_s - 10.0, -std::min(rec.min_x, 0.0), rec.offset().norm());
    }
    EXPECT_LE(rec.last_outside_s - 10.0, agile ? 5.0 : 10.0) << what;
    EXPECT_LE(-rec.min_x, 0.3) << what;
    EXPECT_LT(rec.offset().norm(), 0.01) << what;
  }
}

/// Position RMS [m] of a figure-eight (4 m x 2 m at 1 m, period T, two laps, measured after
/// the first 5 s) in a constant wind along x.
double eight_rms(const ControllerConfig<double>& cfg, double period_s, double wind_g) {
  VehicleParams v = VehicleParams::ideal(cfg.quad);
  v.wind.constant_m_s2 << wind_g * kG, 0.0, 0.0;
  const LissajousTrajectory<double> eight(figure_eight(4.0, 2.0, period_s, Vec3<double>(0, 0, 1)));
  Recorder rec(5.0);
  const NoDisturbance<double> none;
  const RunResult r = sim::simulate(cfg, v, eight, none, hover_settings(2.0 * period_s), &rec);
  EXPECT_TRUE(r.ok);
  return rec.rms();
}

// Figure-eights of 20 s (0.06 g) and 10 s (0.24 g) in a constant wind: with the estimate,
// position RMS at most 1.2x the same flight without wind. agile(): 0.15 g and 0.3 g, both
// periods. digital(): the 20 s eight in 0.1 g (0.16 g in all, inside the paper's box of 0.2 g;
// in 0.15 g its peaks need 0.21 g and it tracks at 4.0 mm against 0.62 mm calm, measured,
// still 6x better than without the estimate).
TEST(ClosedLoopOffsetFree, FigureEightsInWindTrackAsWithout) {
  struct Case {
    bool agile;
    double period_s, wind_g;
  };
  for (const Case c : {Case{false, 20.0, 0.1}, Case{true, 20.0, 0.15}, Case{true, 10.0, 0.15},
                       Case{true, 20.0, 0.3}, Case{true, 10.0, 0.3}}) {
    const ControllerConfig<double> cfg = preset(c.agile, true);
    const double calm = eight_rms(cfg, c.period_s, 0.0);
    const double windy = eight_rms(cfg, c.period_s, c.wind_g);
    const double plain = eight_rms(preset(c.agile, false), c.period_s, c.wind_g);
    const std::string what = std::string(c.agile ? "agile" : "digital") + " eight " +
                             std::to_string(c.period_s) + " s wind " + std::to_string(c.wind_g);
    if (print()) {
      std::printf("| %s | calm %.2f mm | wind %.2f mm | wind, no estimate %.2f mm |\n",
                  what.c_str(), 1e3 * calm, 1e3 * windy, 1e3 * plain);
    }
    EXPECT_LE(windy, 1.2 * calm) << what;
  }
}

// The paper's cases (60 s and 80 s: labelled full): with the estimate the IAE of x and y stay
// within 5 % of the same preset without it, and z within 10 %.
TEST(FullClosedLoopOffsetFree, PaperCasesAsWithoutTheEstimate) {
  SMCMPC_REQUIRE_FULL_RUNS();
  for (const bool agile : {false, true}) {
    for (const sim::PaperCase pc : {sim::PaperCase::kHelix, sim::PaperCase::kWaypoints}) {
      const RunResult off = test::fly_case(pc, preset(agile, false));
      const RunResult on = test::fly_case(pc, preset(agile, true));
      ASSERT_TRUE(off.ok && on.ok);
      if (print()) {
        std::printf("| %s %s | x %.4f -> %.4f | y %.4f -> %.4f | z %.6f -> %.6f |\n",
                    agile ? "agile" : "digital", pc == sim::PaperCase::kHelix ? "I" : "II",
                    off.iae[0], on.iae[0], off.iae[1], on.iae[1], off.iae[2], on.iae[2]);
      }
      EXPECT_LE(on.iae[0], 1.05 * off.iae[0]);
      EXPECT_LE(on.iae[1], 1.05 * off.iae[1]);
      EXPECT_LE(on.iae[2], 1.10 * off.iae[2]);
    }
  }
}

}  // namespace
}  // namespace smcmpc
