// The simulation harness (src/sim): CVODE and RK4 on open-loop plant runs, failure messages,
// the CSV writer; and, when the controller is present, short closed-loop runs of the scheduler.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "alloc_counter.hpp"
#include "sim/csv_writer.hpp"
#include "sim/integrator.hpp"
#include "smcmpc/disturbance.hpp"
#include "smcmpc/dynamics.hpp"
#include "test_support.hpp"

namespace {

using namespace smcmpc;
using namespace smcmpc::sim;

/// The plant with rotor speeds held between ticks (ZOH), as the simulator drives it.
class ZohPlant final : public OdeSystem {
 public:
  explicit ZohPlant(const QuadParams<double>& q) : dyn_(q), quad_(q) {}
  void rhs(double t, const StateD& x, StateD& dx) noexcept override {
    // At the end of a segment, the inputs' left limit (as the simulator does).
    if (t >= segment_end) t = std::nextafter(segment_end, -1e300);
    dx = dyn_.derivative(x, omega, disturbance_accel(*dist, quad_, t));
    ++calls;
  }
  double segment_end = std::numeric_limits<double>::infinity();
  Vec4<double> omega = Vec4<double>::Zero();
  const DisturbanceProfile<double>* dist = &none_;
  long calls = 0;

 private:
  QuadDynamics<double> dyn_;
  QuadParams<double> quad_;
  NoDisturbance<double> none_;
};

double hover_speed(const QuadParams<double>& q) {
  return std::sqrt(q.hover_thrust_N() / (4 * q.b_Ns2));
}

StateD start_state() {
  StateD x = StateD::Zero();
  x(state_index::kX) = -1.0;  // ERRATA E14
  x(state_index::kY) = 0.5;
  x(state_index::kPsi) = 0.5;
  return x;
}

/// A rotor pattern that changes every 1 ms tick: hover plus small, different wobbles.
Vec4<double> wobble(const QuadParams<double>& q, long tick) {
  const double w0 = hover_speed(q), t = 1e-3 * static_cast<double>(tick);
  return Vec4<double>(w0 * (1 + 0.02 * std::sin(3 * t)), w0 * (1 - 0.02 * std::sin(3 * t)),
                      w0 * (1 + 0.01 * std::cos(5 * t)), w0 * (1 + 0.015 * std::sin(7 * t + 1)));
}

/// Flies `ticks` 1 ms ticks open loop with ZOH rotor speeds and a restart at every tick.
StateD fly(IntegratorKind kind, long ticks, double rtol = 1e-10, double atol = 1e-12,
           long* rhs_calls = nullptr, const DisturbanceProfile<double>* dist = nullptr) {
  const auto q = QuadParams<double>::paper();
  ZohPlant plant(q);
  if (dist != nullptr) plant.dist = dist;
  IntegratorSettings s;
  s.kind = kind;
  s.rtol = rtol;
  s.atol = atol;
  auto integ = make_integrator(s, plant);
  StateD x = start_state();
  for (long k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) / 1000.0, t1 = static_cast<double>(k + 1) / 1000.0;
    plant.omega = wobble(q, k);
    integ->reset(t, x);
    integ->advance_to(t1, x);
    EXPECT_EQ(integ->time_s(), t1);
  }
  if (rhs_calls != nullptr) *rhs_calls = plant.calls;
  return x;
}

class SimIntegrator : public ::testing::TestWithParam<IntegratorKind> {};

TEST_P(SimIntegrator, HoverStaysPut) {
  const auto q = QuadParams<double>::paper();
  ZohPlant plant(q);
  plant.omega.setConstant(hover_speed(q));
  IntegratorSettings s;
  s.kind = GetParam();
  auto integ = make_integrator(s, plant);
  const StateD x0 = start_state();
  StateD x = x0;
  integ->reset(0.0, x);
  for (int k = 1; k <= 500; ++k) integ->advance_to(k * 1e-3, x);
  EXPECT_MATRIX_NEAR(x, x0, 1e-9);
  EXPECT_GT(integ->stats().steps, 0);
}

