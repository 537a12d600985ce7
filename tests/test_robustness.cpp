// Extreme flight conditions for the whole controller (issue 8): 90 deg tilt, zero and negative
// commanded thrust (also with thrust scheduling, where B_d would vanish), one rotor stuck at zero,
// a state far outside the envelope, and a trajectory that returns NaN. In each, the controller
// and the plant stay finite, the rotor commands stay inside [0, w_max], and the status says what
// happened. The plant is integrated here with a fixed-step RK4 at 0.1 ms under a 1 kHz ZOH.
#include <cmath>
#include <limits>

#include "smcmpc/controller.hpp"
#include "smcmpc/dynamics.hpp"
#include "test_support.hpp"

namespace smcmpc {
namespace {

using namespace state_index;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Hover at the origin, or a user-chosen point, as the reference.
class PointTrajectory final : public Trajectory<double> {
 public:
  explicit PointTrajectory(Vec3<double> p = Vec3<double>::Zero()) : p_(p) {}
  void evaluate(const double& t, TrajectoryPoint<double>& out) const noexcept override {
    out = TrajectoryPoint<double>{};
    out.pos_m = p_;
    if (nan_from_ <= t && t < nan_until_) out.pos_m(0) = kNaN;
  }
  /// Makes evaluate() return NaN in x for t in [from, until).
  void nan_between(double from, double until) {
    nan_from_ = from;
    nan_until_ = until;
  }

