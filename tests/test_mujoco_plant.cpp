// The MuJoCo plant (src/mujoco/mujoco_plant.hpp, docs/mujoco.md): the airframe read from our
// MJCF models (examples/mujoco/) equals the airframe files they were written from
// (examples/airframes/); actuators map to the controller's rotors by geometry and spin, whatever
// their order in the file; a pure roll / pitch / yaw torque turns the MuJoCo vehicle the right
// way, by I^-1 tau; models that cannot be mapped are refused naming the actuator; and the
// digital controller flies hover and 1 m steps on MuJoCo with the same position RMS as on our
// own plant (simulate(), the same airframe, no noise, lag or wind) to within 5 %.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "closed_loop_checks.hpp"
#include "flight_paths.hpp"
#include "mujoco/mujoco_plant.hpp"
#include "mujoco/mujoco_run.hpp"
#include "sim/run/cases.hpp"
#include "sim/run/simulator.hpp"
#include "sim/scenario/airframe_file.hpp"
#include "smcmpc/attitude_conversions.hpp"
#include "smcmpc/controller.hpp"
#include "smcmpc/mixer.hpp"

namespace smcmpc {
namespace {

using mujoco::MujocoPlant;
using test::StepTrajectory;
using test::YawTurnTrajectory;

std::string model_path(const std::string& name) {
  return std::string(SMCMPC_MUJOCO_MODELS_DIR) + "/" + name + ".xml";
}
std::string airframe_path(const std::string& name) {
  return std::string(SMCMPC_AIRFRAMES_DIR) + "/" + name + ".json";
}
std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// The MJCF text with its <motor .../> lines put in the order `order` (indices of the motors as
/// they appear in the file).
std::string permute_motors(const std::string& xml, const std::vector<int>& order) {
  std::vector<std::string> lines, motors;
  std::istringstream in(xml);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::size_t first = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find("<motor ") != std::string::npos) {
      if (first == lines.size()) first = i;
      motors.push_back(lines[i]);
    }
  }
  EXPECT_EQ(motors.size(), order.size());
  std::string out;
  std::size_t k = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find("<motor ") != std::string::npos) {
      out += motors[std::size_t(order[k++])] + "\n";
    } else {
      out += lines[i] + "\n";
    }
  }
  return out;
}

/// `xml` with the first occurrence of `from` replaced by `to` (the edit must apply).
std::string edit(const std::string& xml, const std::string& from, const std::string& to) {
  const std::size_t p = xml.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p == std::string::npos) return xml;
  return xml.substr(0, p) + to + xml.substr(p + from.size());
}

double rel(double a, double b) {
  const double s = std::max(std::abs(a), std::abs(b));
  return s > 0.0 ? std::abs(a - b) / s : 0.0;
}

/// Every field of two airframes, to 1e-9 relative (vectors and the tensor relative to their
/// largest entry). Rotor lag is not compared (the MJCF models leave it out, docs/mujoco.md).
void expect_same_airframe(const Airframe<double>& a, const Airframe<double>& e,
                          const std::string& what) {
  const double tol = 1e-9;
  EXPECT_LE(rel(a.mass_kg, e.mass_kg), tol) << what << " mass_kg " << a.mass_kg;
  EXPECT_LE(rel(a.g_m_s2, e.g_m_s2), tol) << what << " g_m_s2";
  const double I_scale = e.inertia_kgm2.cwiseAbs().maxCoeff();
  EXPECT_LE((a.inertia_kgm2 - e.inertia_kgm2).cwiseAbs().maxCoeff(), tol * I_scale)
      << what << " inertia_kgm2\n"
      << a.inertia_kgm2 << "\nexpected\n"
      << e.inertia_kgm2;
  for (std::size_t i = 0; i < 4; ++i) {
    const RotorSpec<double>&ra = a.rotors[i], &re = e.rotors[i];
    const std::string r = what + " rotors[" + std::to_string(i) + "].";
    EXPECT_LE((ra.position_m - re.position_m).norm(), tol * re.position_m.norm())
        << r << "position_m " << ra.position_m.transpose() << " expected "
        << re.position_m.transpose();
    EXPECT_EQ(ra.spin, re.spin) << r << "spin";
    EXPECT_LE(rel(ra.b_Ns2, re.b_Ns2), tol) << r << "b_Ns2";
    EXPECT_LE(rel(ra.d_f_Nms2, re.d_f_Nms2), tol) << r << "d_f_Nms2";
    EXPECT_LE(rel(ra.Jr_kgm2, re.Jr_kgm2), tol) << r << "Jr_kgm2";
    EXPECT_LE(rel(ra.omega_max_rad_s, re.omega_max_rad_s), tol) << r << "omega_max_rad_s";
    EXPECT_LE(std::abs(ra.omega_min_rad_s - re.omega_min_rad_s), tol * re.omega_max_rad_s)
        << r << "omega_min_rad_s";
  }
}

/// The JSON airframe the model was written from, with the one stated deviation: paper.xml's
/// I_zz is 0.008 (MuJoCo refuses Table 1's I_zz > I_xx + I_yy; examples/mujoco/paper.xml).
Airframe<double> json_airframe(const std::string& name) {
  Airframe<double> a = sim::read_airframe_file(airframe_path(name));
  if (name == "paper") {
    EXPECT_EQ(a.inertia_kgm2(2, 2), 0.0084);
    a.inertia_kgm2(2, 2) = a.inertia_kgm2(0, 0) + a.inertia_kgm2(1, 1);
  }
  return a;
}

const char* const kModels[] = {"paper", "micro_30g", "x_1300g_unequal"};

