// Shared pieces of tests/test_closed_loop_case{1,2}.cpp: fly a paper case in the harness and
// check the bounds. Tests named Full* fly the whole 60 s / 80 s; in builds without
// NDEBUG (the sanitizer build) they are skipped unless SMCMPC_FULL_RUNS=1 is set, so the Debug
// test run stays short. The others fly shortened runs.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "sim/cases.hpp"
#include "sim/simulator.hpp"

namespace smcmpc::test {

using namespace smcmpc::sim;

inline bool full_runs_enabled() {
#ifdef NDEBUG
  return true;
#else
  const char* e = std::getenv("SMCMPC_FULL_RUNS");
  return e != nullptr && std::string(e) == "1";
#endif
}

#define SMCMPC_REQUIRE_FULL_RUNS()                                                         \
  do {                                                                                     \
    if (!::smcmpc::test::full_runs_enabled()) {                                            \
      GTEST_SKIP() << "full-length run: skipped without NDEBUG unless SMCMPC_FULL_RUNS=1"; \
    }                                                                                      \
  } while (0)

/// Records the position at every tick.
class PositionRecorder final : public TickObserver {
 public:
  void on_tick(const TickRecord& r) override { pos.push_back(r.x.head<3>()); }
  std::vector<Vec3<double>> pos;
};

struct Flight {
  RunResult result;
  std::vector<Vec3<double>> pos;
};

/// Flies `c` with preset `p` for `duration_s` (0: the case's full length).
inline Flight fly_case(PaperCase c, Preset p, double duration_s,
                       const IntegratorSettings& integ = IntegratorSettings{},
                       bool record = false) {
  const FlightSetup setup = make_setup(p);
  const auto traj = make_trajectory(c);
  const PaperDisturbance<double> dist;
  SimSettings s;
  s.inner_mode = setup.inner_mode;
  s.duration_s = duration_s > 0 ? duration_s : paper_case(c).duration_s;
  s.integrator = integ;
  PositionRecorder rec;
  Flight f;
  f.result = simulate(setup.cfg, *traj, dist, s, record ? &rec : nullptr);
  f.pos = std::move(rec.pos);
  return f;
}

/// |ours / ref - 1| <= tol for the named IAE entries (indices into kIaeNames).
inline void expect_iae_within(const Iae& ours, const Iae& ref, std::initializer_list<int> which,
                              double tol, const std::string& what) {
  for (int i : which) {
    EXPECT_NEAR(ours[i] / ref[i], 1.0, tol)
        << what << ": IAE " << kIaeNames[i] << " = " << ours[i] << " vs " << ref[i];
  }
}

inline std::string iae_string(const Iae& a) {
  std::string s;
  for (int i = 0; i < 6; ++i) s += std::string(kIaeNames[i]) + "=" + std::to_string(a[i]) + " ";
  return s;
}

/// Largest |p - q| over all ticks.
inline double max_position_gap(const std::vector<Vec3<double>>& p,
                               const std::vector<Vec3<double>>& q) {
  EXPECT_EQ(p.size(), q.size());
  double m = 0;
  for (std::size_t i = 0; i < std::min(p.size(), q.size()); ++i) {
    m = std::max(m, (p[i] - q[i]).cwiseAbs().maxCoeff());
  }
  return m;
}

}  // namespace smcmpc::test
