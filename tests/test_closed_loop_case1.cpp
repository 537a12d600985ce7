// Case I (helix, 60 s) end to end in the harness: the IAE bounds against Table 4, the
// digital preset against paper mode, the chattering plain 1 kHz law, and integrator accuracy.
// Full* tests fly the whole case; the others are shortened. The checks themselves are in
// closed_loop_checks.hpp, shared with the other case.
#include <limits>
#include <string>

#include "closed_loop_checks.hpp"

namespace {

using namespace smcmpc::sim;
using namespace smcmpc::test;

constexpr PaperCase kCase = PaperCase::kHelix;

TEST(ClosedLoopCase1, EveryPresetFliesAShortRun) {
  // The start error is 2 m in x (x(0) = -1, x_r(0) = 1): over 1.5 s the x IAE is of order 2.
  check_every_preset_flies_short(kCase, 1.0, 3.5);
}

TEST(ClosedLoopCase1, CvodeMatchesRk4InSampledModeShort) { check_cvode_matches_rk4(kCase, 2.0); }

TEST(ClosedLoopCase1, TighterRtolKeepsIaeShort) { check_tighter_rtol_keeps_iae(kCase, 2.0); }

TEST(ClosedLoopCase1, IntegratorFailureEndsTheRunWithFlagAndTime) {
  check_integrator_failure_is_reported(kCase);
}

// The run's length is the simulator's setting, not the trajectory's: a run without one (the
// default 0), a negative or an infinite one is a ConfigError naming sim.duration_s.
TEST(SimDuration, MissingDurationIsAnErrorNamingTheField) {
  const auto traj = make_trajectory(kCase);
  const smcmpc::NoDisturbance<double> calm;
  const FlightSetup setup = make_setup(Preset::kDigital);
  for (const double d : {0.0, -1.0, std::numeric_limits<double>::infinity()}) {
    SimSettings s;
    s.duration_s = d;
    try {
      (void)simulate(setup.cfg, *traj, calm, s);
      ADD_FAILURE() << "no error for duration_s = " << d;
    } catch (const smcmpc::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("sim.duration_s"), std::string::npos) << e.what();
    }
  }
  SimSettings s;
  s.duration_s = 0.05;
  EXPECT_TRUE(simulate(setup.cfg, *traj, calm, s).ok);
}

TEST(FullClosedLoopCase1, PaperModeMatchesTable4) {
  SMCMPC_REQUIRE_FULL_RUNS();
  // x, y, phi, theta within 6 % of Table 4 (z and psi differ; see docs/results.md).
  check_paper_mode_matches_table(kCase, {0, 1, 3, 4});
}

TEST(FullClosedLoopCase1, DigitalPresetFliesCleanNearPaperMode) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_digital_flies_clean_near_paper_mode(kCase);
}

TEST(FullClosedLoopCase1, PlainSampledPaperLawChatters) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_plain_sampled_law_chatters(kCase);
}

TEST(FullClosedLoopCase1, CvodeMatchesRk4InSampledMode) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_cvode_matches_rk4(kCase, 0);
}

TEST(FullClosedLoopCase1, TighterRtolMovesNoIaeByMoreThanATenthOfAPercent) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_tighter_rtol_keeps_iae(kCase, 0);
}

}  // namespace
