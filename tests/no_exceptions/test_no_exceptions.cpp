// Built with -fno-exceptions -fno-rtti (tests/CMakeLists.txt, target test_no_exceptions): the
// whole library compiles that way from the same source, a Controller<double, 10> constructs and
// steps, check() validates without throwing, and an invalid configuration goes to the
// config-error handler (config_error.hpp): the default one prints and aborts, a replaced one is
// called with every issue, and std::abort() follows a handler that returns.
// Linked without smcmpc_instances (compiled with exceptions): everything is instantiated here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <smcmpc/smcmpc.hpp>

#if SMCMPC_HAS_EXCEPTIONS || defined(__cpp_exceptions) || defined(__EXCEPTIONS)
#error "this file must be compiled with -fno-exceptions"
#endif
#if defined(__GXX_RTTI) || defined(__cpp_rtti)
#error "this file must be compiled with -fno-rtti"
#endif

namespace smcmpc {
namespace {

using Ctl = Controller<double, 10>;  // one name: gtest's macros split at the comma

ControllerConfig<double> bad_config() {
  ControllerConfig<double> c = ControllerConfig<double>::digital();
  c.mpc.R(1, 1) = -1;   // not positive definite
  c.quad.mass_kg = -1;  // and a second issue
  return c;
}

// The controller flies the paper's helix for 2 s on the plant of Eqs. (6)-(16) (RK4 here, 1 kHz
// zero-order hold), from rest while the helix starts at 0.42 m/s: the error stays within 0.2 m
// and is below 0.1 m at the end (a controller that did not run would be metres off).
void builds_and_flies(const ControllerConfig<double>& cfg, const char* name) {
  Ctl controller(cfg);
  const HelixTrajectory<double> helix;
  const QuadDynamics<double> plant(QuadParams<double>::paper());
  const DisturbanceAccel<double> d = DisturbanceAccel<double>::Zero();
  State<double> x = State<double>::Zero();
  x(state_index::kX) = 1;  // the helix starts at x = a - 3 = 1 m
  ControllerOutput<double> out;
  double max_err = 0, err = 0;
  const double T = 1e-3, h = T / 4;
  for (int k = 0; k < 2000; ++k) {
    const Status st = controller.step(T * k, x, helix, out);
    ASSERT_TRUE(st == Status::kOk || st == Status::kQpMaxIterations) << to_string(st);
    ASSERT_TRUE(all_finite(out.omega_rad_s));
    for (int j = 0; j < 4; ++j) {
      auto f = [&](const State<double>& s) { return plant.derivative(s, out.omega_rad_s, d); };
      const State<double> k1 = f(x), k2 = f(x + h / 2 * k1), k3 = f(x + h / 2 * k2),
                          k4 = f(x + h * k3);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    TrajectoryPoint<double> p;
    helix.evaluate(T * (k + 1), p);
    err = (x.head<3>() - p.pos_m).norm();
    max_err = std::max(max_err, err);
  }
  std::printf("[no exceptions] %s, helix, 2 s: max error %.3f m, final %.3f m\n", name, max_err,
              err);
  EXPECT_LT(max_err, 0.2) << name;  // [m]
  EXPECT_LT(err, 0.1) << name;
  EXPECT_EQ(controller.tick(), 2000);
}

TEST(NoExceptions, ControllerBuildsAndFlies) {
  builds_and_flies(ControllerConfig<double>::digital(), "digital()");
}

// The preset to fly, with its noise and envelope designs, builds the same way.
TEST(NoExceptions, FlightPresetBuildsAndFlies) {
  builds_and_flies(ControllerConfig<double>::flight(SensorNoise<double>::typical()),
                   "flight(typical)");
}

TEST(NoExceptions, CheckValidatesWithoutThrowing) {
  const ConfigIssues issues = Ctl::check(bad_config());
  ASSERT_GE(issues.size(), 2u);
  bool r = false, m = false;
  for (const ConfigIssue& i : issues) {
    r = r || i.field == "controller.mpc.R";
    m = m || i.field == "controller.quad.mass_kg";
  }
  EXPECT_TRUE(r);
  EXPECT_TRUE(m);
  EXPECT_TRUE(Ctl::check(ControllerConfig<double>::digital()).empty());
  EXPECT_EQ(config_error_handler(), &default_config_error_handler);
}

using NoExceptionsDeathTest = ::testing::Test;

// The default handler: the message with every field on stderr, then abort.
TEST_F(NoExceptionsDeathTest, DefaultHandlerPrintsAndAborts) {
  EXPECT_EXIT(Ctl c(bad_config()), ::testing::KilledBySignal(SIGABRT),
              "invalid smcmpc configuration:(.|\n)*controller\\.quad\\.mass_kg = -1: must be > "
              "0(.|\n)*controller\\.mpc\\.R");
}

int g_calls = 0;
void counting_exit_handler(const ConfigError& e) {
  ++g_calls;
  std::fprintf(stderr, "custom handler: %d issues, first %s (call %d)\n", int(e.issues().size()),
               e.issues()[0].field.c_str(), g_calls);
  std::fflush(stderr);
  std::_Exit(3);
}
void returning_handler(const ConfigError& e) {
  std::fprintf(stderr, "returning handler: %s\n", e.what());
  std::fflush(stderr);
}

// A replaced handler receives the ConfigError with every issue; every constructor goes to it.
TEST_F(NoExceptionsDeathTest, ReplacedHandlerIsCalled) {
  EXPECT_EQ(set_config_error_handler(&counting_exit_handler), &default_config_error_handler);
  EXPECT_EQ(config_error_handler(), &counting_exit_handler);
  EXPECT_EXIT(Ctl c(bad_config()), ::testing::ExitedWithCode(3),
              "custom handler: [0-9]+ issues, first controller\\.[a-z_.]+ \\(call 1\\)");
  auto g = SmcGains<double>::paper();
  g.mu = 0;
  EXPECT_EXIT(Smc<double> s(QuadParams<double>::paper(), g), ::testing::ExitedWithCode(3),
              "custom handler: 1 issues, first smc\\.mu");
  auto q = QuadParams<double>::paper();
  q.b_Ns2 = 0;
  EXPECT_EXIT(Mixer<double> mx(q), ::testing::ExitedWithCode(3), "first quad\\.b_Ns2");
  EXPECT_EQ(set_config_error_handler(nullptr), &counting_exit_handler);  // nullptr: default
  EXPECT_EQ(config_error_handler(), &default_config_error_handler);
}

// A handler that returns cannot let the constructor go on: std::abort() follows.
TEST_F(NoExceptionsDeathTest, ReturningHandlerIsFollowedByAbort) {
  set_config_error_handler(&returning_handler);
  EXPECT_EXIT(Ctl c(bad_config()), ::testing::KilledBySignal(SIGABRT),
              "returning handler: invalid smcmpc configuration");
  set_config_error_handler(nullptr);
}

}  // namespace
}  // namespace smcmpc
