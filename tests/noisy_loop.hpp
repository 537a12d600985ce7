// A closed loop written in the test, independent of the harness: the library's QuadDynamics
// integrated by RK4 between 1 kHz ticks, a Controller fed the true state plus seeded Gaussian
// noise (Box-Muller over std::mt19937_64, which the standard fixes bit for bit), and the rotor
// activity the issue asks about (issue 17, docs/smc.md Sec. 8). Used by test_noise_design.cpp and
// test_closed_loop_noise.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "smcmpc/controller.hpp"
#include "smcmpc/disturbance.hpp"
#include "smcmpc/dynamics.hpp"
#include "smcmpc/trajectory.hpp"

namespace smcmpc::test {

/// Gaussian samples from a fixed generator: the same numbers with every standard library.
class Gauss {
 public:
  explicit Gauss(std::uint64_t seed) : g_(seed) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = 0.0;
    while (u1 <= 0.0) u1 = double(g_() >> 11) * 0x1.0p-53;
    const double u2 = double(g_() >> 11) * 0x1.0p-53;
    const double rad = std::sqrt(-2.0 * std::log(u1)), ang = 2.0 * EIGEN_PI * u2;
    spare_ = rad * std::sin(ang);
    has_spare_ = true;
    return rad * std::cos(ang);
  }

