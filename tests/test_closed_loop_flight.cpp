// The preset to fly, ControllerConfig::flight() (design.hpp, docs/presets.md), against issue
// 25's "must show" on the paper's airframe: hovers in constant wind and with payloads, the
// estimate's settling, a burst beyond the envelope (windup), figure-eights in wind, the issue's
// table of flights against the best of digital(), agile() and digital(SensorNoise) on each, the
// rotors on noisy sensors, and both paper cases. In the harness (sim::simulate, CVODE) and,
// for the hovers, in the test's own loop through the public API (noisy_loop.hpp: the library's
// QuadDynamics by RK4, a Controller, nothing of the harness). Numbers printed with
// SMCMPC_PRINT_FLIGHTS=1; docs/presets.md has them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "closed_loop_checks.hpp"
#include "flight_paths.hpp"
#include "flight_records.hpp"
#include "noisy_loop.hpp"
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
using Cfg = ControllerConfig<double>;
using test::PushX;
using test::Recorder;

constexpr double kG = 9.81;  // [m/s^2]

bool print() { return std::getenv("SMCMPC_PRINT_FLIGHTS") != nullptr; }

/// Issue 25's figure-eight: x = A sin(w t), y = (A/2) sin(2 w t), climbing z = 1 + 0.5 sin(w t)
/// [m], yaw 1.2 sin(w t) [rad]; A = 2.8 m puts the 20 s lap's peak horizontal acceleration at
/// 0.06 g (0.12 g at 14 s, 0.24 g at 10 s).
class IssueEight final : public Trajectory<double> {
 public:
  explicit IssueEight(double period_s, double amplitude_m = 2.8)
      : w_(2.0 * EIGEN_PI / period_s), a_(amplitude_m) {}
  void evaluate(const double& t, TrajectoryPoint<double>& p) const noexcept override {
    const double w = w_, s1 = std::sin(w * t), c1 = std::cos(w * t), s2 = std::sin(2 * w * t),
                 c2 = std::cos(2 * w * t);
    p.pos_m << a_ * s1, a_ / 2 * s2, 1.0 + 0.5 * s1;
    p.vel_m_s << a_ * w * c1, a_ * w * c2, 0.5 * w * c1;
    p.acc_m_s2 << -a_ * w * w * s1, -2 * a_ * w * w * s2, -0.5 * w * w * s1;
    p.yaw_rad = 1.2 * s1;
    p.yaw_rate_rad_s = 1.2 * w * c1;
    p.yaw_acc_rad_s2 = -1.2 * w * w * s1;
  }

 private:
  double w_, a_;
};

struct Flown {
  bool ok = false, lost = false;
  Vec3<double> offset = Vec3<double>::Zero();
  Vec3<double> attitude_offset = Vec3<double>::Zero();       ///< [rad]
  Vec3<double> attitude_estimate = Vec3<double>::Zero();     ///< at the end [rad/s^2]
  Vec3<double> attitude_estimate_sd = Vec3<double>::Zero();  ///< from from_s [rad/s^2]
  double rms = 0.0, limit_fraction = 0.0, dw_mean = 0.0;
};

/// Flies `path` for `duration_s` from its start point in the harness; offset and RMS from
/// `from_s`. The true vehicle: the model with its mass times `mass_factor`, a constant wind,
/// typical sensor noise when `noisy`, and a constant torque [N m] (body frame).
Flown fly(const Cfg& cfg, const Trajectory<double>& path, double duration_s, double from_s,
          const Vec3<double>& wind_m_s2 = Vec3<double>::Zero(), double mass_factor = 1.0,
          bool noisy = false, const Vec3<double>& torque_Nm = Vec3<double>::Zero()) {
  VehicleParams v = VehicleParams::ideal(cfg.quad);
  v.quad.mass_kg *= mass_factor;
  v.wind.constant_m_s2 = wind_m_s2;
  if (noisy) {
    v.noise = SensorNoise<double>::typical();
    v.seed = 1;
  }
  SimSettings s;
  s.duration_s = duration_s;
  s.x0 = StateD::Zero();
  TrajectoryPoint<double> p0;
  path.evaluate(0.0, p0);
  s.x0.head<3>() = p0.pos_m;
  s.x0(state_index::kPsi) = p0.yaw_rad;
  Recorder rec(from_s);
  const ConstantDisturbance<double> torque(Vec3<double>::Zero(), torque_Nm);
  const RunResult r = sim::simulate(cfg, v, path, torque, s, &rec);
  return Flown{r.ok,
               rec.lost,
               rec.offset(),
               rec.attitude_offset(),
               rec.attitude_estimate,
               rec.attitude_estimate_sd(),
               rec.rms(),
               r.stats.rotor_limit_fraction,
               r.stats.rotor_delta_mean_rad_s};
}