TEST(MujocoPlant, DerivedAirframeEqualsTheAirframeFile) {
  for (const char* name : kModels) {
    const MujocoPlant plant(model_path(name));
    expect_same_airframe(plant.airframe(), json_airframe(name), name);
    EXPECT_EQ(plant.substeps(), 1) << name;
  }
}

// A study's vehicle through MuJoCo's model fields (MujocoPlantOptions::mass_kg,
// inertia_diag_kgm2; scenario plant.mass_kg, plant.I.._kgm2): the derived airframe has the mass
// and the diagonal asked, the 1.3 kg frame keeps its product of inertia I_xz = -0.002, a NaN
// entry keeps that moment, and a diagonal that is no rigid body's is refused by name. The
// vehicle then flies as that body: hovering level at the new mass needs its weight in thrust.
TEST(MujocoPlant, AStudysMassAndInertiaGoIntoTheModelsFields) {
  mujoco::MujocoPlantOptions o;
  o.mass_kg = 1.5;
  o.inertia_diag_kgm2 = Vec3<double>(0.03, std::nan(""), 0.055);
  const MujocoPlant nominal(model_path("x_1300g_unequal"));
  const MujocoPlant plant(model_path("x_1300g_unequal"), o);
  const Airframe<double>& a = plant.airframe();
  EXPECT_NEAR(a.mass_kg, 1.5, 1e-12);
  EXPECT_NEAR(a.inertia_kgm2(0, 0), 0.03, 1e-12);
  EXPECT_NEAR(a.inertia_kgm2(1, 1), nominal.airframe().inertia_kgm2(1, 1), 1e-12);
  EXPECT_NEAR(a.inertia_kgm2(2, 2), 0.055, 1e-12);
  EXPECT_NEAR(a.inertia_kgm2(0, 2), -0.002, 1e-12);
  EXPECT_NEAR(a.inertia_kgm2(0, 1), nominal.airframe().inertia_kgm2(0, 1), 1e-12);
  EXPECT_LT((plant.com_body_m() - nominal.com_body_m()).norm(), 1e-12);  // one body: CoM kept
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT((a.rotors[i].position_m - nominal.airframe().rotors[i].position_m).norm(), 1e-12);
  }
  // Level hover at rest: a quarter of the new weight on each rotor holds it (z acceleration 0).
  MujocoPlant flown(model_path("x_1300g_unequal"), o);
  State<double> x = State<double>::Zero();
  x(state_index::kZ) = 1.0;
  flown.set_state(x);
  const double g = a.g_m_s2;
  Eigen::Vector4d thrust;
  // Equal thrusts give no roll or pitch only for a symmetric frame; the unequal arms need the
  // mixer's split of the hover wrench.
  const Mixer<double> mixer(a, MixerMode::kClip);
  MixerOutput<double> mo;
  ASSERT_EQ(mixer.mix(Eigen::Vector4d(0, 0, 0, 1.5 * g), mo), Status::kOk);
  for (int i = 0; i < 4; ++i) thrust(i) = a.rotors[i].b_Ns2 * mo.omega_rad_s(i) * mo.omega_rad_s(i);
  ASSERT_TRUE(flown.step_thrust(thrust));
  EXPECT_NEAR(flown.state()(state_index::kZd), 0.0, 1e-9);
  // No rigid body: I_zz above I_xx + I_yy.
  mujoco::MujocoPlantOptions bad;
  bad.inertia_diag_kgm2 = Vec3<double>(0.01, 0.01, 0.05);
  try {
    MujocoPlant p(model_path("x_1300g_unequal"), bad);
    ADD_FAILURE() << "a tensor with I_zz > I_xx + I_yy was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("inertia_diag_kgm2"), std::string::npos) << e.what();
  }
  mujoco::MujocoPlantOptions light;
  light.mass_kg = -1.0;
  EXPECT_THROW(MujocoPlant(model_path("x_1300g_unequal"), light), ConfigError);
}

TEST(MujocoPlant, TheCentreOfMassIsWhereTheStateIsTaken) {
  // x_1300g_unequal.xml: body origin in the rotor plane, centre of mass 0.065 m below it.
  MujocoPlant plant(model_path("x_1300g_unequal"));
  EXPECT_NEAR(plant.com_body_m()(2), -0.065, 1e-12);
  State<double> x = State<double>::Zero();
  x << 0.3, -0.2, 1.5, 0.2, -0.1, 0.7, 0.4, 0.1, -0.3, 0.5, -0.6, 0.8;
  plant.set_state(x);
  const State<double> back = plant.state();
  EXPECT_LE((back - x).cwiseAbs().maxCoeff(), 1e-12) << back.transpose();
  // MuJoCo's own centre of mass and its velocity (subtree_com, mj_subtreeVel's
  // subtree_linvel) are the state's position and velocity; the body origin sits 0.065 m along
  // z_B above it.
  mjData* d = plant.data();
  mj_subtreeVel(plant.model(), d);
  const int b = plant.body_id();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(d->subtree_com[3 * b + i], x(i), 1e-12) << i;
    EXPECT_NEAR(d->subtree_linvel[3 * b + i], x(6 + i), 1e-12) << i;
  }
  const Mat3<double> R =
      rotation_from_quaternion(quaternion_from_euler(EulerZYX<double>{x(3), x(4), x(5)}));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(d->qpos[i], x(i) + 0.065 * R(i, 2), 1e-12) << i;
  }
  // MuJoCo's body-frame angular velocity is W(phi, theta) times the Euler rates.
  const Vec3<double> w_B = body_rates_from_euler_rates(EulerZYX<double>{x(3), x(4), x(5)},
                                                       Vec3<double>(x.segment<3>(9)));
  EXPECT_LE((plant.body_rates_rad_s() - w_B).norm(), 1e-12);
}