 private:
  Vec3<double> p_;
  double nan_from_ = std::numeric_limits<double>::infinity();
  double nan_until_ = std::numeric_limits<double>::infinity();
};

struct FlightStats {
  int ticks = 0;
  int not_ok = 0;
  int tilt_limit = 0;
  int trajectory_nan = 0;
  int non_finite = 0;
  bool finite = true;     // state and commands finite throughout
  bool in_bounds = true;  // rotor speeds in [0, w_max] throughout
  State<double> final_state;
};

/// Flies `seconds` from x0. `stuck_rotor` (0..3) forces that rotor to 0 in the plant.
FlightStats fly(Controller<double>& c, const Trajectory<double>& traj, State<double> x,
                double seconds, int stuck_rotor = -1) {
  const QuadDynamics<double> plant(c.config().quad);
  const double w_max = c.config().quad.omega_max_rad_s();
  const DisturbanceAccel<double> d = DisturbanceAccel<double>::Zero();
  FlightStats st;
  const int n = static_cast<int>(std::lround(seconds * 1000));
  for (int k = 0; k < n; ++k) {
    ControllerOutput<double> out;
    const Status s = c.step(k * 1e-3, x, traj, out);
    ++st.ticks;
    st.not_ok += s != Status::kOk;
    st.tilt_limit += out.smc_status == Status::kTiltLimit;
    st.trajectory_nan += s == Status::kTrajectoryNonFinite;
    st.non_finite += s == Status::kNonFiniteInput;
    st.finite &= out.omega_rad_s.allFinite() && out.wrench_cmd.allFinite();
    st.in_bounds &= (out.omega_rad_s.array() >= 0).all() &&
                    (out.omega_rad_s.array() <= w_max * (1 + 1e-12)).all();
    Vec4<double> w = out.omega_rad_s;
    if (stuck_rotor >= 0) w(stuck_rotor) = 0;
    const double h = 1e-4;  // RK4 substeps under the 1 ms hold
    for (int j = 0; j < 10; ++j) {
      const State<double> k1 = plant.derivative(x, w, d);
      const State<double> k2 = plant.derivative(x + 0.5 * h * k1, w, d);
      const State<double> k3 = plant.derivative(x + 0.5 * h * k2, w, d);
      const State<double> k4 = plant.derivative(x + h * k3, w, d);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    st.finite &= x.allFinite();
    if (!st.finite) break;
  }
  st.final_state = x;
  return st;
}

class Robustness : public ::testing::TestWithParam<bool> {  // param: digital preset?
 protected:
  ControllerConfig<double> config() const {
    return GetParam() ? ControllerConfig<double>::digital() : ControllerConfig<double>::paper();
  }
};
INSTANTIATE_TEST_SUITE_P(Presets, Robustness, ::testing::Values(true, false),
                         [](const auto& info) { return info.param ? "digital" : "paper"; });

TEST_P(Robustness, NinetyDegreeTiltIsReportedAndRecovered) {
  Controller<double> c(config());
  const PointTrajectory traj;
  State<double> x = State<double>::Zero();
  x(kPhi) = EIGEN_PI / 2;  // exactly 90 deg: cos(phi) cos(theta) = 0 in Eq. (29)
  ControllerOutput<double> out;
  (void)c.step(0.0, x, traj, out);
  EXPECT_EQ(out.smc_status, Status::kTiltLimit);
  EXPECT_TRUE(out.omega_rad_s.allFinite());
  c.reset();
  const FlightStats st = fly(c, traj, x, 3.0);
  EXPECT_TRUE(st.finite);
  EXPECT_TRUE(st.in_bounds);
  EXPECT_GT(st.tilt_limit, 0);
  // The SMC rights the vehicle: back on the MPC's roll reference after 3 s.
  EXPECT_LT(std::abs(st.final_state(kPhi) - c.hold().phi_r), 0.05) << st.final_state.transpose();
  EXPECT_LT(std::abs(st.final_state(kPhi)), 0.3) << st.final_state.transpose();
}

TEST_P(Robustness, NegativeThrustCommandIsClippedNotInverted) {
  Controller<double> c(config());
  const PointTrajectory traj;  // z_r = 0
  State<double> x = State<double>::Zero();
  x(kZ) = 5.0;  // 5 m above the reference and climbing: Eq. (29) asks for F_z < 0
  x(kZd) = 3.0;
  ControllerOutput<double> out;
  (void)c.step(0.0, x, traj, out);
  EXPECT_LT(out.wrench_cmd(3), 0.0) << "the scenario must command negative thrust";
  EXPECT_EQ(out.saturated_low, 0x0F);  // every rotor clipped at 0 (Eq. (37))
  EXPECT_EQ(out.omega_rad_s, Vec4<double>::Zero());
  const FlightStats st = fly(c, traj, x, 4.0);
  EXPECT_TRUE(st.finite);
  EXPECT_TRUE(st.in_bounds);
  EXPECT_LT(std::abs(st.final_state(kZ)), 0.5) << st.final_state.transpose();
}

TEST_P(Robustness, ZeroThrustWithSchedulingKeepsTheModelStabilizable) {
  auto cfg = config();
  cfg.mpc_options.thrust_model = ThrustModel::kScheduled;  // B_d from the achieved thrust
  Controller<double> c(cfg);
  const PointTrajectory traj(Vec3<double>(1.0, -1.0, 0.0));
  State<double> x = State<double>::Zero();
  x(kZ) = 5.0;
  x(kZd) = 3.0;  // achieved thrust is 0 for a while: B_d -> 0 without the band (ERRATA E7)
  const FlightStats st = fly(c, traj, x, 4.0);
  EXPECT_TRUE(st.finite);
  EXPECT_TRUE(st.in_bounds);
  // The MPC's model thrust stayed inside its positive band.
  EXPECT_GE(c.mpc().model_thrust_N(), 0.5 * cfg.quad.hover_thrust_N() * (1 - 1e-12));
}

TEST_P(Robustness, OneRotorStuckAtZeroStaysFinite) {
  Controller<double> c(config());
  const PointTrajectory traj(Vec3<double>(0, 0, 1));
  const FlightStats st = fly(c, traj, State<double>::Zero(), 2.0, /*stuck_rotor=*/0);
  // A quadrotor cannot hold attitude on three rotors; what matters is that nothing is NaN,
  // the commands stay in bounds and the controller keeps running.
  EXPECT_TRUE(st.finite);
  EXPECT_TRUE(st.in_bounds);
  EXPECT_EQ(st.ticks, 2000);
}

TEST_P(Robustness, StateFarOutsideTheEnvelope) {
  Controller<double> c(config());
  const PointTrajectory traj;
  State<double> x = State<double>::Zero();
  x(kX) = 100.0;  // 100 m off the path
  x(kY) = -100.0;
  x(kPhid) = 50.0;  // 50 rad/s rates
  x(kThetad) = -50.0;
  x(kPsid) = 50.0;
  ControllerOutput<double> out;
  const Status s = c.step(0.0, x, traj, out);
  EXPECT_TRUE(out.omega_rad_s.allFinite());
  EXPECT_NE(s, Status::kNonFiniteInput);
  EXPECT_EQ(std::abs(out.u_xy(0)), 0.2);  // the MPC asks for the whole box, no more (Eq. (62))
  EXPECT_LE(std::abs(out.u_xy(1)), 0.2);
  const FlightStats st = fly(c, traj, x, 2.0);
  EXPECT_TRUE(st.finite);
  EXPECT_TRUE(st.in_bounds);
  // The spin does not grow. (At 50 rad/s of yaw the coupling terms of Eqs. (10)-(11) exceed
  // what the clipped rotors can cancel, and the weak yaw torque of Eq. (15) needs far longer
  // than 2 s to stop the spin: recovery is not expected, only a finite, bounded flight.)
  EXPECT_LT(st.final_state.segment<3>(kRates).cwiseAbs().maxCoeff(), 50.0)
      << st.final_state.transpose();
}

TEST_P(Robustness, TrajectoryReturningNanIsReportedAndBridged) {
  Controller<double> c(config());
  PointTrajectory traj(Vec3<double>(0, 0, 1));
  traj.nan_between(0.5, 0.7);  // 200 ms of NaN reference
  State<double> x = State<double>::Zero();
  x(kZ) = 1.0;
  const FlightStats st = fly(c, traj, x, 1.5);
  EXPECT_TRUE(st.finite);
  EXPECT_TRUE(st.in_bounds);
  // Every tick in the NaN window says so, and so does each of the 10 MPC steps before it whose
  // reference window (t .. t + N dt, ERRATA E11) reaches into it.
  EXPECT_GE(st.trajectory_nan, 200);
  EXPECT_LE(st.trajectory_nan, 210);
  // Held on the last good reference, and back on the path afterwards.
  EXPECT_LT((st.final_state.segment<3>(kPos) - Vec3<double>(0, 0, 1)).norm(), 0.05);
}

TEST_P(Robustness, NanStateHoldsTheLastSafeCommand) {
  Controller<double> c(config());
  const PointTrajectory traj(Vec3<double>(0, 0, 1));
  State<double> x = State<double>::Zero();
  ControllerOutput<double> good, bad;
  (void)c.step(0.0, x, traj, good);
  x(kTheta) = kNaN;
  EXPECT_EQ(c.step(0.001, x, traj, bad), Status::kNonFiniteInput);
  EXPECT_EQ(bad.omega_rad_s, good.omega_rad_s);
}

}  // namespace
}  // namespace smcmpc