const double kDiag = std::sqrt(0.5);

// Hovers of 20 s at (0, 0, 1) m in constant wind of 0.15 g and 0.3 g along x, y and the
// diagonal: the mean position error over the last 5 s and the altitude error below 5 mm each
// (digital() holds 27 mm at 0.15 g and is blown away at 0.3 g; agile() holds 125 / 232 mm).
TEST(ClosedLoopFlight, HoversInConstantWindWithoutAnOffset) {
  const Cfg cfg = Cfg::flight();
  for (const double g : {0.15, 0.3}) {
    for (const Vec3<double>& dir :
         {Vec3<double>(1, 0, 0), Vec3<double>(0, 1, 0), Vec3<double>(kDiag, kDiag, 0)}) {
      const Flown h = fly(cfg, test::HoldPoint(), 20.0, 15.0, g * kG * dir);
      const std::string what = std::to_string(g) + " g along (" + std::to_string(dir(0)) + ", " +
                               std::to_string(dir(1)) + ")";
      if (print()) {
        std::printf("| flight, wind %s | %.4f mm | altitude %.4f mm |\n", what.c_str(),
                    1e3 * h.offset.head<2>().norm(), 1e3 * std::abs(h.offset(2)));
      }
      EXPECT_TRUE(h.ok && !h.lost) << what;
      EXPECT_LT(h.offset.head<2>().norm(), 0.005) << what;
      EXPECT_LT(std::abs(h.offset(2)), 0.005) << what;
    }
  }
}

// Payloads of -30 % and +30 % (the true vehicle's mass; the controller keeps the model), with
// and without 0.15 g of wind: within 5 mm, altitude included.
TEST(ClosedLoopFlight, HoversWithAPayload) {
  const Cfg cfg = Cfg::flight();
  for (const double m : {0.7, 1.3}) {
    for (const double w : {0.0, 0.15}) {
      const Flown h = fly(cfg, test::HoldPoint(), 20.0, 15.0, Vec3<double>(w * kG, 0, 0), m);
      if (print()) {
        std::printf("| flight, mass x%.1f, wind %.2f g | %.4f mm | altitude %.4f mm |\n", m, w,
                    1e3 * h.offset.head<2>().norm(), 1e3 * std::abs(h.offset(2)));
      }
      EXPECT_TRUE(h.ok) << m << " " << w;
      EXPECT_LT(h.offset.head<2>().norm(), 0.005) << m << " " << w;
      EXPECT_LT(std::abs(h.offset(2)), 0.005) << m << " " << w;
      // The altitude is offset-free too (offset_free.altitude): without the vertical estimate
      // the sampled band leaves 1.85 mm.
      EXPECT_LT(std::abs(h.offset(2)), 1e-4) << m << " " << w;
    }
  }
  // flight(typical) on typical sensor noise (the noise design's wider altitude band left
  // digital(SensorNoise) 8.0 mm with +30 %): the mean error over the last 5 s.
  const Cfg noisy = Cfg::flight(SensorNoise<double>::typical());
  for (const double m : {0.7, 1.3}) {
    const Flown h =
        fly(noisy, test::HoldPoint(), 20.0, 15.0, Vec3<double>(0.15 * kG, 0, 0), m, true);
    if (print()) {
      std::printf(
          "| flight(typical), noisy, mass x%.1f, wind 0.15 g | %.4f mm | altitude %.4f mm |\n", m,
          1e3 * h.offset.head<2>().norm(), 1e3 * std::abs(h.offset(2)));
    }
    EXPECT_TRUE(h.ok) << m;
    EXPECT_LT(h.offset.head<2>().norm(), 0.005) << m;
    EXPECT_LT(std::abs(h.offset(2)), 0.005) << m;
  }
}