TEST_P(SimIntegrator, FreeFallMatchesClosedForm) {
  const auto q = QuadParams<double>::paper();
  ZohPlant plant(q);  // rotors off: z'' = -g exactly
  IntegratorSettings s;
  s.kind = GetParam();
  s.rtol = 1e-10;
  s.atol = 1e-12;
  auto integ = make_integrator(s, plant);
  StateD x = start_state();
  integ->reset(0.0, x);
  integ->advance_to(0.7, x);
  EXPECT_NEAR(x(state_index::kZ), -0.5 * q.g_m_s2 * 0.49, 1e-8);
  EXPECT_NEAR(x(state_index::kZd), -q.g_m_s2 * 0.7, 1e-8);
  EXPECT_EQ(integ->time_s(), 0.7);
}

TEST_P(SimIntegrator, MatchesRk4OnZohWobble) {
  const StateD ref = fly(IntegratorKind::kRk4, 1500);
  const StateD x = fly(GetParam(), 1500);
  // rtol 1e-10 over 1500 restarts, on a state that grows to ~10: agreement to ~1e-8 relative.
  const double scale = ref.cwiseAbs().maxCoeff();
  EXPECT_MATRIX_NEAR(x.head<3>(), ref.head<3>(), 1e-7 * scale);
  EXPECT_MATRIX_NEAR(x, ref, 1e-7 * scale);
  // The wobble must really move the vehicle, or the comparison says nothing.
  EXPECT_GT((ref - start_state()).cwiseAbs().maxCoeff(), 1e-2);
}

INSTANTIATE_TEST_SUITE_P(Kinds, SimIntegrator,
                         ::testing::Values(IntegratorKind::kCvodeAdams, IntegratorKind::kCvodeBdf,
                                           IntegratorKind::kRk4),
                         [](const auto& info) {
                           std::string n = to_string(info.param);
                           for (auto& c : n) c = (c == '-') ? '_' : c;
                           return n;
                         });

TEST(SimIntegrator, TighterToleranceConverges) {
  const StateD ref = fly(IntegratorKind::kRk4, 800);
  const double err_loose =
      (fly(IntegratorKind::kCvodeAdams, 800, 1e-4, 1e-6) - ref).head<3>().cwiseAbs().maxCoeff();
  const double err_tight =
      (fly(IntegratorKind::kCvodeAdams, 800, 1e-10, 1e-12) - ref).head<3>().cwiseAbs().maxCoeff();
  EXPECT_LT(err_tight, 1e-8);
  EXPECT_LT(err_tight, err_loose);
}

TEST(SimIntegrator, StopsExactlyAtDisturbanceOnset) {
  // A disturbance that starts between two ticks: stopping at it gives the same answer as RK4
  // with a sub-step boundary there; stepping over it blindly would not.
  const ConstantDisturbance<double> gust(Vec3<double>(0.5, -0.3, 0.2), Vec3<double>::Zero(),
                                         0.0105);
  const auto q = QuadParams<double>::paper();
  for (IntegratorKind kind : {IntegratorKind::kCvodeAdams, IntegratorKind::kRk4}) {
    ZohPlant plant(q);
    plant.omega.setConstant(hover_speed(q));
    plant.dist = &gust;
    IntegratorSettings s;
    s.kind = kind;
    s.rtol = 1e-11;
    s.atol = 1e-13;
    auto integ = make_integrator(s, plant);
    StateD x = StateD::Zero();
    integ->reset(0.0, x);
    plant.segment_end = 0.0105;
    integ->advance_to(0.0105, x);
    plant.segment_end = std::numeric_limits<double>::infinity();
    integ->reset(0.0105, x);
    integ->advance_to(0.02, x);
    const double tau = 0.02 - 0.0105;  // exact: constant acceleration a = F/m for tau seconds
    EXPECT_NEAR(x(state_index::kX), 0.5 / q.mass_kg * tau * tau / 2, 1e-11) << to_string(kind);
    EXPECT_NEAR(x(state_index::kYd), -0.3 / q.mass_kg * tau, 1e-11) << to_string(kind);
  }
}

/// A right-hand side that turns to NaN after t_bad.
class PoisonedPlant final : public OdeSystem {
 public:
  void rhs(double t, const StateD& x, StateD& dx) noexcept override {
    dx = -x;
    if (t > 0.25) dx(3) = std::numeric_limits<double>::quiet_NaN();
  }
};

