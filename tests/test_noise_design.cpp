// The noise-aware design (noise_design.hpp, docs/smc.md Sec. 8): the sizing rule's predicted
// noise-induced command against the command an Smc actually gives on a fixed state plus seeded
// Gaussian noise (through the design's MeasurementFilter), zero noise = digital(), the checks'
// field names, and the Schur-Cohn test of the filtered loops against Jury's test and against
// the plant.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "noisy_loop.hpp"
#include "smcmpc/controller.hpp"

namespace {

using namespace smcmpc;
using smcmpc::test::Gauss;
namespace si = smcmpc::state_index;

/// Measured std of the wrench and rms of its change per tick, per axis, on the hover state at
/// its reference plus noise `n` (every channel), through `cfg`'s filter and SMC.
void measure(const ControllerConfig<double>& cfg, const SensorNoise<double>& n, Vec4<double>& std_,
             Vec4<double>& step_rms) {
  const Smc<double> smc(cfg.quad, cfg.smc, cfg.smc_options);
  MeasurementFilter<double> filter(cfg.measurement_filter, 1.0 / cfg.inner_rate_hz);
  SmcReference<double> ref;
  ref.z = 1.0;
  State<double> x0 = State<double>::Zero();
  x0(si::kZ) = 1.0;
  Gauss g(7);
  const double sig[12] = {n.position_m,   n.position_m, n.position_m,   n.angle_rad,
                          n.angle_rad,    n.angle_rad,  n.velocity_m_s, n.velocity_m_s,
                          n.velocity_m_s, n.rate_rad_s, n.rate_rad_s,   n.rate_rad_s};
  const int warm = 5000, count = 40000;
  Vec4<double> sum = Vec4<double>::Zero(), sq = Vec4<double>::Zero(), dsq = Vec4<double>::Zero(),
               prev = Vec4<double>::Zero();
  for (int k = 0; k < warm + count; ++k) {
    State<double> x = x0;
    for (int i = 0; i < 12; ++i) x(i) += sig[i] * g();
    SmcOutput<double> out;
    ASSERT_EQ(smc.step(filter.apply(x), ref, out), Status::kOk);
    if (k >= warm) {
      sum += out.wrench;
      sq += out.wrench.cwiseProduct(out.wrench);
      const Vec4<double> dw = out.wrench - prev;
      if (k > warm) dsq += dw.cwiseProduct(dw);
    }
    prev = out.wrench;
  }
  const Vec4<double> mean = sum / count;
  std_ = (sq / count - mean.cwiseProduct(mean)).cwiseSqrt();
  step_rms = (dsq / (count - 1)).cwiseSqrt();
}

// The rule's prediction (docs/smc.md Sec. 8) times the inertia (mass for F_z) against the
// measured wrench, within 15 % (40 000 samples: the statistical error is about 1 %; the rest is
// the arctan's curvature and cos(phi) cos(theta) in Eq. (29), both second order). Checked on the
// noise-aware design (filtered; its ramp layer is linear) at the typical noise and three times
// it, and on digital() (unfiltered, the paper's slopes) at the typical noise. The linearisation
// needs std(s) well inside the band: digital()'s altitude at three times the noise (std(s_z) =
// 0.1 m/s = 1 / mu, on the arctan's knee) measures 32 % below the prediction, so it is left out.
TEST(NoiseDesign, PredictedCommandNoiseMatchesTheSmc) {
  for (double scale : {1.0, 3.0}) {
    SensorNoise<double> n = SensorNoise<double>::typical();
    n.position_m *= scale;
    n.velocity_m_s *= scale;
    n.angle_rad *= scale;
    n.rate_rad_s *= scale;
    for (bool aware : {true, false}) {
      if (!aware && scale > 1.0) continue;
      ControllerConfig<double> cfg = ControllerConfig<double>::digital();
      NoiseDesign d = design_for_noise(cfg, n);
      if (aware) {
        apply_noise_design(cfg, d);
      } else {  // the same model with digital()'s slopes and no filter
        for (int i = 0; i < 4; ++i) {
          d.axes[i].sigma_1_s = d.sigma_digital_1_s[i];
          d.axes[i].a_e = d.axes[i].a_d = 1.0;
        }
      }
      Vec4<double> std_, step;
      measure(cfg, n, std_, step);
      const double unit[4] = {cfg.quad.Ixx_kgm2, cfg.quad.Iyy_kgm2, cfg.quad.Izz_kgm2,
                              cfg.quad.mass_kg};
      for (int i = 0; i < 4; ++i) {
        AxisNoise a = d.axes[i];
        a.ref_step_var = 0.0;  // a fixed reference here: no MPC path
        const double p_std = std::sqrt(noise_command_var(a)) * unit[i];
        const double p_step = std::sqrt(noise_command_step_var(a)) * unit[i];
        EXPECT_NEAR(std_(i) / p_std, 1.0, 0.15) << "axis " << i << " aware " << aware << " x"
                                                << scale << ": " << std_(i) << " vs " << p_std;
        EXPECT_NEAR(step(i) / p_step, 1.0, 0.15) << "axis " << i << " aware " << aware << " x"
                                                 << scale << ": " << step(i) << " vs " << p_step;
      }
    }
  }
}

// The MPC path of the rule (docs/smc.md Sec. 8): a Controller at hover fed position and velocity
// noise on x, y only (through its own measurement filter: x, y as measured, x_dot, y_dot
// filtered) moves its roll and pitch references between outer steps by the predicted
// reference_step_std_rad, within 15 % (4 000 outer steps; the MPC's unconstrained first move is
// the LQR gain of the prediction, the box of Eq. (62) at 2.5 sigma clips a little).
TEST(NoiseDesign, PredictedReferenceStepMatchesTheController) {
  const auto n = SensorNoise<double>::typical();
  const NoiseDesign d = design_for_noise(ControllerConfig<double>::digital(), n);
  ASSERT_GT(d.reference_step_std_rad, 0.0);
  const ControllerConfig<double> cfg = ControllerConfig<double>::digital(n);
  EXPECT_EQ(cfg.measurement_filter.position_cutoff_hz, 0.0);  // x, y as measured
  EXPECT_EQ(cfg.measurement_filter.velocity_cutoff_hz, d.horizontal_cutoff_hz);
  Controller<double, 10> ctrl(cfg);
  class Hover final : public Trajectory<double> {
   public:
    void evaluate(const double& t_s, TrajectoryPoint<double>& out) const noexcept override {
      (void)t_s;
      out = TrajectoryPoint<double>{};
      out.pos_m << 0.0, 0.0, 1.0;
    }
  } target;
  State<double> x0 = State<double>::Zero();
  x0(si::kZ) = 1.0;
  Gauss g(11);
  ControllerOutput<double> out;
  double prev_phi = 0, prev_theta = 0, dsq_phi = 0, dsq_theta = 0;
  int steps = 0;
  const int warm = 100, outer = 4000;
  for (long k = 0; steps < warm + outer; ++k) {
    State<double> x = x0;
    x(si::kX) += n.position_m * g();
    x(si::kY) += n.position_m * g();
    x(si::kXd) += n.velocity_m_s * g();
    x(si::kYd) += n.velocity_m_s * g();
    ASSERT_EQ(ctrl.step(1e-3 * double(k), x, target, out), Status::kOk);
    if (!out.outer_updated) continue;
    if (steps > warm) {
      dsq_phi += (out.phi_r - prev_phi) * (out.phi_r - prev_phi);
      dsq_theta += (out.theta_r - prev_theta) * (out.theta_r - prev_theta);
    }
    prev_phi = out.phi_r;
    prev_theta = out.theta_r;
    ++steps;
  }
  const double rms_phi = std::sqrt(dsq_phi / (outer - 1)),
               rms_theta = std::sqrt(dsq_theta / (outer - 1));
  std::printf(
      "reference step per outer step: predicted %.4f rad, measured phi_r %.4f, theta_r %.4f\n",
      d.reference_step_std_rad, rms_phi, rms_theta);
  EXPECT_NEAR(rms_phi / d.reference_step_std_rad, 1.0, 0.15)
      << rms_phi << " vs " << d.reference_step_std_rad;
  EXPECT_NEAR(rms_theta / d.reference_step_std_rad, 1.0, 0.15)
      << rms_theta << " vs " << d.reference_step_std_rad;
}

// The design keeps every axis' tick-to-tick noise within its share (its own prediction), and
// digital() at the same noise does not (the rule is needed).
TEST(NoiseDesign, StaysWithinTheStatedSharesWhereDigitalDoesNot) {
  const auto n = SensorNoise<double>::typical();
  const NoiseDesignOptions o;
  const NoiseDesign d = design_for_noise(ControllerConfig<double>::digital(), n, o);
  ASSERT_TRUE(d.applied);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(d.command_step_rms[i], o.step_share * d.authority[i] * (1 + 1e-9)) << i;
    EXPECT_LE(d.command_std[i], o.level_share * d.authority[i] * (1 + 1e-9)) << i;
    EXPECT_GT(d.sigma_1_s[i], 0.0) << i;
    EXPECT_LE(d.sigma_1_s[i], d.sigma_digital_1_s[i]) << i;
    AxisNoise dig = d.axes[i];
    dig.sigma_1_s = d.sigma_digital_1_s[i];
    dig.a_e = dig.a_d = 1.0;
    EXPECT_GT(std::sqrt(noise_command_step_var(dig)), 5.0 * o.step_share * d.authority[i]) << i;
  }
  // The result builds (the SMC's check with the filter in the loop passes) and says so.
  const ControllerConfig<double> cfg = ControllerConfig<double>::digital(n);
  const Controller<double, 10> c(cfg);
  EXPECT_TRUE(c.smc().sampled_stable());
  EXPECT_GT(c.smc().stability().axes[0].filter_lag_s, 0.0);
  EXPECT_NE(c.smc().stability_message().find("first-order filter"), std::string::npos);
}