// The same hovers in the test's own loop through the public API (no harness): a Controller
// from flight(), QuadDynamics of the true vehicle by RK4, the wind a constant force.
TEST(ClosedLoopFlight, OwnLoopHoversInWindAndWithAPayload) {
  const Cfg cfg = Cfg::flight();
  const test::HoldPoint hold;
  struct Case {
    Vec3<double> wind_g;
    double mass;
  };
  for (const Case& c : {Case{Vec3<double>(0.15, 0, 0), 1.0}, Case{Vec3<double>(0, 0.3, 0), 1.0},
                        Case{Vec3<double>(0.3 * kDiag, 0.3 * kDiag, 0), 1.0},
                        Case{Vec3<double>::Zero(), 0.7}, Case{Vec3<double>::Zero(), 1.3}}) {
    test::NoisyLoopSettings s;
    s.duration_s = 20.0;
    s.x0(2) = 1.0;
    s.plant_mass_factor = c.mass;
    s.mean_from_s = 15.0;
    const ConstantDisturbance<double> wind(cfg.quad.mass_kg * c.mass * kG * c.wind_g,
                                           Vec3<double>::Zero());
    const test::NoisyRun r = test::fly_noisy(cfg, hold, wind, State<double>::Zero(), s);
    if (print()) {
      std::printf("| own loop, wind (%.3f, %.3f) g, mass x%.1f | %.4f mm | altitude %.4f mm |\n",
                  c.wind_g(0), c.wind_g(1), c.mass, 1e3 * r.mean_error_m.head<2>().norm(),
                  1e3 * std::abs(r.mean_error_m(2)));
    }
    ASSERT_TRUE(r.ok);
    EXPECT_LT(r.mean_error_m.head<2>().norm(), 0.005);
    EXPECT_LT(std::abs(r.mean_error_m(2)), 0.005);
  }
}

// A constant torque: a centre of mass 1 cm off the rotors' centre along x, along y and both
// (the weight's moment, m g 1 cm), a yaw torque of 0.005 N m (a rotor's drag coefficient 10 %
// off), and all of them in 0.15 g of wind. With offset_free.attitude the estimate cancels it in
// the attitude laws: no attitude offset, and so no position offset. Without it the sampled
// band holds the torque with a surface offset: 1.2 mrad and 0.9 mm for the 1 cm offset. The
// hovers are 30 s (the estimate's time constant is 2 s), the offset the mean over the last 5 s.
TEST(ClosedLoopFlight, HoversWithATorqueWithoutAnOffset) {
  const Cfg cfg = Cfg::flight();
  Cfg without = cfg;
  without.offset_free.attitude = false;
  const double mgl = cfg.quad.mass_kg * kG * 0.01;  // [N m]
  struct Case {
    const char* name;
    Vec3<double> torque_Nm, wind_g;
  };
  for (const Case& c : {Case{"1 cm along x", Vec3<double>(0, mgl, 0), Vec3<double>::Zero()},
                        Case{"1 cm along y", Vec3<double>(-mgl, 0, 0), Vec3<double>::Zero()},
                        Case{"1 cm along both", Vec3<double>(-mgl, mgl, 0), Vec3<double>::Zero()},
                        Case{"yaw 0.005 N m", Vec3<double>(0, 0, 0.005), Vec3<double>::Zero()},
                        Case{"all, wind 0.15 g", Vec3<double>(-mgl, mgl, 0.005),
                             Vec3<double>(0.15 * kDiag, 0.15 * kDiag, 0)}}) {
    const Flown h = fly(cfg, test::HoldPoint(), 30.0, 25.0, kG * c.wind_g, 1.0, false, c.torque_Nm);
    const Flown o =
        fly(without, test::HoldPoint(), 30.0, 25.0, kG * c.wind_g, 1.0, false, c.torque_Nm);
    const Vec3<double> d_true =  // Eqs. (10)-(12)
        disturbance_accel(cfg.quad, Vec3<double>(Vec3<double>::Zero()), c.torque_Nm).tail<3>();
    if (print()) {
      std::printf(
          "| flight, torque %s | %.4f mm, attitude %.4f mrad, yaw %.4f mrad | without the "
          "estimate %.4f mm, %.4f mrad, yaw %.4f mrad | estimate error %.2e rad/s^2 |\n",
          c.name, 1e3 * h.offset.norm(), 1e3 * h.attitude_offset.head<2>().norm(),
          1e3 * std::abs(h.attitude_offset(2)), 1e3 * o.offset.norm(),
          1e3 * o.attitude_offset.head<2>().norm(), 1e3 * std::abs(o.attitude_offset(2)),
          (h.attitude_estimate - d_true).norm());
    }
    EXPECT_TRUE(h.ok && !h.lost && o.ok) << c.name;
    EXPECT_LT(h.offset.norm(), 1e-5) << c.name;
    EXPECT_LT(h.attitude_offset.norm(), 1e-5) << c.name;
    EXPECT_LT((h.attitude_estimate - d_true).norm(), 1e-3) << c.name;
    // The torque does leave an offset without the estimate (the check is not vacuous).
    EXPECT_GT(o.attitude_offset.norm(), 1e-4) << c.name;
  }
  // flight(typical) on typical sensor noise with the 1 cm offset along both and the wind: the
  // mean error over the last 5 s (23.8 mm without the estimate: the noise design's wider band
  // holds the torque 32 mrad off), and the estimate's scatter well below the torque.
  const Cfg noisy = Cfg::flight(SensorNoise<double>::typical());
  Cfg noisy_without = noisy;
  noisy_without.offset_free.attitude = false;
  const Vec3<double> tau(-mgl, mgl, 0.005), wind = 0.15 * kG * Vec3<double>(kDiag, kDiag, 0);
  const Flown n = fly(noisy, test::HoldPoint(), 30.0, 25.0, wind, 1.0, true, tau);
  const Flown nw = fly(noisy_without, test::HoldPoint(), 30.0, 25.0, wind, 1.0, true, tau);
  if (print()) {
    std::printf(
        "| flight(typical), noisy, torque all, wind 0.15 g | %.4f mm, attitude %.4f mrad, yaw "
        "%.4f mrad | without the estimate %.4f mm, %.4f mrad, yaw %.4f mrad | estimate sd %.3f "
        "%.3f %.3f rad/s^2 of %.2f %.2f %.2f |\n",
        1e3 * n.offset.norm(), 1e3 * n.attitude_offset.head<2>().norm(),
        1e3 * std::abs(n.attitude_offset(2)), 1e3 * nw.offset.norm(),
        1e3 * nw.attitude_offset.head<2>().norm(), 1e3 * std::abs(nw.attitude_offset(2)),
        n.attitude_estimate_sd(0), n.attitude_estimate_sd(1), n.attitude_estimate_sd(2),
        tau(0) / noisy.quad.Ixx_kgm2, tau(1) / noisy.quad.Iyy_kgm2, tau(2) / noisy.quad.Izz_kgm2);
  }
  ASSERT_TRUE(n.ok && nw.ok);
  EXPECT_LT(n.offset.norm(), 0.005);
  EXPECT_LT(n.attitude_offset.norm(), 0.5 * nw.attitude_offset.norm());
  EXPECT_LT(n.attitude_estimate_sd(0), 0.05 * std::abs(tau(0) / noisy.quad.Ixx_kgm2));
}