/// One tick from rest at hover plus `torque` [N m]: the body rates reached, and the ones
/// I^-1 tau T predicts (constant torque from rest: exact up to the second-order w x I w).
void torque_response(const std::string& name, const Vec3<double>& torque, Vec3<double>& got,
                     Vec3<double>& want) {
  MujocoPlant plant(model_path(name));
  const Airframe<double>& af = plant.airframe();
  State<double> x = State<double>::Zero();
  x(2) = 1.0;
  plant.set_state(x);
  const Mixer<double> mixer(af);
  MixerOutput<double> mo;
  const Vec4<double> wrench(torque(0), torque(1), torque(2), af.hover_thrust_N());
  ASSERT_EQ(mixer.mix(wrench, mo), Status::kOk);
  ASSERT_EQ(mo.saturated_low | mo.saturated_high, 0) << name;
  ASSERT_TRUE(plant.step(mo.omega_rad_s));
  got = plant.body_rates_rad_s();
  Mat3<double> I_inv = af.inertia_kgm2.inverse();
  want = I_inv * torque * plant.tick_s();
}

TEST(MujocoPlant, PureRollPitchAndYawTorquesTurnTheVehicleTheRightWay) {
  for (const char* name : kModels) {
    const MujocoPlant probe(model_path(name));
    const Airframe<double>& af = probe.airframe();
    // A torque of 2 % of the hover thrust times the mean arm: inside every rotor's limits.
    const double tau = 0.02 * af.hover_thrust_N() * af.model().l_m;
    for (int axis = 0; axis < 3; ++axis) {
      Vec3<double> t = Vec3<double>::Zero();
      t(axis) = axis == 2 ? 0.2 * tau : tau;
      Vec3<double> got, want;
      torque_response(name, t, got, want);
      const std::string what = std::string(name) + " axis " + std::to_string(axis);
      EXPECT_GT(got(axis), 0.0) << what << ": " << got.transpose();
      EXPECT_LE((got - want).norm(), 1e-3 * want.norm())
          << what << ": " << got.transpose() << " want " << want.transpose();
    }
  }
}

TEST(MujocoPlant, TheRotorsGyroscopicTorqueHasTheSignOfEqs10And11) {
  // Rolling at p = 1 rad/s with the counter-clockwise rotors faster (net rotor momentum h_r > 0
  // along +z_B): -w x (h_r z_B) = (-q h_r, p h_r, 0), so the pitch rate grows by p h_r / I_yy
  // per second more than without the rotors' momentum (Eq. (11): +J_r / I_yy phi_dot Omega).
  for (const char* name : kModels) {
    mujoco::MujocoPlantOptions no_gyro;
    no_gyro.rotor_gyroscopics = false;
    MujocoPlant with(model_path(name)), without(model_path(name), no_gyro);
    const Airframe<double>& af = with.airframe();
    State<double> x = State<double>::Zero();
    x(2) = 1.0;
    x(9) = 1.0;  // roll rate [rad/s]
    with.set_state(x);
    without.set_state(x);
    const double t_h = af.hover_thrust_N() / 4.0;
    const Vec4<double> thrust(0.9 * t_h, 0.9 * t_h, 1.1 * t_h, 1.1 * t_h);  // 3, 4 ccw faster
    double h_r = 0.0;
    for (int i = 0; i < 4; ++i) {
      const RotorSpec<double>& r = af.rotors[std::size_t(i)];
      h_r += -r.yaw_sign() * r.Jr_kgm2 * std::sqrt(thrust(i) / r.b_Ns2);
    }
    ASSERT_GT(h_r, 0.0) << name;
    ASSERT_TRUE(with.step_thrust(thrust));
    ASSERT_TRUE(without.step_thrust(thrust));
    const Vec3<double> dw = with.body_rates_rad_s() - without.body_rates_rad_s();
    const Vec3<double> want =
        af.inertia_kgm2.inverse() * Vec3<double>(0.0, 1.0 * h_r, 0.0) * with.tick_s();
    EXPECT_GT(dw(1), 0.0) << name;
    EXPECT_LE((dw - want).norm(), 2e-3 * want.norm())
        << name << ": " << dw.transpose() << " want " << want.transpose();
  }
}

TEST(MujocoPlant, ADisturbanceIsAWorldForceAtTheCentreOfMassAndABodyTorque) {
  // x_1300g_unequal: centre of mass 6.5 cm below the body origin, a product of inertia, yawed
  // by 0.5 rad. At hover thrust, one tick of a 0.5 N world-x force and a 0.01 N m body-pitch
  // torque: the centre of mass accelerates by F / m along world x (no rotation from the force)
  // and the body rates by I^-1 tau (the torque in body axes).
  MujocoPlant plant(model_path("x_1300g_unequal"));
  const Airframe<double>& af = plant.airframe();
  State<double> x = State<double>::Zero();
  x(2) = 1.0;
  x(5) = 0.5;
  plant.set_state(x);
  const ConstantDisturbance<double> dist(Vec3<double>(0.5, 0, 0), Vec3<double>(0, 0.01, 0));
  plant.set_disturbance(&dist);
  MixerOutput<double> mo;
  ASSERT_EQ(Mixer<double>(af).mix(Vec4<double>(0, 0, 0, af.hover_thrust_N()), mo), Status::kOk);
  ASSERT_TRUE(plant.step(mo.omega_rad_s));
  const State<double> after = plant.state();
  const double T = plant.tick_s();
  EXPECT_NEAR(after(6), 0.5 / af.mass_kg * T, 1e-4 * 0.5 / af.mass_kg * T);
  EXPECT_NEAR(after(7), 0.0, 1e-4 * 0.5 / af.mass_kg * T);
  const Vec3<double> want = af.inertia_kgm2.inverse() * Vec3<double>(0, 0.01, 0) * T;
  EXPECT_LE((plant.body_rates_rad_s() - want).norm(), 1e-3 * want.norm())
      << plant.body_rates_rad_s().transpose() << " want " << want.transpose();
}