TEST(NoiseDesign, ZeroNoiseIsDigitalExactly) {
  const auto a = ControllerConfig<double>::digital(SensorNoise<double>{});
  const auto b = ControllerConfig<double>::digital();
  EXPECT_FALSE(a.measurement_filter.enabled());
  EXPECT_EQ(a.smc_options.band_slope_max_1_s, b.smc_options.band_slope_max_1_s);
  EXPECT_EQ(a.smc_options.period_s, b.smc_options.period_s);
  EXPECT_EQ(a.smc_options.band_product, b.smc_options.band_product);
  EXPECT_FALSE(a.smc_options.input_filter.enabled());
  EXPECT_EQ(a.mpc.Q, b.mpc.Q);
  EXPECT_EQ(a.mpc.R, b.mpc.R);
  // And digital() itself has no filter and no explicit bound.
  EXPECT_FALSE(b.measurement_filter.enabled());
  EXPECT_TRUE(b.smc_options.band_slope_max_1_s.isZero());
}

TEST(NoiseDesign, ChecksNameTheField) {
  SensorNoise<double> n = SensorNoise<double>::typical();
  n.velocity_m_s = -0.1;
  try {
    (void)ControllerConfig<double>::digital(n);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("noise.velocity_m_s"), std::string::npos) << e.what();
  }
  NoiseDesignOptions o;
  o.step_share = 0.0;
  o.phase_margin_deg = 95.0;
  const auto issues = o.check();
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].field, "noise_design.step_share");
  EXPECT_EQ(issues[1].field, "noise_design.phase_margin_deg");
  SmcOptions<double> so = SmcOptions<double>::sampled(1e-3);
  so.band_slope_max_1_s(2) = -1.0;
  so.input_filter.angle_cutoff_hz = -2.0;
  const auto si2 = so.check();
  ASSERT_EQ(si2.size(), 2u);
  EXPECT_EQ(si2[0].field, "smc_options.band_slope_max_1_s[2]");
  EXPECT_EQ(si2[1].field, "smc_options.input_filter.angle_cutoff_hz");
}