// A wind step of 0.15 g at t = 2 s: the estimate is within 5 % of it within 3 s of the step.
TEST(ClosedLoopFlight, TheEstimateSettlesWithinThreeSecondsOfAWindStep) {
  const Cfg cfg = Cfg::flight();
  const VehicleParams v = VehicleParams::ideal(cfg.quad);
  const double a = 0.15 * kG;
  const PushX step(v.quad.mass_kg * a, 2.0, std::numeric_limits<double>::infinity());
  Recorder rec(15.0);
  SimSettings s;
  s.duration_s = 10.0;
  s.x0 = StateD::Zero();
  s.x0(2) = 1.0;
  ASSERT_TRUE(sim::simulate(cfg, v, test::HoldPoint(), step, s, &rec).ok);
  const double settled = rec.settled_s(a, 0.05 * a);
  if (print()) std::printf("| flight, wind step: settled %.3f s after it |\n", settled - 2.0);
  EXPECT_GE(settled, 2.0);
  EXPECT_LE(settled - 2.0, 3.0);
}

// Windup: 0.15 g of wind with 2 s of 0.45 g more along x (0.6 g, beyond the envelope): back
// within 1 cm of the point within 5 s of the burst's end, no overshoot past it beyond 0.3 m.
TEST(ClosedLoopFlight, ABurstBeyondTheEnvelopeDoesNotWindUp) {
  const Cfg cfg = Cfg::flight();
  VehicleParams v = VehicleParams::ideal(cfg.quad);
  v.wind.constant_m_s2 << 0.15 * kG, 0.0, 0.0;
  const PushX burst(v.quad.mass_kg * 0.45 * kG, 8.0, 10.0);
  Recorder rec(19.0, 10.0);
  SimSettings s;
  s.duration_s = 20.0;
  s.x0 = StateD::Zero();
  s.x0(2) = 1.0;
  const RunResult r = sim::simulate(cfg, v, test::HoldPoint(), burst, s, &rec);
  ASSERT_TRUE(r.ok) << r.error;
  if (print()) {
    std::printf("| flight, burst: back within 1 cm %.3f s after it, overshoot %.4f m |\n",
                rec.last_outside_s - 10.0, -std::min(rec.min_x, 0.0));
  }
  EXPECT_LE(rec.last_outside_s - 10.0, 5.0);
  EXPECT_LE(-rec.min_x, 0.3);
  // The move sits on its bound during the burst and is reported so (the loss-of-control
  // criterion reads it), and leaves it once the burst is over.
  const auto during = std::count_if(rec.limited_t.begin(), rec.limited_t.end(),
                                    [](double t) { return t >= 8.5 && t < 10.0; });
  EXPECT_GT(during, 1000) << "ticks on the bound during the burst's last 1.5 s";
  EXPECT_TRUE(rec.limited_t.empty() || rec.limited_t.back() < 15.0);
}

