// Case II (waypoints, 80 s) end to end in the harness: the IAE bounds against Table 5, the
// digital preset against paper mode, the chattering plain 1 kHz law, and integrator accuracy.
// Full* tests fly the whole case; the others are shortened (see closed_loop_checks.hpp).
#include "alloc_counter.hpp"
#include "closed_loop_checks.hpp"

namespace {

using namespace smcmpc;
using namespace smcmpc::sim;
using namespace smcmpc::test;

constexpr PaperCase kCase = PaperCase::kWaypoints;

/// The whole flight with preset `p`, flown once per process (ctest runs each test alone).
const Flight& full_flight(Preset p) {
  if (p == Preset::kPaper) {
    static const Flight paper = fly_case(kCase, Preset::kPaper, 0);
    return paper;
  }
  if (p == Preset::kDigital) {
    static const Flight digital = fly_case(kCase, Preset::kDigital, 0);
    return digital;
  }
  static const Flight plain = fly_case(kCase, Preset::kPlainSampled, 0);
  return plain;
}

TEST(ClosedLoopCase2, EveryPresetFliesAShortRun) {
  for (Preset p : {Preset::kDigital, Preset::kPaper, Preset::kPlainSampled}) {
    const Flight f = fly_case(kCase, p, 1.5);
    ASSERT_TRUE(f.result.ok) << to_string(p) << ": " << f.result.error;
    EXPECT_EQ(f.result.stats.ticks, 1500) << to_string(p);
    EXPECT_EQ(f.result.stats.mpc_steps, 150) << to_string(p);
    EXPECT_DOUBLE_EQ(f.result.stats.sim_time_s, 1.5);
    for (double v : f.result.iae) {
      EXPECT_TRUE(std::isfinite(v) && v > 0.0) << to_string(p) << ": " << iae_string(f.result.iae);
    }
    // The start error is 1.5 m in x (x(0) = -1, x_r(0) = 0.5) and 1 m in z: over 1.5 s the x
    // IAE is of order 1.5.
    EXPECT_GT(f.result.iae[0], 0.7) << to_string(p);
    EXPECT_LT(f.result.iae[0], 2.5) << to_string(p);
  }
}

TEST(ClosedLoopCase2, CvodeMatchesRk4InSampledModeShort) {
  IntegratorSettings tight;
  tight.rtol = 1e-10;
  tight.atol = 1e-12;
  IntegratorSettings rk4;
  rk4.kind = IntegratorKind::kRk4;
  rk4.rk4_step_s = 1e-4;
  const Flight a = fly_case(kCase, Preset::kDigital, 2.0, tight, true);
  const Flight b = fly_case(kCase, Preset::kDigital, 2.0, rk4, true);
  ASSERT_TRUE(a.result.ok && b.result.ok);
  EXPECT_LT(max_position_gap(a.pos, b.pos), 1e-6);
}

TEST(ClosedLoopCase2, TighterRtolKeepsIaeShort) {
  IntegratorSettings tight;
  tight.rtol = 1e-10;
  tight.atol = 1e-12;
  for (Preset p : {Preset::kDigital, Preset::kPaper}) {
    const Flight a = fly_case(kCase, p, 2.0);
    const Flight b = fly_case(kCase, p, 2.0, tight);
    ASSERT_TRUE(a.result.ok && b.result.ok);
    expect_iae_within(a.result.iae, b.result.iae, {0, 1, 2, 3, 4, 5}, 1e-3, to_string(p));
  }
}

TEST(ClosedLoopCase2, IntegratorFailureEndsTheRunWithFlagAndTime) {
  IntegratorSettings starved;
  starved.max_steps = 1;
  starved.rtol = 1e-12;
  starved.atol = 1e-14;
  const Flight f = fly_case(kCase, Preset::kPaper, 1.0, starved);
  EXPECT_FALSE(f.result.ok);
  EXPECT_NE(f.result.error.find("CV_TOO_MUCH_WORK"), std::string::npos) << f.result.error;
  EXPECT_NE(f.result.error.find("t = "), std::string::npos) << f.result.error;
  EXPECT_LT(f.result.stats.ticks, 1000);
}

TEST(FullClosedLoopCase2, PaperModeMatchesTable5) {
  SMCMPC_REQUIRE_FULL_RUNS();
  const RunResult& r = full_flight(Preset::kPaper).result;
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.stats.ticks, 80000);
  // x, y, z, phi, theta within 6 % of Table 5 (psi differs; see docs/results.md).
  expect_iae_within(r.iae, paper_case(kCase).paper_iae, {0, 1, 2, 3, 4}, 0.06, "paper mode");
}

TEST(FullClosedLoopCase2, DigitalPresetFliesCleanNearPaperMode) {
  SMCMPC_REQUIRE_FULL_RUNS();
  const RunResult& d = full_flight(Preset::kDigital).result;
  const RunResult& p = full_flight(Preset::kPaper).result;
  ASSERT_TRUE(d.ok && p.ok) << d.error << p.error;
  EXPECT_LT(d.stats.rotor_saturation_fraction, 0.02);
  expect_iae_within(d.iae, p.iae, {0, 1, 3, 4}, 0.05, "digital vs paper mode");
}

TEST(FullClosedLoopCase2, PlainSampledPaperLawChatters) {
  SMCMPC_REQUIRE_FULL_RUNS();
  const RunResult& c = full_flight(Preset::kPlainSampled).result;
  const RunResult& d = full_flight(Preset::kDigital).result;
  EXPECT_GT(c.stats.rotor_saturation_fraction, 0.5) << "ERRATA E9: period-2 chatter expected";
  EXPECT_GT(c.stats.rotor_saturation_fraction, 20 * d.stats.rotor_saturation_fraction);
}

TEST(FullClosedLoopCase2, CvodeMatchesRk4InSampledMode) {
  SMCMPC_REQUIRE_FULL_RUNS();
  IntegratorSettings tight;
  tight.rtol = 1e-10;
  tight.atol = 1e-12;
  IntegratorSettings rk4;
  rk4.kind = IntegratorKind::kRk4;
  rk4.rk4_step_s = 1e-4;
  const Flight a = fly_case(kCase, Preset::kDigital, 0, tight, true);
  const Flight b = fly_case(kCase, Preset::kDigital, 0, rk4, true);
  ASSERT_TRUE(a.result.ok && b.result.ok);
  EXPECT_LT(max_position_gap(a.pos, b.pos), 1e-6);
}

TEST(FullClosedLoopCase2, TighterRtolMovesNoIaeByMoreThanATenthOfAPercent) {
  SMCMPC_REQUIRE_FULL_RUNS();
  IntegratorSettings tight;
  tight.rtol = 1e-10;
  tight.atol = 1e-12;
  for (Preset p : {Preset::kDigital, Preset::kPaper}) {
    const Flight b = fly_case(kCase, p, 0, tight);
    ASSERT_TRUE(b.result.ok) << b.result.error;
    expect_iae_within(full_flight(p).result.iae, b.result.iae, {0, 1, 2, 3, 4, 5}, 1e-3,
                      to_string(p));
  }
}

}  // namespace