/// Closed-loop flight on the MuJoCo plant with our controller, the user's own loop: at tick
/// k the state at t_k, the controller's rotor speeds, one tick of MuJoCo. The position-error
/// RMS from `from_s` on (the error at each tick's start, as the harness's TickRecord) and the
/// largest yaw error.
struct Flown {
  double rms_m = 0.0, yaw_max_rad = 0.0;
  std::vector<Vec3<double>> positions;
  bool ok = true;
};

Flown fly_mujoco(MujocoPlant& plant, const ControllerConfig<double>& cfg,
                 const Trajectory<double>& traj, const DisturbanceProfile<double>& dist,
                 const State<double>& x0, double duration_s, double from_s = 0.0) {
  // 52 KB: on the heap.
  const auto ctrl = std::make_unique<Controller<double, 10>>(cfg);
  plant.set_state(x0);
  plant.set_disturbance(&dist);
  Flown f;
  const long ticks = std::lround(duration_s / plant.tick_s());
  double sum_sq = 0.0;
  long n = 0;
  ControllerOutput<double> out;
  TrajectoryPoint<double> ref;
  for (long k = 0; k < ticks; ++k) {
    const double t = double(k) * plant.tick_s();
    const State<double> x = plant.state();
    const Status st = ctrl->step(t, x, traj, out);
    if (st == Status::kNonFiniteInput || st == Status::kLossOfControl) f.ok = false;
    traj.evaluate(t, ref);
    if (t >= from_s) {
      sum_sq += (x.head<3>() - ref.pos_m).squaredNorm();
      ++n;
    }
    f.yaw_max_rad = std::max(f.yaw_max_rad, std::abs(std::remainder(x(5) - ref.yaw_rad, 2 * M_PI)));
    f.positions.push_back(x.head<3>());
    f.ok = plant.step(out.omega_rad_s) && f.ok;
  }
  plant.set_disturbance(nullptr);
  f.rms_m = std::sqrt(sum_sq / double(std::max(n, 1L)));
  return f;
}

Flown fly_mujoco(MujocoPlant& plant, const Trajectory<double>& traj, const State<double>& x0,
                 double duration_s) {
  const NoDisturbance<double> none;
  return fly_mujoco(plant, ControllerConfig<double>::digital(plant.airframe()), traj, none, x0,
                    duration_s);
}

/// The same flight on our own plant (simulate(), the true vehicle = the same airframe, no
/// noise, lag or wind).
Flown fly_ours(const Airframe<double>& af, const ControllerConfig<double>& cfg,
               const Trajectory<double>& traj, const DisturbanceProfile<double>& dist,
               const State<double>& x0, double duration_s, double from_s = 0.0) {
  struct Rms final : sim::TickObserver {
    explicit Rms(double from) : from_s(from) {}
    void on_tick(const sim::TickRecord& r) override {
      yaw = std::max(yaw, std::abs(std::remainder(r.x(5) - r.ref.yaw_rad, 2 * M_PI)));
      if (r.status == Status::kLossOfControl) lost = true;
      if (r.t_s < from_s) return;
      sum_sq += (r.x.head<3>() - r.ref.pos_m).squaredNorm();
      ++n;
    }
    double from_s, sum_sq = 0.0, yaw = 0.0;
    long n = 0;
    bool lost = false;
  } rec(from_s);
  sim::VehicleParams v = sim::VehicleParams::ideal(af.model());
  v.airframe = af;
  sim::SimSettings s;
  s.duration_s = duration_s;
  s.x0 = x0;
  const sim::RunResult r = sim::simulate(cfg, v, traj, dist, s, &rec);
  Flown f;
  f.ok = r.ok && !rec.lost;
  f.rms_m = std::sqrt(rec.sum_sq / double(std::max(rec.n, 1L)));
  f.yaw_max_rad = rec.yaw;
  return f;
}

double fly_ours(const Airframe<double>& af, const Trajectory<double>& traj, const State<double>& x0,
                double duration_s) {
  const NoDisturbance<double> none;
  const Flown f = fly_ours(af, ControllerConfig<double>::digital(af), traj, none, x0, duration_s);
  EXPECT_TRUE(f.ok);
  return f.rms_m;
}

TEST(MujocoPlant, AFilterActuatorIsAThrustLagThatStartsAtHover) {
  // The paper's model with each <motor> a <general dyntype="filter" dynprm="0.02">: a 20 ms lag
  // on thrust. It is read as rotor_time_constant_s, and set_state() starts the activations at
  // the level-hover thrust, so hovering at the reference stays put (with the activations at 0
  // the vehicle would drop for the first tens of milliseconds).
  std::string xml = read_text(model_path("paper"));
  for (int i = 0; i < 4; ++i) {
    xml = edit(xml, "<motor name=", "<general dyntype=\"filter\" dynprm=\"0.02\" name=");
  }
  MujocoPlant plant = MujocoPlant::from_xml_string(xml);
  EXPECT_EQ(plant.airframe().rotor_time_constant_s, 0.02);
  const Vec3<double> c(0, 0, 1);
  State<double> at_c = State<double>::Zero();
  at_c(2) = 1.0;
  const Flown f = fly_mujoco(plant, StepTrajectory(c, c, 1e9), at_c, 1.0);
  EXPECT_TRUE(f.ok);
  EXPECT_LE(f.rms_m, 1e-9);
  // The lag is there: a thrust step reaches 1 - exp(-T / tau) of its size in one tick (the
  // filter integrated by RK4 at 1 ms).
  plant.set_state(at_c);
  const double hover_N = plant.airframe().hover_thrust_N() / 4.0;
  ASSERT_TRUE(plant.step_thrust(Vec4<double>::Constant(2.0 * hover_N)));
  const mjData* d = plant.data();
  const double want = hover_N * (2.0 - std::exp(-plant.tick_s() / 0.02));
  EXPECT_NEAR(d->act[plant.actuator_of_rotor(0)], want, 1e-6 * want);
}