// The 20 s and 10 s eights in 0.15 g and 0.3 g of wind along x, y and the diagonal against the
// same flight without wind, the flat 4 m x 2 m eight and the issue's (climbing, yaw 1.2 rad):
// at most 1.2x (the issue's bound). Measured 0.95x-1.07x; calm 0.14 / 0.19 mm (20 s) and
// 0.39 / 0.65 mm (10 s). Before the estimate was filtered in m/s^2 with the ticks' thrust and
// the move made the exact thrust direction (disturbance_observer.hpp, Controller::
// move_from_plan), the wind added up to 0.64 mm (20 s) and 4.4 mm (10 s; 0.3 g along y, the
// eight's double-frequency axis), up to 6.3x. Without the reference rates from the yaw
// (ReferenceRates::kFromYaw) the issue's eight lost 2-4 mm in wind: the tilt held against it
// must turn in the body frame as the vehicle yaws (docs/presets.md).
TEST(ClosedLoopFlight, FigureEightsInWindTrackAsWithout) {
  const Cfg cfg = Cfg::flight();
  for (const double T : {20.0, 10.0}) {
    const LissajousTrajectory<double> flat(figure_eight(4.0, 2.0, T, Vec3<double>(0, 0, 1)));
    const IssueEight yawing(T);
    const double calm_flat = fly(cfg, flat, 2 * T, 5.0).rms;
    const double calm_yawing = fly(cfg, yawing, 2 * T, 5.0).rms;
    for (const double g : {0.15, 0.3}) {
      for (const Vec3<double>& dir :
           {Vec3<double>(1, 0, 0), Vec3<double>(0, 1, 0), Vec3<double>(kDiag, kDiag, 0)}) {
        const Flown f = fly(cfg, flat, 2 * T, 5.0, g * kG * dir);
        const Flown y = fly(cfg, yawing, 2 * T, 5.0, g * kG * dir);
        if (print()) {
          std::printf(
              "| eight %.0f s, wind %.2f g (%.2f, %.2f) | flat %.3f mm (%.2fx) | yawing %.3f mm "
              "(%.2fx) |\n",
              T, g, dir(0), dir(1), 1e3 * f.rms, f.rms / calm_flat, 1e3 * y.rms,
              y.rms / calm_yawing);
        }
        EXPECT_TRUE(f.ok && y.ok);
        EXPECT_LE(f.rms, 1.2 * calm_flat) << T << " s, " << g << " g along " << dir.transpose();
        EXPECT_LE(y.rms, 1.2 * calm_yawing) << T << " s, " << g << " g along " << dir.transpose();
      }
    }
  }
}

