// smcmpc in your own flight code: your 1 kHz loop, no harness, estimator-style inputs, an X-frame
// airframe, and a build without exceptions or RTTI (docs/embedding.md).
//
// The loop reads what an estimator would give (attitude quaternion, gyro rates, world position
// and velocity), converts it to the paper's 12-state vector with attitude_conversions.hpp, steps
// Controller<double, 10> on the paper's helix (Case I, Eqs. (67)-(69)) with a turning yaw, and
// sends the SMC's wrench through an X-frame mixer to the rotors of a small rigid-body plant written
// here (quaternion attitude, body rates, Euler's rotation equation with rotor gyroscopics: not the
// paper's model).
//
// The plant is 20 % heavier and 10 % more inert than the controller's model, and the yaw
// reference keeps turning (0.5 rad/s), wrapped to (-pi, pi] like the estimator's yaw. Pass/fail
// (ctest runs both builds): from 10 s to 30 s the position error stays below 10 mm; the yaw, which
// starts 0.28 rad from its reference across the +-pi seam, never gets more than 0.35 rad from it
// (a controller that turned the long way would pass pi); no tick reports a non-finite or invalid
// input. This plant flies it with 1.2 mm and 0.29 rad.
//
// Build: examples/CMakeLists.txt makes smcmpc-embed (default flags) and smcmpc-embed-noexcept
// (-fno-exceptions -fno-rtti) from this file.
#include <smcmpc/attitude_conversions.hpp>
#include <smcmpc/controller.hpp>
#include <smcmpc/mixer.hpp>
#include <smcmpc/trajectory.hpp>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;

Vec3 cross(const Vec3& a, const Vec3& b) {  // without <Eigen/Geometry>
  return Vec3(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0));
}

// ------------------------------------------------------------ the plant (not the library's)

/// A rigid-body quadcopter with an X frame: rotors at l (+-1, +-1, 0) / sqrt 2 in the order of
/// smcmpc::RotorLayout::kX, 1 and 2 clockwise seen from above, 3 and 4 counter-clockwise.
struct Plant {
  smcmpc::QuadParams<double> p = smcmpc::QuadParams<double>::paper();
  Vec3 pos_W = Vec3::Zero(), vel_W = Vec3::Zero();
  Vec4 q_WB = Vec4(1, 0, 0, 0);  // Hamilton [w, x, y, z], body to world
  Vec3 omega_B = Vec3::Zero();   // [rad/s]

  struct Deriv {
    Vec3 dpos, dvel;
    Vec4 dq;
    Vec3 domega;
  };

  Deriv derivative(const Vec3& v, const Vec4& q, const Vec3& w, const Vec4& rotor) const {
    const double h = p.l_m / std::sqrt(2.0);
    const double xs[4] = {h, -h, h, -h}, ys[4] = {h, -h, -h, h}, spin[4] = {-1, -1, 1, 1};
    double F = 0, Omega = 0;
    Vec3 tau = Vec3::Zero();
    for (int i = 0; i < 4; ++i) {
      const double f = p.b_Ns2 * rotor(i) * rotor(i);  // thrust along z_B [N]
      F += f;
      tau += Vec3(ys[i] * f, -xs[i] * f, -spin[i] * p.d_f_Nms2 * rotor(i) * rotor(i));
      Omega += spin[i] * rotor(i);  // net rotor speed about +z_B [rad/s]
    }
    const Vec3 J(p.Ixx_kgm2, p.Iyy_kgm2, p.Izz_kgm2);
    const Vec3 h_rotor(0, 0, p.Jr_kgm2 * Omega);
    Deriv d;
    d.dpos = v;
    d.dvel = smcmpc::rotation_from_quaternion<double>(q) * Vec3(0, 0, F / p.mass_kg) -
             Vec3(0, 0, p.g_m_s2);
    // q_dot = q (x) (0, omega_B) / 2
    d.dq << -q(1) * w(0) - q(2) * w(1) - q(3) * w(2), q(0) * w(0) + q(2) * w(2) - q(3) * w(1),
        q(0) * w(1) + q(3) * w(0) - q(1) * w(2), q(0) * w(2) + q(1) * w(1) - q(2) * w(0);
    d.dq *= 0.5;
    d.domega = (tau - cross(w, J.cwiseProduct(w)) - cross(w, h_rotor)).cwiseQuotient(J);
    return d;
  }

  /// One RK4 step of `dt` [s] with the rotor speeds held.
  void step(const Vec4& rotor, double dt) {
    const Deriv k1 = derivative(vel_W, q_WB, omega_B, rotor);
    const Deriv k2 = derivative(vel_W + 0.5 * dt * k1.dvel, q_WB + 0.5 * dt * k1.dq,
                                omega_B + 0.5 * dt * k1.domega, rotor);
    const Deriv k3 = derivative(vel_W + 0.5 * dt * k2.dvel, q_WB + 0.5 * dt * k2.dq,
                                omega_B + 0.5 * dt * k2.domega, rotor);
    const Deriv k4 =
        derivative(vel_W + dt * k3.dvel, q_WB + dt * k3.dq, omega_B + dt * k3.domega, rotor);
    pos_W += dt / 6 * (k1.dpos + 2 * k2.dpos + 2 * k3.dpos + k4.dpos);
    vel_W += dt / 6 * (k1.dvel + 2 * k2.dvel + 2 * k3.dvel + k4.dvel);
    q_WB += dt / 6 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
    q_WB.normalize();
    omega_B += dt / 6 * (k1.domega + 2 * k2.domega + 2 * k3.domega + k4.domega);
  }
};