TEST(MujocoPlant, AHalfMillisecondTimestepIsTwoMujocoStepsPerTick) {
  const std::string xml = read_text(model_path("paper"));
  MujocoPlant fine =
      MujocoPlant::from_xml_string(edit(xml, "timestep=\"0.001\"", "timestep=\"0.0005\""));
  MujocoPlant coarse = MujocoPlant::from_xml_string(xml);
  EXPECT_EQ(fine.substeps(), 2);
  const Vec3<double> c(0, 0, 1);
  const StepTrajectory step(c, c + Vec3<double>(1, 0, 0), 0.5);
  State<double> x0 = State<double>::Zero();
  x0(2) = 1.0;
  const Flown a = fly_mujoco(fine, step, x0, 3.0), b = fly_mujoco(coarse, step, x0, 3.0);
  EXPECT_NEAR(fine.time_s(), 3.0, 1e-9);
  EXPECT_NEAR(a.rms_m / b.rms_m, 1.0, 1e-3) << a.rms_m << " " << b.rms_m;
  mujoco::MujocoPlantOptions bad;
  bad.tick_s = 0.0;
  const std::string msg = [&] {
    try {
      (void)MujocoPlant::from_xml_string(xml, bad);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_NE(msg.find("MujocoPlantOptions::tick_s"), std::string::npos) << msg;
}

TEST(MujocoPlant, ActuatorsListedInAnotherOrderMapToTheSameRotorsAndFlyIdentically) {
  for (const char* name : kModels) {
    const std::string xml = read_text(model_path(name));
    MujocoPlant a = MujocoPlant::from_xml_string(xml);
    MujocoPlant b = MujocoPlant::from_xml_string(permute_motors(xml, {2, 0, 3, 1}));
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(a.actuator_name(i), b.actuator_name(i)) << name << " rotor " << i + 1;
    }
    EXPECT_NE(a.actuator_of_rotor(0), b.actuator_of_rotor(0)) << name << ": not permuted";
    expect_same_airframe(b.airframe(), a.airframe(), name);
    const Vec3<double> c(0, 0, 1);
    const StepTrajectory step(c, c + Vec3<double>(1, 0, 0), 0.5);
    State<double> x0 = State<double>::Zero();
    x0(2) = 1.0;
    const Flown fa = fly_mujoco(a, step, x0, 2.0);
    const Flown fb = fly_mujoco(b, step, x0, 2.0);
    ASSERT_EQ(fa.positions.size(), fb.positions.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < fa.positions.size(); ++k) {
      worst = std::max(worst, (fa.positions[k] - fb.positions[k]).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst, 1e-9) << name;
    EXPECT_GT((fa.positions.back() - c).norm(), 0.5) << name << ": the step did not fly";
  }
}

TEST(MujocoPlant, OurModelsMapToTheAirframeFilesRotorOrder) {
  // micro_30g.xml lists Bitcraze's M1..M4, x_1300g_unequal.xml the iris rotor_0..3.
  const MujocoPlant micro(model_path("micro_30g"));
  const char* const micro_names[] = {"m4", "m2", "m1", "m3"};
  const MujocoPlant x(model_path("x_1300g_unequal"));
  const char* const x_names[] = {"rotor_2", "rotor_3", "rotor_0", "rotor_1"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(micro.actuator_name(i), std::string("actuator '") + micro_names[i] + "'");
    EXPECT_EQ(x.actuator_name(i), std::string("actuator '") + x_names[i] + "'");
  }
}

/// The ConfigError message of loading `xml`, or "" when it loads.
std::string refusal(const std::string& xml) {
  try {
    (void)MujocoPlant::from_xml_string(xml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(MujocoPlant, ModelsThatCannotBeMappedAreRefusedNamingTheActuator) {
  const std::string xml = read_text(model_path("paper"));
  struct Bad {
    const char* what;
    std::string xml;
    std::vector<std::string> message_has;
  };
  const std::string right_cw = edit(xml, "site=\"site_right\" gear=\"0 0 1 0 0 -0.0379",
                                    "site=\"site_right\" gear=\"0 0 1 0 0 0.0379");
  const std::vector<Bad> bad = {
      {"rotors on one side spinning alike (front and right cw, back and left ccw)",
       edit(right_cw, "site=\"site_back\" gear=\"0 0 1 0 0 0.0379",
            "site=\"site_back\" gear=\"0 0 1 0 0 -0.0379"),
       {"yaw torque is not controllable", "rotor_front", "rotor_right"}},
      {"three clockwise rotors", right_cw, {"two clockwise", "'rotor_right' cw"}},
      {"a thrust axis not along z_B",
       edit(xml, "<site name=\"site_left\" pos=\"0 0.21 0\"/>",
            "<site name=\"site_left\" pos=\"0 0.21 0\" zaxis=\"0.1 0 1\"/>"),
       {"actuator 'rotor_left'", "z axis"}},
      {"two actuators in one place",
       edit(xml, "<site name=\"site_back\" pos=\"-0.21 0 0\"/>",
            "<site name=\"site_back\" pos=\"0.21 0 0\"/>"),
       {"actuator 'rotor_front'", "actuator 'rotor_back'", "same place"}},
      {"a site not on the vehicle",
       edit(xml, "<geom name=\"ground\"",
            "<site name=\"site_world\" pos=\"0 0.21 0\"/>\n    <geom name=\"ground\""),
       {}},
      {"a sideways force in the gear",
       edit(xml, "site=\"site_right\" gear=\"0 0 1 0", "site=\"site_right\" gear=\"0.2 0 1 0"),
       {"actuator 'rotor_right'.gear[0]"}},
      {"five actuators",
       edit(xml, "</actuator>",
            "  <motor name=\"rotor_extra\" site=\"site_left\" gear=\"0 0 1 0 0 0.1\" "
            "ctrllimited=\"true\" ctrlrange=\"0 1\"/>\n  </actuator>"),
       {"nu = 5", "rotor_extra"}},
      {"no thrust coefficient",
       edit(edit(xml, "<size nuser_actuator=\"2\"/>", ""), "user=\"2.9e-5 6e-5\"", ""),
       {}},
  };
  for (const Bad& b : bad) {
    std::string x = b.xml;
    std::vector<std::string> has = b.message_has;
    if (std::string(b.what) == "a site not on the vehicle") {
      x = edit(x, "site=\"site_left\" gear", "site=\"site_world\" gear");
      has = {"actuator 'rotor_left'", "site 'site_world' is not on the vehicle"};
    }
    if (std::string(b.what) == "no thrust coefficient") {
      // Every actuator's user data removed: the first actuator is named.
      for (int i = 0; i < 3; ++i) x = edit(x, "user=\"2.9e-5 6e-5\"", "");
      has = {"actuator 'rotor_front'", "thrust coefficient"};
    }
    const std::string msg = refusal(x);
    ASSERT_FALSE(msg.empty()) << b.what << ": loaded";
    for (const std::string& h : has)
      EXPECT_NE(msg.find(h), std::string::npos) << b.what << ": " << msg;
    std::printf("refused (%s): %s\n", b.what, msg.c_str());
  }
  // A file MuJoCo itself cannot read: its own message.
  const std::string msg = refusal(edit(xml, "<freejoint", "<freejoint bogus=\"1\""));
  EXPECT_NE(msg.find("MuJoCo could not load"), std::string::npos) << msg;
  EXPECT_NE(msg.find("bogus"), std::string::npos) << msg;
  // A timestep that does not divide the tick.
  const std::string dt = refusal(edit(xml, "timestep=\"0.001\"", "timestep=\"0.0003\""));
  EXPECT_NE(dt.find("option.timestep"), std::string::npos) << dt;
}

TEST(MujocoPlant, ClosedLoopMatchesOurPlantWithin5Percent) {
  struct Case {
    const char* model;
  };
  const Vec3<double> c(0, 0, 1);
  const StepTrajectory hover(c, c, 1e9), step_x(c, c + Vec3<double>(1, 0, 0), 1.0),
      step_z(c, c + Vec3<double>(0, 0, 1), 1.0);
  State<double> at_c = State<double>::Zero();
  at_c(2) = 1.0;
  // Hover from an offset start: 0.2 m, -0.1 m, -0.1 m away and 0.3 rad of yaw.
  State<double> off = at_c;
  off(0) = 0.2;
  off(1) = -0.1;
  off(2) = 0.9;
  off(5) = 0.3;
  struct Flight {
    const char* name;
    const Trajectory<double>* traj;
    const State<double>* x0;
    double duration_s;
  };
  const Flight flights[] = {{"hover from an offset", &hover, &off, 6.0},
                            {"step x 1 m", &step_x, &at_c, 8.0},
                            {"step z 1 m", &step_z, &at_c, 8.0}};
  for (const char* name : kModels) {
    MujocoPlant plant(model_path(name));
    // Hover at the reference: both stay put.
    const Flown still = fly_mujoco(plant, hover, at_c, 2.0);
    EXPECT_LE(still.rms_m, 1e-9) << name;
    for (const Flight& f : flights) {
      const Flown mj = fly_mujoco(plant, *f.traj, *f.x0, f.duration_s);
      const double ours = fly_ours(plant.airframe(), *f.traj, *f.x0, f.duration_s);
      std::printf("| %s | %s | %.6f | %.6f | %.6f |\n", name, f.name, mj.rms_m, ours,
                  mj.rms_m / ours);
      EXPECT_TRUE(mj.ok) << name << " " << f.name;
      EXPECT_LE(std::abs(mj.rms_m / ours - 1.0), 0.05)
          << name << " " << f.name << ": MuJoCo " << mj.rms_m << " m, ours " << ours << " m";
    }
  }
}

// A centre of mass 1 cm off where the controller's airframe has it, along x and y (the
// weight's moment about the rotors' centre, a torque the laws do not know of), on MuJoCo's
// rigid body: flight() designed for the model as written, flown on the model with its
// <inertial pos> moved. Offset-free attitude (offset_free.attitude) holds the point; without it
// the sampled band holds the torque with an attitude offset that the position carries.
TEST(MujocoPlant, ACentreOfMassOffsetLeavesNoOffsetWithTheAttitudeEstimate) {
  const Vec3<double> c(0, 0, 1);
  const StepTrajectory hover(c, c, 1e9);
  State<double> x0 = State<double>::Zero();
  x0(2) = 1.0;
  const NoDisturbance<double> none;
  struct Model {
    const char* name;
    const char* from;
    const char* to;
  };
  for (const Model& m : {Model{"paper", "<inertial pos=\"0 0 0\"", "<inertial pos=\"0.01 0.01 0\""},
                         Model{"x_1300g_unequal", "<inertial pos=\"0 0 -0.065\"",
                               "<inertial pos=\"0.01 0.01 -0.065\""}}) {
    const std::string xml = read_text(model_path(m.name));
    const Airframe<double> af = MujocoPlant::from_xml_string(xml).airframe();
    MujocoPlant moved = MujocoPlant::from_xml_string(edit(xml, m.from, m.to));
    const ControllerConfig<double> on = ControllerConfig<double>::flight(af);
    ControllerConfig<double> off = on;
    off.offset_free.attitude = false;
    // The mean position error over the last 5 s of a 20 s hover [m].
    auto offset = [&](const ControllerConfig<double>& cfg) {
      const Flown f = fly_mujoco(moved, cfg, hover, none, x0, 20.0);
      EXPECT_TRUE(f.ok) << m.name;
      Vec3<double> mean = Vec3<double>::Zero();
      const std::size_t from = f.positions.size() * 3 / 4;
      for (std::size_t i = from; i < f.positions.size(); ++i) mean += f.positions[i] - c;
      return Vec3<double>(mean / double(f.positions.size() - from));
    };
    const Vec3<double> e_on = offset(on), e_off = offset(off);
    std::printf(
        "| %s, centre of mass (1, 1) cm off | offset %.4f mm (altitude %.4f) | without "
        "the attitude estimate %.4f mm |\n",
        m.name, 1e3 * e_on.norm(), 1e3 * std::abs(e_on(2)), 1e3 * e_off.norm());
    EXPECT_LT(e_on.norm(), 1e-4) << m.name;
    EXPECT_GT(e_off.norm(), 5.0 * e_on.norm()) << m.name;
  }
}

TEST(MujocoPlant, TheHarnessLoopOnMujocoGivesTheUsersLoopsFlightAndTheHarnessStatistics) {
  // mujoco::simulate() (the harness's tick order, statistics and TickRecords on a MujocoPlant)
  // flies the user's loop of fly_mujoco() above, and its IAE (ERRATA E13) and RMS are within 5 %
  // of sim::simulate()'s on our plant.
  MujocoPlant plant(model_path("x_1300g_unequal"));
  const Airframe<double>& af = plant.airframe();
  const ControllerConfig<double> cfg = ControllerConfig<double>::digital(af);
  const Vec3<double> c(0, 0, 1);
  const StepTrajectory step(c, c + Vec3<double>(1, 0, -0.5), 1.0);
  State<double> x0 = State<double>::Zero();
  x0(2) = 1.0;
  struct Count final : sim::TickObserver {
    void on_tick(const sim::TickRecord& r) override {
      EXPECT_EQ(r.tick, n);
      ++n;
    }
    void on_finish() override { finished = true; }
    long n = 0;
    bool finished = false;
  } count;
  sim::SimSettings s;
  s.duration_s = 4.0;
  s.x0 = x0;
  const NoDisturbance<double> none;
  const sim::RunResult mj = mujoco::simulate(cfg, plant, step, none, s, &count);
  ASSERT_TRUE(mj.ok) << mj.error;
  EXPECT_EQ(count.n, 4000);
  EXPECT_TRUE(count.finished);
  const Flown own = fly_mujoco(plant, cfg, step, none, x0, 4.0);
  EXPECT_NEAR(mj.stats.position_error_rms_m, own.rms_m, 1e-9 * own.rms_m);
  sim::VehicleParams v = sim::VehicleParams::ideal(af.model());
  v.airframe = af;
  const sim::RunResult ours = sim::simulate(cfg, v, step, none, s);
  ASSERT_TRUE(ours.ok) << ours.error;
  EXPECT_NEAR(mj.stats.position_error_rms_m / ours.stats.position_error_rms_m, 1.0, 0.05);
  for (int i = 0; i < 3; ++i) {  // x, y, z: the step moves x and z
    if (ours.iae[std::size_t(i)] < 1e-6) continue;
    EXPECT_NEAR(mj.iae[std::size_t(i)] / ours.iae[std::size_t(i)], 1.0, 0.05)
        << sim::kIaeNames[std::size_t(i)];
  }
  std::printf("harness loop on MuJoCo: RMS %.6f m, IAE x %.5f z %.5f; ours %.6f m, %.5f, %.5f\n",
              mj.stats.position_error_rms_m, mj.iae[0], mj.iae[2], ours.stats.position_error_rms_m,
              ours.iae[0], ours.iae[2]);
  // A controller rate that is not the plant's tick is refused by name.
  ControllerConfig<double> slow = cfg;
  slow.inner_rate_hz = 500.0;
  try {
    (void)mujoco::simulate(slow, plant, step, none, s);
    ADD_FAILURE() << "a 500 Hz controller on a 1 ms plant ran";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.inner_rate_hz"), std::string::npos)
        << e.what();
  }
}

// The side-by-side table of docs/mujoco.md: every flight of the airframe issue on the three
// models, and the paper's two cases on the paper's model, MuJoCo (drag off, as the files set
// it, and drag on: air at 1.2 kg/m^3, 1.8e-5 Pa s) against our plant. Each row prints
// | model | flight | MuJoCo RMS | ours | ratio | MuJoCo with drag | ratio | max yaw error MuJoCo
// / ours |; the drag-off RMS
// must agree within 5 % (the yaw flights, whose position error is below 0.1 mm, within 5 % or
// 2 micrometres).
TEST(FullMujocoPlant, SideBySideTable) {
  SMCMPC_REQUIRE_FULL_RUNS();
  const Vec3<double> c(0, 0, 1);
  State<double> at_c = State<double>::Zero();
  at_c(2) = 1.0;
  State<double> off = at_c;
  off(0) = 0.2;
  off(1) = -0.1;
  off(2) = 0.9;
  off(5) = 0.3;
  const NoDisturbance<double> none;
  const PaperDisturbance<double> paper_dist;
  for (const char* name : kModels) {
    const std::string xml = read_text(model_path(name));
    MujocoPlant plant = MujocoPlant::from_xml_string(xml);
    MujocoPlant dragged = MujocoPlant::from_xml_string(
        edit(xml, "density=\"0\" viscosity=\"0\"", "density=\"1.2\" viscosity=\"1.8e-5\""));
    const Airframe<double>& af = plant.airframe();
    const ControllerConfig<double> cfg = ControllerConfig<double>::digital(af);
    const double g = af.g_m_s2;
    const double cap_m_s2 = g * std::tan(ControllerConfig<double>::agile(af).envelope.max_tilt_rad);
    const double T_gentle = figure_eight_period_for_peak_acc_s(2.0, 1.0, 0.06 * g);
    const double T_fast = figure_eight_period_for_peak_acc_s(2.0, 1.0, 0.8 * cap_m_s2);
    const LissajousTrajectory<double> eight_gentle(figure_eight(2.0, 1.0, T_gentle, c));
    const LissajousTrajectory<double> eight_fast(figure_eight(2.0, 1.0, T_fast, c));
    const StepTrajectory hover(c, c, 1e9), sx(c, c + Vec3<double>(1, 0, 0), 1.0),
        sy(c, c + Vec3<double>(0, 1, 0), 1.0), sz(c, c + Vec3<double>(0, 0, 1), 1.0);
    const StepTrajectory yaw_p(c, c, 1.0, 3.0), yaw_m(c, c, 1.0, -3.0);
    const YawTurnTrajectory turn_p(c, 3.0, 1.0, 3.0), turn_m(c, -3.0, 1.0, 3.0);
    const auto helix = sim::make_trajectory(sim::PaperCase::kHelix);
    const auto waypoints = sim::make_trajectory(sim::PaperCase::kWaypoints);
    const State<double> x_paper = sim::paper_initial_state();
    struct Flight {
      const char* name;
      const Trajectory<double>* traj;
      const DisturbanceProfile<double>* dist;
      const State<double>* x0;
      double duration_s, from_s;
      bool yaw_only;
    };
    std::vector<Flight> flights = {
        {"hover from an offset", &hover, &none, &off, 6.0, 0.0, false},
        {"step x 1 m", &sx, &none, &at_c, 8.0, 0.0, false},
        {"step y 1 m", &sy, &none, &at_c, 8.0, 0.0, false},
        {"step z 1 m", &sz, &none, &at_c, 8.0, 0.0, false},
        {"yaw step +3 rad", &yaw_p, &none, &at_c, 8.0, 0.0, true},
        {"yaw step -3 rad", &yaw_m, &none, &at_c, 8.0, 0.0, true},
        {"yaw turn +3 rad (3 s)", &turn_p, &none, &at_c, 8.0, 0.0, true},
        {"yaw turn -3 rad (3 s)", &turn_m, &none, &at_c, 8.0, 0.0, true},
        {"figure-eight 0.06 g", &eight_gentle, &none, &at_c, T_gentle + 3.0, 3.0, false},
        {"figure-eight 80 % of capability", &eight_fast, &none, &at_c, T_fast + 3.0, 3.0, false},
    };
    if (std::string(name) == "paper") {
      flights.push_back({"Case I (helix, Eq. (65)-(66) disturbance)", helix.get(), &paper_dist,
                         &x_paper, sim::paper_case(sim::PaperCase::kHelix).duration_s, 0.0, false});
      flights.push_back({"Case II (waypoints, disturbance)", waypoints.get(), &paper_dist, &x_paper,
                         sim::paper_case(sim::PaperCase::kWaypoints).duration_s, 0.0, false});
    }
    for (const Flight& f : flights) {
      const Flown mj = fly_mujoco(plant, cfg, *f.traj, *f.dist, *f.x0, f.duration_s, f.from_s);
      const Flown dr = fly_mujoco(dragged, cfg, *f.traj, *f.dist, *f.x0, f.duration_s, f.from_s);
      const Flown us = fly_ours(af, cfg, *f.traj, *f.dist, *f.x0, f.duration_s, f.from_s);
      std::printf("| %s | %s | %.4g | %.4g | %.4f | %.4g | %.4f | %.3g / %.3g |\n", name, f.name,
                  mj.rms_m, us.rms_m, mj.rms_m / us.rms_m, dr.rms_m, dr.rms_m / mj.rms_m,
                  mj.yaw_max_rad, us.yaw_max_rad);
      const std::string what = std::string(name) + " " + f.name;
      EXPECT_TRUE(mj.ok) << what;
      EXPECT_TRUE(us.ok) << what;
      const double tol_m = f.yaw_only ? std::max(0.05 * us.rms_m, 2e-6) : 0.05 * us.rms_m;
      EXPECT_LE(std::abs(mj.rms_m - us.rms_m), tol_m)
          << what << ": MuJoCo " << mj.rms_m << " m, ours " << us.rms_m << " m";
    }
  }
}

}  // namespace
}  // namespace smcmpc