// Issue 25's table, each flight flown with digital(), agile() and (on the noisy flight, and for
// the payload) digital(SensorNoise): flight()'s position RMS at most 1.1x the best of them. On
// the noisy eight flight(SensorNoise::typical()) flies, with the rotors at a limit on < 2 % of
// the ticks and a mean |dw| < 5 rad/s per tick.
TEST(ClosedLoopFlight, NoWorseThanTheBestPresetOnEachFlightOfTheIssue) {
  const SensorNoise<double> noise = SensorNoise<double>::typical();
  const Cfg digital = Cfg::digital(), agile = Cfg::agile(), quiet = Cfg::digital(noise);
  const Cfg flight = Cfg::flight(), flight_noisy = Cfg::flight(noise);
  const Vec3<double> wind15(1.5, -0.75, 0.0), wind33(0.33 * kG, 0.0, 0.0), none(0, 0, 0);
  struct Row {
    std::string name;
    std::function<Flown(const Cfg&)> fly_it;
    bool noisy;
  };
  const IssueEight e20(20.0), e14(14.0), e10(10.0), e8(8.0);
  const test::HoldPoint hold;
  const std::vector<Row> rows = {
      {"eight 20 s", [&](const Cfg& c) { return fly(c, e20, 40.0, 5.0); }, false},
      {"eight 14 s", [&](const Cfg& c) { return fly(c, e14, 28.0, 5.0); }, false},
      {"eight 10 s", [&](const Cfg& c) { return fly(c, e10, 20.0, 5.0); }, false},
      {"hover, wind 0.15 g", [&](const Cfg& c) { return fly(c, hold, 20.0, 5.0, wind15); }, false},
      {"hover, wind 0.33 g", [&](const Cfg& c) { return fly(c, hold, 20.0, 5.0, wind33); }, false},
      {"eight 8 s, wind 0.33 g", [&](const Cfg& c) { return fly(c, e8, 16.0, 5.0, wind33); },
       false},
      {"hover, payload +30 %", [&](const Cfg& c) { return fly(c, hold, 20.0, 5.0, none, 1.3); },
       false},
      {"eight 20 s, typical noise",
       [&](const Cfg& c) { return fly(c, e20, 40.0, 5.0, none, 1.0, true); }, true},
  };
  for (const Row& row : rows) {
    const Flown d = row.fly_it(digital), a = row.fly_it(agile), q = row.fly_it(quiet);
    const Flown f = row.fly_it(row.noisy ? flight_noisy : flight);
    double best = std::min(d.ok ? d.rms : 1e9, a.ok ? a.rms : 1e9);
    // digital(SensorNoise) is the noisy sensors' preset: it competes on the noisy flight.
    if (row.noisy) best = std::min(best, q.ok ? q.rms : 1e9);
    if (print()) {
      std::printf(
          "| %s | digital %.2f | agile %.2f | digital(noise) %.2f | flight %.2f mm | limit %.4f "
          "| |dw| %.2f |\n",
          row.name.c_str(), 1e3 * d.rms, 1e3 * a.rms, 1e3 * q.rms, 1e3 * f.rms, f.limit_fraction,
          f.dw_mean);
    }
    ASSERT_TRUE(f.ok) << row.name;
    EXPECT_FALSE(f.lost) << row.name;
    EXPECT_LE(f.rms, 1.1 * best) << row.name;
    if (row.noisy) {
      EXPECT_LT(f.limit_fraction, 0.02) << row.name;
      EXPECT_LT(f.dw_mean, 5.0) << row.name;
    }
  }
}

// Both paper cases (labelled full): x and y IAE at most 0.75x the paper's Tables 4-5, z no
// worse than paper mode's.
TEST(FullClosedLoopFlight, PaperCases) {
  SMCMPC_REQUIRE_FULL_RUNS();
  for (const sim::PaperCase pc : {sim::PaperCase::kHelix, sim::PaperCase::kWaypoints}) {
    const RunResult& f = test::full_flight(pc, sim::Preset::kFlight).result;
    const RunResult& p = test::full_flight(pc, sim::Preset::kPaper).result;
    ASSERT_TRUE(f.ok && p.ok);
    const sim::Iae& table = sim::paper_case(pc).paper_iae;
    if (print()) {
      std::printf("| flight %s | x %.4f (%.2fx) | y %.4f (%.2fx) | z %.6f (paper mode %.6f) |\n",
                  pc == sim::PaperCase::kHelix ? "I" : "II", f.iae[0], f.iae[0] / table[0],
                  f.iae[1], f.iae[1] / table[1], f.iae[2], p.iae[2]);
    }
    EXPECT_LE(f.iae[0], 0.75 * table[0]);
    EXPECT_LE(f.iae[1], 0.75 * table[1]);
    EXPECT_LE(f.iae[2], p.iae[2]);
  }
}

}  // namespace
}  // namespace smcmpc