 private:
  std::mt19937_64 g_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// Which state entries get noise: the table rows.
enum class NoiseRow { kNone, kAll, kAltitude, kHorizontal, kAngles, kRates };

inline const char* to_string(NoiseRow r) {
  switch (r) {
    case NoiseRow::kNone:
      return "none";
    case NoiseRow::kAll:
      return "all channels";
    case NoiseRow::kAltitude:
      return "z and z_dot only";
    case NoiseRow::kHorizontal:
      return "x, y, x_dot, y_dot only";
    case NoiseRow::kAngles:
      return "angles only";
    case NoiseRow::kRates:
      return "rates only";
  }
  return "?";
}

/// Per-entry sigma of the 12-state vector for `row`.
inline State<double> noise_sigmas(const SensorNoise<double>& n, NoiseRow row) {
  using namespace state_index;
  State<double> s = State<double>::Zero();
  const bool all = row == NoiseRow::kAll;
  if (all || row == NoiseRow::kHorizontal) {
    s(kX) = s(kY) = n.position_m;
    s(kXd) = s(kYd) = n.velocity_m_s;
  }
  if (all || row == NoiseRow::kAltitude) {
    s(kZ) = n.position_m;
    s(kZd) = n.velocity_m_s;
  }
  if (all || row == NoiseRow::kAngles) s(kPhi) = s(kTheta) = s(kPsi) = n.angle_rad;
  if (all || row == NoiseRow::kRates) s(kPhid) = s(kThetad) = s(kPsid) = n.rate_rad_s;
  return s;
}

struct NoisyRun {
  bool ok = true;  ///< finite, no divergence
  long ticks = 0;
  double mean_abs_domega = 0.0;        ///< mean over ticks k >= 1 and rotors of |w_i,k - w_i,k-1|
  double p99_abs_domega = 0.0;         ///< its 99th percentile
  double limit_fraction = 0.0;         ///< ticks with any rotor at 0 or w_max
  double position_rms_m = 0.0;         ///< 3-D distance to the reference at the ticks
  double iae[6] = {0, 0, 0, 0, 0, 0};  ///< x, y, z, phi, theta, psi (as the harness, ERRATA E13)
  Vec3<double> mean_error_m = Vec3<double>::Zero();  ///< from NoisyLoopSettings::mean_from_s
  std::vector<double> t_s;  ///< with record: times and rotor speeds of [record_from, +1 s)
  std::vector<Vec4<double>> omega;
};

struct NoisyLoopSettings {
  double duration_s = 10.0;
  std::uint64_t seed = 1;
  State<double> x0 = State<double>::Zero();
  double record_from_s = -1.0;  ///< < 0: no record
  double record_length_s = 1.0;
  /// The true vehicle's mass as a multiple of the model's (a payload: 1.3 is +30 %).
  double plant_mass_factor = 1.0;
  /// NoisyRun::mean_error_m is the mean of p - p_r over the ticks from this time on [s].
  double mean_from_s = 1e300;
};

/// The initial state of the paper's cases (ERRATA E14).
inline State<double> paper_x0() {
  State<double> x = State<double>::Zero();
  x(state_index::kX) = -1.0;
  x(state_index::kY) = 0.5;
  x(state_index::kPsi) = 0.5;
  return x;
}

/// Flies `traj` with a Controller built from `cfg` on the model airframe cfg.quad, with noise of
/// per-entry sigma `sig` on what the controller is fed, under `dist`.
inline NoisyRun fly_noisy(const ControllerConfig<double>& cfg, const Trajectory<double>& traj,
                          const DisturbanceProfile<double>& dist, const State<double>& sig,
                          const NoisyLoopSettings& s) {
  using namespace state_index;
  Controller<double, 10> ctrl(cfg);
  QuadParams<double> true_quad = cfg.quad;
  true_quad.mass_kg *= s.plant_mass_factor;
  const QuadDynamics<double> plant(true_quad);
  const double T = 1.0 / cfg.inner_rate_hz;
  const long n = std::lround(s.duration_s / T);
  const double wmax = cfg.quad.omega_max_rad_s();
  Gauss gauss(s.seed);
  State<double> x = s.x0;
  NoisyRun r;
  std::vector<double> dw;
  dw.reserve(std::size_t(4 * n));
  Vec4<double> prev = Vec4<double>::Zero();
  long at_limit = 0, mean_n = 0;
  double sq = 0.0;
  ControllerOutput<double> out;
  for (long k = 0; k < n; ++k) {
    const double t = double(k) * T;
    State<double> xm = x;
    for (int i = 0; i < 12; ++i) {
      if (sig(i) > 0.0) xm(i) += sig(i) * gauss();
    }
    xm(kPsi) = wrap_pi(xm(kPsi));
    (void)ctrl.step(t, xm, traj, out);
    const Vec4<double> w = out.omega_rad_s;
    bool lim = false;
    for (int i = 0; i < 4; ++i) {
      if (w(i) <= 0.0 || w(i) >= wmax * (1.0 - 1e-12)) lim = true;
      if (k > 0) dw.push_back(std::abs(w(i) - prev(i)));
    }
    if (lim) ++at_limit;
    prev = w;
    TrajectoryPoint<double> p;
    traj.evaluate(t, p);
    const Vec3<double> e = x.head<3>() - p.pos_m;
    sq += e.squaredNorm();
    if (t >= s.mean_from_s) {
      r.mean_error_m += e;
      ++mean_n;
    }
    r.iae[0] += std::abs(e(0)) * T;
    r.iae[1] += std::abs(e(1)) * T;
    r.iae[2] += std::abs(e(2)) * T;
    r.iae[3] += std::abs(x(kPhi) - out.phi_r) * T;
    r.iae[4] += std::abs(x(kTheta) - out.theta_r) * T;
    r.iae[5] += std::abs(x(kPsi) - p.yaw_rad) * T;
    if (s.record_from_s >= 0.0 && t >= s.record_from_s && t < s.record_from_s + s.record_length_s) {
      r.t_s.push_back(t);
      r.omega.push_back(w);
    }
    // RK4 over the tick with the rotor speeds held (zero-order hold).
    const auto f = [&](double tt, const State<double>& xx) {
      return plant.derivative(xx, w, disturbance_accel(dist, true_quad, tt));
    };
    const State<double> k1 = f(t, x);
    const State<double> k2 = f(t + T / 2, x + T / 2 * k1);
    const State<double> k3 = f(t + T / 2, x + T / 2 * k2);
    const State<double> k4 = f(t + T, x + T * k3);
    x += T / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    if (!all_finite(x) || x.head<3>().norm() > 1e3) {
      r.ok = false;
      break;
    }
    ++r.ticks;
  }
  if (!dw.empty()) {
    double sum = 0.0;
    for (double v : dw) sum += v;
    r.mean_abs_domega = sum / double(dw.size());
    const std::size_t i99 = std::min(dw.size() - 1, std::size_t(0.99 * double(dw.size())));
    std::nth_element(dw.begin(), dw.begin() + std::ptrdiff_t(i99), dw.end());
    r.p99_abs_domega = dw[i99];
  }
  if (mean_n > 0) r.mean_error_m /= double(mean_n);
  r.limit_fraction = r.ticks > 0 ? double(at_limit) / double(r.ticks) : 0.0;
  r.position_rms_m = r.ticks > 0 ? std::sqrt(sq / double(r.ticks)) : 0.0;
  return r;
}

/// A figure-eight (Lissajous 1:2) at constant altitude, gentle: x = A sin(w t), y = (A/2)
/// sin(2 w t), z = z0, yaw 0.
class FigureEight final : public Trajectory<double> {
 public:
  FigureEight(double amplitude_m = 1.0, double period_s = 20.0, double z_m = 1.0)
      : a_(amplitude_m), w_(2.0 * EIGEN_PI / period_s), z_(z_m) {}
  void evaluate(const double& t, TrajectoryPoint<double>& p) const noexcept override {
    const double s1 = std::sin(w_ * t), c1 = std::cos(w_ * t), s2 = std::sin(2 * w_ * t),
                 c2 = std::cos(2 * w_ * t);
    p.pos_m << a_ * s1, a_ / 2 * s2, z_;
    p.vel_m_s << a_ * w_ * c1, a_ * w_ * c2, 0.0;
    p.acc_m_s2 << -a_ * w_ * w_ * s1, -2 * a_ * w_ * w_ * s2, 0.0;
    p.yaw_rad = 0.0;
    p.yaw_rate_rad_s = 0.0;
    p.yaw_acc_rad_s2 = 0.0;
  }

 private:
  double a_, w_, z_;
};

}  // namespace smcmpc::test