// Schur-Cohn on the filtered loop's polynomial: without filters it agrees with Jury's test of
// the existing sampled-data check (ERRATA E9) on random loops, and its root radius with the
// existing closed forms.
TEST(FilteredLoop, SchurCohnAgreesWithJuryWithoutFilter) {
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> lam(0.5, 50.0), sg(1.0, 4000.0);
  int unstable = 0;
  for (int k = 0; k < 3000; ++k) {
    const int delay = k % 2;
    const double T = 1e-3, l = lam(gen), s = sg(gen);
    const bool jury = detail::sampled_loop_stable(delay, T, l, s);
    const bool sc = detail::filtered_loop_stable(delay, T, l * s, l + s, 1.0, 1.0);
    EXPECT_EQ(jury, sc) << delay << " " << l << " " << s;
    if (!jury) ++unstable;
    const double r0 = detail::sampled_spectral_radius(delay, T, l, s);
    const double r1 = detail::poly_root_radius_general(
        detail::filtered_loop_poly(delay, T, l * s, l + s, 1.0, 1.0));
    EXPECT_NEAR(r1, r0, 1e-6 * std::max(1.0, r0));
  }
  EXPECT_GT(unstable, 300);  // both verdicts occur
}

// The filtered loop's verdict against a simulation of the same linear loop: a double integrator
// under ZOH, filtered e and e_dot, the PD law, 20 000 ticks.
TEST(FilteredLoop, VerdictMatchesTheLinearLoopSimulated) {
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> lam(1.0, 20.0), sg(5.0, 4000.0), fc(2.0, 1000.0);
  int both[2] = {0, 0};
  for (int k = 0; k < 400; ++k) {
    const double T = 1e-3, l = lam(gen), s = sg(gen);
    const double ae = detail::filter_gain(fc(gen), T), ad = detail::filter_gain(fc(gen), T);
    const double kp = l * s, kd = l + s;
    const bool stable = detail::filtered_loop_stable(0, T, kp, kd, ae, ad);
    const double radius =
        detail::poly_root_radius_general(detail::filtered_loop_poly(0, T, kp, kd, ae, ad));
    if (std::abs(radius - 1.0) < 2e-3) continue;  // too close to call in 20 000 ticks
    double e = 1.0, ed = 0.0, ye = 1.0, yd = 0.0, peak = 0.0;
    for (int n = 0; n < 20000; ++n) {
      ye += ae * (e - ye);
      yd += ad * (ed - yd);
      const double u = -kp * ye - kd * yd;
      e += T * ed + T * T / 2 * u;
      ed += T * u;
      if (!std::isfinite(e) || std::abs(e) > 1e100) {  // diverged (before overflowing to NaN)
        peak = std::numeric_limits<double>::infinity();
        break;
      }
      if (n > 15000) peak = std::max(peak, std::abs(e));
    }
    ++both[stable ? 1 : 0];
    if (stable) {
      EXPECT_LT(peak, 1.0) << l << " " << s << " " << ae << " " << ad << " r " << radius;
    } else {
      EXPECT_GT(peak, 1.0) << l << " " << s << " " << ae << " " << ad << " r " << radius;
    }
  }
  EXPECT_GT(both[0], 20);
  EXPECT_GT(both[1], 20);
}

}  // namespace