TEST(SimIntegrator, CvodeFailureNamesFlagAndTime) {
  PoisonedPlant sys;
  auto integ = make_integrator(IntegratorSettings{}, sys);
  StateD x = StateD::Ones();
  integ->reset(0.0, x);
  integ->advance_to(0.2, x);
  try {
    integ->advance_to(0.5, x);
    FAIL() << "expected an IntegratorError";
  } catch (const IntegratorError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("CV_"), std::string::npos) << msg;
    EXPECT_NE(msg.find("t = 0.2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("target 0.5"), std::string::npos) << msg;
    EXPECT_LT(e.flag(), 0);
    EXPECT_GE(e.time_s(), 0.2);
    EXPECT_LE(e.time_s(), 0.26);
    EXPECT_TRUE(all_finite(x));  // the last good solution is handed back
  }
}

TEST(SimIntegrator, TooMuchWorkIsReported) {
  const auto q = QuadParams<double>::paper();
  ZohPlant plant(q);
  plant.omega = wobble(q, 3);
  IntegratorSettings s;
  s.max_steps = 3;
  s.rtol = 1e-12;
  s.atol = 1e-14;
  auto integ = make_integrator(s, plant);
  StateD x = start_state();
  integ->reset(0.0, x);
  try {
    integ->advance_to(5.0, x);
    FAIL() << "expected an IntegratorError";
  } catch (const IntegratorError& e) {
    EXPECT_NE(std::string(e.what()).find("CV_TOO_MUCH_WORK"), std::string::npos) << e.what();
  }
}

TEST(SimIntegrator, RejectsBadSettingsByName) {
  ZohPlant plant(QuadParams<double>::paper());
  IntegratorSettings s;
  s.rtol = -1;
  try {
    make_integrator(s, plant);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("integrator.rtol"), std::string::npos) << e.what();
  }
  s = IntegratorSettings{};
  s.atol = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(make_integrator(s, plant), ConfigError);
}

TEST(SimIntegrator, TimeMustMoveForward) {
  ZohPlant plant(QuadParams<double>::paper());
  for (IntegratorKind kind : {IntegratorKind::kCvodeAdams, IntegratorKind::kRk4}) {
    IntegratorSettings s;
    s.kind = kind;
    auto integ = make_integrator(s, plant);
    StateD x = start_state();
    integ->reset(1.0, x);
    EXPECT_THROW(integ->advance_to(1.0, x), IntegratorError);
    EXPECT_THROW(integ->advance_to(0.5, x), IntegratorError);
  }
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(SimCsv, WritesHeaderRowsAndSpecials) {
  const std::string path = ::testing::TempDir() + "smcmpc_csv_test.csv";
  {
    CsvWriter w(path);
    w.header({"t", "x", "status"});
    w.field(0.001);
    w.field(-1.5);
    w.field("ok");
    w.end_row();
    w.field(2.0);
    w.field(std::numeric_limits<double>::quiet_NaN());
    w.field(7L);
    w.end_row();
    EXPECT_EQ(w.rows(), 2);
    w.flush();
    EXPECT_EQ(slurp(path), "t,x,status\n0.001,-1.5,ok\n2,nan,7\n");
  }
  std::remove(path.c_str());
}

TEST(SimCsv, NumberFormats) {
  const std::string path = ::testing::TempDir() + "smcmpc_csv_fmt.csv";
  {
    CsvWriter w(path);
    for (double v : {1.5, -0.001, 123456.789, 3.0, 1e-5, -2.5e10, 0.1234567894, 1e-4}) {
      w.field(v);
    }
    w.end_row();
  }
  EXPECT_EQ(slurp(path), "1.5,-0.001,123456.789,3,1e-05,-2.5e+10,0.123456789,0.0001\n");
  std::remove(path.c_str());
}

TEST(SimCsv, KeepsRowsWithoutExplicitFlush) {
  const std::string path = ::testing::TempDir() + "smcmpc_csv_test2.csv";
  {
    CsvWriter w(path);
    for (int i = 0; i < 20000; ++i) {  // more than one buffer
      w.field(static_cast<double>(i) * 0.25);
      w.end_row();
    }
  }
  const std::string s = slurp(path);
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 20000);
  EXPECT_NE(s.find("\n4999.75\n"), std::string::npos);
  std::remove(path.c_str());
}

TEST(SimCsv, UnwritablePathThrowsWithPath) {
  try {
    CsvWriter w("/nonexistent_dir_smcmpc/x.csv");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_smcmpc/x.csv"), std::string::npos);
  }
}

}  // namespace
