// Case II (waypoints, 80 s) end to end in the harness: the IAE bounds against Table 5, the
// digital preset against paper mode, the chattering plain 1 kHz law, and integrator accuracy.
// Full* tests fly the whole case; the others are shortened. The checks themselves are in
// closed_loop_checks.hpp, shared with the other case.
#include "closed_loop_checks.hpp"

namespace {

using namespace smcmpc::sim;
using namespace smcmpc::test;

constexpr PaperCase kCase = PaperCase::kWaypoints;

TEST(ClosedLoopCase2, EveryPresetFliesAShortRun) {
  // The start error is 1.5 m in x (x(0) = -1, x_r(0) = 0.5) and 1 m in z: over 1.5 s the x IAE is
  // of order 1.5.
  check_every_preset_flies_short(kCase, 0.7, 2.5);
}

TEST(ClosedLoopCase2, CvodeMatchesRk4InSampledModeShort) { check_cvode_matches_rk4(kCase, 2.0); }

TEST(ClosedLoopCase2, TighterRtolKeepsIaeShort) { check_tighter_rtol_keeps_iae(kCase, 2.0); }

TEST(ClosedLoopCase2, ArkodeErkMatchesTightCvodeShort) {
  check_erk_matches_tight_cvode(kCase, 2.0);
}

TEST(ClosedLoopCase2, IntegratorFailureEndsTheRunWithFlagAndTime) {
  check_integrator_failure_is_reported(kCase);
}

TEST(FullClosedLoopCase2, PaperModeMatchesTable5) {
  SMCMPC_REQUIRE_FULL_RUNS();
  // x, y, z, phi, theta within 6 % of Table 5 (psi differs; see docs/results.md).
  check_paper_mode_matches_table(kCase, {0, 1, 2, 3, 4});
}

TEST(FullClosedLoopCase2, DigitalPresetFliesCleanNearPaperMode) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_digital_flies_clean_near_paper_mode(kCase);
}

TEST(FullClosedLoopCase2, PlainSampledPaperLawChatters) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_plain_sampled_law_chatters(kCase);
}

TEST(FullClosedLoopCase2, CvodeMatchesRk4InSampledMode) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_cvode_matches_rk4(kCase, 0);
}

TEST(FullClosedLoopCase2, ArkodeErkMatchesTightCvodeWithinATenthOfAPercentAnd1um) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_erk_matches_tight_cvode(kCase, 0);
}

TEST(FullClosedLoopCase2, TighterRtolMovesNoIaeByMoreThanATenthOfAPercent) {
  SMCMPC_REQUIRE_FULL_RUNS();
  check_tighter_rtol_keeps_iae(kCase, 0);
}

}  // namespace