/// Case I's helix with a yaw reference that keeps turning at 0.5 rad/s, reported wrapped to
/// (-pi, pi] as an estimator reports yaw: at every seam the controller must take the short way.
class TurningHelix final : public smcmpc::Trajectory<double> {
 public:
  static constexpr double kYaw0_rad = -3.0, kYawRate_rad_s = 0.5;
  void evaluate(const double& t_s, smcmpc::TrajectoryPoint<double>& out) const noexcept override {
    helix_.evaluate(t_s, out);
    out.yaw_rad = smcmpc::wrap_pi(kYaw0_rad + kYawRate_rad_s * t_s);
    out.yaw_rate_rad_s = kYawRate_rad_s;
    out.yaw_acc_rad_s2 = 0.0;
  }

 private:
  smcmpc::HelixTrajectory<double> helix_;
};

#if !SMCMPC_HAS_EXCEPTIONS
// Without exceptions an invalid configuration goes to this handler (it must not return).
[[noreturn]] void on_config_error(const smcmpc::ConfigError& e) noexcept {
  std::fprintf(stderr, "smcmpc-embed: %s\n", e.what());
  std::_Exit(2);
}
#endif

}  // namespace

int main() {
  using namespace smcmpc;
#if !SMCMPC_HAS_EXCEPTIONS
  set_config_error_handler(&on_config_error);
#endif
  // ------------------------------------------------------------ construction (may allocate)
  const ControllerConfig<double> cfg = ControllerConfig<double>::digital();
  const ConfigIssues issues = Controller<double, 10>::check(cfg);  // validates without throwing
  if (!issues.empty()) {
    for (const ConfigIssue& i : issues) std::fprintf(stderr, "%s\n", i.message().c_str());
    return 2;
  }
  static Controller<double, 10> ctrl(cfg);  // static: 26 KB, off the stack
  const Mixer<double> x_mixer(cfg.quad, RotorLayout::kX);
  const TurningHelix path;

  Plant plant;
  plant.p.mass_kg *= 1.2;  // the real vehicle is 20 % heavier and 10 % more inert than the model
  plant.p.Ixx_kgm2 *= 1.1;
  plant.p.Iyy_kgm2 *= 1.1;
  plant.p.Izz_kgm2 *= 1.1;
  plant.pos_W << -1.0, 0.5, 0.0;  // ERRATA E14's initial position
  // Yaw 3.0 rad against a reference of -3.0 rad: 0.28 rad apart across the seam, 6 rad the long
  // way round.
  plant.q_WB = quaternion_from_euler(EulerZYX<double>{0.0, 0.0, 3.0});

  // ------------------------------------------------------------ the 1 kHz loop (no allocation)
  const double dt = 1e-3, duration = 30.0, settle = 10.0, bound_m = 0.010;
  const double bound_yaw_rad = 0.35;  // over the whole flight; it starts 0.283 rad off
  const long ticks = std::lround(duration / dt);
  State<double> x = State<double>::Zero();
  ControllerOutput<double> out;
  MixerOutput<double> mo;
  double max_err_m = 0.0, sum_err = 0.0, max_yaw_err = 0.0;
  long bad = 0, tilt = 0, saturated = 0, n_err = 0;
  for (long k = 0; k < ticks; ++k) {
    const double t = k * dt;
    // What the estimator reports this tick.
    EstimatorState<double> est;
    est.q_WB_wxyz = plant.q_WB;
    est.omega_B_rad_s = plant.omega_B;  // the gyro
    est.pos_W_m = plant.pos_W;
    est.vel_W_m_s = plant.vel_W;
    const Status sc = state_from_estimate(est, x);  // -> [x, y, z, phi, theta, psi, rates]
    if (sc == Status::kNonFiniteInput || sc == Status::kInvalidArgument) ++bad;
    if (sc == Status::kTiltLimit) ++tilt;  // gimbal lock: x holds the documented convention
    const Status s = ctrl.step(t, x, path, out);
    if (s == Status::kNonFiniteInput || s == Status::kTrajectoryNonFinite) ++bad;
    // The SMC's body wrench through the X frame's mixer (Eqs. (36)-(37) for this layout).
    const Status sm = x_mixer.mix(out.wrench_cmd, mo);
    if (sm != Status::kOk) ++bad;
    saturated += mo.any_saturated();
    plant.step(mo.omega_rad_s, dt);
    TrajectoryPoint<double> ref;
    path.evaluate(t, ref);
    max_yaw_err = std::max(max_yaw_err, std::abs(wrap_pi(x(state_index::kPsi) - ref.yaw_rad)));
    if (t >= settle) {
      const double e = (x.head<3>() - ref.pos_m).norm();
      max_err_m = std::max(max_err_m, e);
      sum_err += e;
      ++n_err;
    }
  }
  const bool pass = bad == 0 && max_err_m < bound_m && max_yaw_err < bound_yaw_rad;
  std::printf("smcmpc-embed (%s): %.0f s of Case I on an X-frame rigid-body plant\n",
              SMCMPC_HAS_EXCEPTIONS ? "exceptions" : "no exceptions", duration);
  std::printf("  position error after %.0f s: max %.4f m, mean %.4f m (bound %.3f m)\n", settle,
              max_err_m, sum_err / double(n_err > 0 ? n_err : 1), bound_m);
  std::printf(
      "  yaw error, whole flight (reference turning at %.1f rad/s across +-pi): max %.3f rad "
      "(bound %.2f rad)\n",
      TurningHelix::kYawRate_rad_s, max_yaw_err, bound_yaw_rad);
  std::printf("  sizeof(Controller<double, 10>) = %zu B, sizeof(Mixer<double>) = %zu B\n",
              sizeof(ctrl), sizeof(x_mixer));
  std::printf("  ticks with a rotor saturated %ld, gimbal-locked %ld, bad status %ld: %s\n",
              saturated, tilt, bad, pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}
