// Tests for include/smcmpc/envelope.hpp: the envelope bounds (Eqs. (E1)-(E4) of
// docs/envelope.md) against a direct computation from the airframe, the paper's box as the
// special case, the box inside the disc of Eq. (40), the field checks, and the agile design
// (Eqs. (E5)-(E8)) derived from the airframe and accepted by the SMC's sampled-data check
// (ERRATA E9) and the MPC's DARE.
#include "smcmpc/envelope.hpp"

#include <cmath>
#include <random>
#include <string>

#include "smcmpc/controller.hpp"
#include "test_support.hpp"

// Every member compiles for every scalar.
template struct smcmpc::EnvelopeSettings<float>;
template struct smcmpc::EnvelopeSettings<double>;
template struct smcmpc::EnvelopeSettings<smcmpc::test::AD>;

namespace smcmpc {
namespace {

template <typename S>
class EnvelopeTest : public ::testing::Test {};
TYPED_TEST_SUITE(EnvelopeTest, test::Scalars);

template <typename S>
double tol(double dbl, double flt) {
  return ScalarTraits<S>::epsilon() > 1e-10 ? flt : dbl;
}

// Level flight at hover: F_av = 0.8 * 2 m g, cos(tilt) >= 1 / 1.6, so s = sqrt(1 - 1/1.6^2)
// = 0.78, above sin(0.7) = 0.644: the tilt cap binds. Demand along x: a_x^2 = (1 - w_min) s^2.
TYPED_TEST(EnvelopeTest, HoverDemandAlongXMatchesTheFormulas) {
  using S = TypeParam;
  const QuadParams<S> q = QuadParams<S>::paper();
  EnvelopeSettings<S> e;
  e.enabled = true;
  const EnvelopeBounds<S> b = envelope_bounds(e, q, q.g_m_s2, Vec2<S>(S(1), S(0)));
  const double s = std::sin(0.7);
  EXPECT_NEAR(value_of(b.radius), s, (tol<S>(1e-12, 1e-6)));
  EXPECT_NEAR(value_of(b.tilt_bound_rad), 0.7, (tol<S>(1e-12, 1e-6)));
  EXPECT_NEAR(value_of(b.thrust_available_N), 0.8 * 2 * 0.74 * 9.81, (tol<S>(1e-10, 1e-4)));
  EXPECT_NEAR(value_of(b.half_width(0)), s * std::sqrt(0.9), (tol<S>(1e-12, 1e-6)));
  EXPECT_NEAR(value_of(b.half_width(1)), s * std::sqrt(0.1), (tol<S>(1e-12, 1e-6)));
  EXPECT_FALSE(b.vertical_limited);
}

// With a vertical demand the thrust budget binds before the tilt cap: cos(tilt) = m a_z / F_av.
TEST(Envelope, VerticalDemandShrinksTheDisc) {
  const QuadParams<double> q = QuadParams<double>::paper();
  EnvelopeSettings<double> e;
  const double F_av = 0.8 * 4 * q.b_Ns2 * q.omega_sq_max();
  for (const double a_z : {12.0, 14.0, 15.5}) {
    const EnvelopeBounds<double> b = envelope_bounds(e, q, a_z, Vec2<double>(0.0, 0.0));
    const double c = q.mass_kg * a_z / F_av;
    ASSERT_LT(c, 1.0);
    EXPECT_NEAR(b.radius, std::min(std::sqrt(1 - c * c), std::sin(e.max_tilt_rad)), 1e-12);
    // no demand direction: the square inscribed in the disc
    EXPECT_NEAR(b.half_width(0), b.radius / std::sqrt(2.0), 1e-12);
    EXPECT_NEAR(b.half_width(1), b.half_width(0), 1e-15);
  }
  // More than the rotors can give even level: the box is at its floor and says so.
  const EnvelopeBounds<double> b = envelope_bounds(e, q, 20.0, Vec2<double>(1.0, 1.0));
  EXPECT_TRUE(b.vertical_limited);
  EXPECT_EQ(b.radius, 0.0);
  EXPECT_EQ(b.half_width(0), e.min_half_width);
  EXPECT_EQ(b.half_width(1), e.min_half_width);
  // A falling command (a_z < 0) or NaN needs no thrust: the tilt cap binds.
  for (const double a_z : {-5.0, std::nan("")}) {
    EXPECT_NEAR(envelope_bounds(e, q, a_z, Vec2<double>(0.0, 1.0)).radius, std::sin(e.max_tilt_rad),
                1e-15);
  }
}

// The paper's box is the special case: a disc of radius 0.2 sqrt(2) and equal shares gives
// |u_x|, |u_y| <= 0.2 (Eq. (62)).
TEST(Envelope, ThePapersBoxIsTheEqualShareCase) {
  const QuadParams<double> q = QuadParams<double>::paper();
  EnvelopeSettings<double> e;
  e.max_tilt_rad = std::asin(0.2 * std::sqrt(2.0));
  e.min_axis_share = 0.5;
  const EnvelopeBounds<double> b = envelope_bounds(e, q, q.g_m_s2, Vec2<double>(3.0, -1.0));
  EXPECT_NEAR(b.half_width(0), 0.2, 1e-12);
  EXPECT_NEAR(b.half_width(1), 0.2, 1e-12);
}

// Random airframe loads and demand directions: the box always lies inside the disc of radius s
// (plus the floors) and so inside the unit disc of Eq. (40); the larger side follows the demand.
TEST(Envelope, BoxStaysInsideTheDiscForRandomDemands) {
  const QuadParams<double> q = QuadParams<double>::paper();
  EnvelopeSettings<double> e;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), az(-5.0, 25.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const Vec2<double> d = test::draw_vector<2>(u, rng);
    const EnvelopeBounds<double> b = envelope_bounds(e, q, az(rng), d);
    const double floor2 = 2 * e.min_half_width * e.min_half_width;
    EXPECT_LE(b.half_width.squaredNorm(), b.radius * b.radius + floor2 + 1e-12);
    EXPECT_LT(b.half_width.squaredNorm(), 1.0);
    EXPECT_GE(b.half_width.minCoeff(), e.min_half_width);
    if (b.radius > 0.1 && std::abs(std::abs(d(0)) - std::abs(d(1))) > 0.05) {
      EXPECT_EQ(b.half_width(0) > b.half_width(1), std::abs(d(0)) > std::abs(d(1)));
    }
  }
}

TEST(Envelope, CheckNamesEveryBadField) {
  EnvelopeSettings<double> e;
  EXPECT_TRUE(e.check().empty());
  e.thrust_reserve = 1.0;
  e.max_tilt_rad = 2.0;
  e.min_axis_share = 0.7;
  const ConfigIssues issues = e.check("controller.envelope");
  std::string all;
  for (const auto& i : issues) all += i.field + " ";
  for (const char* f : {"controller.envelope.thrust_reserve", "controller.envelope.max_tilt_rad",
                        "controller.envelope.min_axis_share"}) {
    EXPECT_NE(all.find(f), std::string::npos) << all;
  }
  EnvelopeSettings<double> f;
  f.min_half_width = 0.5;  // sin(0.7) / 2 = 0.32
  ASSERT_EQ(f.check().size(), 1u);
  EXPECT_EQ(f.check()[0].field, "envelope.min_half_width");
  // The controller's wiring check includes them.
  ControllerConfig<double> c = ControllerConfig<double>::agile();
  c.envelope.thrust_reserve = -0.1;
  c.mixer_mode = static_cast<MixerMode>(5);
  std::string w;
  for (const auto& i : c.check_wiring()) w += i.field + " ";
  EXPECT_NE(w.find("controller.envelope.thrust_reserve"), std::string::npos) << w;
  EXPECT_NE(w.find("controller.mixer_mode"), std::string::npos) << w;
}

// (E5)-(E8) for the paper's airframe, computed here by hand.
TEST(AgileDesign, FollowsTheAirframe) {
  const QuadParams<double> q = QuadParams<double>::paper();
  const AgileDesign<double> d = AgileDesign<double>::from(q);
  const double f_max = q.b_Ns2 * q.omega_sq_max();  // m g / 2
  const double lambda = 0.9 * std::sqrt(q.l_m * f_max / (0.004 * 0.7));
  EXPECT_NEAR(d.lambda_att, lambda, 1e-12);
  EXPECT_NEAR(d.lambda_att, 14.85, 0.01);
  const double rho = 0.008 * lambda * lambda * 0.35 / (q.l_m * 4 * f_max);
  EXPECT_NEAR(d.thrust_reserve, rho, 1e-12);
  EXPECT_NEAR(d.max_tilt_rad, 0.7, 1e-15);  // acos(1 / (2 (1 - rho))) = 0.90 > 0.7
  const double w = lambda / 4;
  EXPECT_NEAR(d.q_velocity, 200 / (w * w), 1e-9);
  EXPECT_NEAR(d.r_input, 100 * q.g_m_s2 * q.g_m_s2 / (w * w * w * w), 1e-9);
  // A stiffer airframe (twice the inertia) gets a slower attitude loop, by sqrt(2).
  QuadParams<double> stiff = q;
  stiff.Ixx_kgm2 *= 2;
  stiff.Iyy_kgm2 *= 2;
  EXPECT_NEAR(AgileDesign<double>::from(stiff).lambda_att, lambda / std::sqrt(2.0), 1e-9);
}

// (E6'): rotors of time constant tau_r cap the slope at 0.2 / tau_r, and the reserve (E7) and
// the outer loop (E8) follow the capped slope; a cap above (E6)'s slope changes nothing.
TEST(AgileDesign, RotorLagCapsTheSlope) {
  const QuadParams<double> q = QuadParams<double>::paper();
  const AgileDesign<double> ideal = AgileDesign<double>::from(q);
  const AgileDesign<double> slow = AgileDesign<double>::from(q, q.l_m, q.l_m, 0.03);
  EXPECT_NEAR(slow.lambda_att, 0.2 / 0.03, 1e-12);
  const double f_max = q.b_Ns2 * q.omega_sq_max();
  const double rho = 0.008 * slow.lambda_att * slow.lambda_att * 0.35 / (q.l_m * 4 * f_max);
  EXPECT_NEAR(slow.thrust_reserve, std::max(rho, 0.05), 1e-12);
  const double w = slow.lambda_att / 4;
  EXPECT_NEAR(slow.r_input, 100 * q.g_m_s2 * q.g_m_s2 / (w * w * w * w), 1e-6);
  const AgileDesign<double> fast_rotors = AgileDesign<double>::from(q, q.l_m, q.l_m, 0.01);
  EXPECT_EQ(fast_rotors.lambda_att, ideal.lambda_att);  // 20 > 14.85
  // The one-argument design takes an airframe's own time constant.
  Airframe<double> af = Airframe<double>::paper();
  af.rotor_time_constant_s = 0.03;
  EXPECT_NEAR(ControllerConfig<double>::agile(af).smc.lambda_phi, 0.2 / 0.03, 1e-12);
  ControllerConfig<double> c = ControllerConfig<double>::digital(af);
  apply_agile_design(c);
  EXPECT_NEAR(c.smc.lambda_theta, 0.2 / 0.03, 1e-12);
  EXPECT_EQ(ControllerConfig<double>::agile().smc.lambda_phi, ideal.lambda_att);
  // (E6''): every axis' band slope at most 1.2 / tau_r, over digital()'s (no bound, 0) and
  // over the noise design's (above it for typical noise: 54-73 1/s), a lower one kept.
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(ControllerConfig<double>::agile(af).smc_options.band_slope_max_1_s(i), 40.0, 1e-9);
  }
  ControllerConfig<double> n = ControllerConfig<double>::digital(SensorNoise<double>::typical());
  ASSERT_GT(n.smc_options.band_slope_max_1_s(3), 40.0);
  apply_agile_design(n, 0.03);
  EXPECT_NEAR(n.smc_options.band_slope_max_1_s(3), 40.0, 1e-9);
  ControllerConfig<double> m = ControllerConfig<double>::digital(SensorNoise<double>::typical());
  apply_agile_design(m, 0.1);  // cap 12 1/s
  EXPECT_NEAR(m.smc_options.band_slope_max_1_s(0), 12.0, 1e-9);
  EXPECT_EQ(ControllerConfig<double>::agile().smc_options.band_slope_max_1_s(3), 0.0);
}

// agile() sets what it says, and digital() is untouched by it.
TEST(AgileDesign, PresetSetsTheDesignAndLeavesDigitalAlone) {
  const ControllerConfig<double> a = ControllerConfig<double>::agile();
  const ControllerConfig<double> d = ControllerConfig<double>::digital();
  const AgileDesign<double> k = AgileDesign<double>::from(a.quad);
  EXPECT_EQ(a.mixer_mode, MixerMode::kDesaturate);
  EXPECT_TRUE(a.envelope.enabled);
  EXPECT_EQ(a.mpc_options.thrust_model, ThrustModel::kScheduled);
  EXPECT_EQ(a.envelope.thrust_reserve, k.thrust_reserve);
  EXPECT_EQ(a.smc.lambda_phi, k.lambda_att);
  EXPECT_EQ(a.smc.lambda_theta, k.lambda_att);
  EXPECT_EQ(a.smc.lambda_psi, d.smc.lambda_psi);
  EXPECT_EQ(a.smc.lambda_z, d.smc.lambda_z);
  EXPECT_EQ(a.mpc.R(0, 0), k.r_input);
  EXPECT_EQ(a.mpc.Q(1, 1), k.q_velocity);
  EXPECT_EQ(d.mixer_mode, MixerMode::kDesaturate);  // digital() desaturates too (issue 23)
  EXPECT_EQ(ControllerConfig<double>::paper().mixer_mode, MixerMode::kClip);
  EXPECT_FALSE(d.envelope.enabled);
  EXPECT_EQ(d.mpc_options.thrust_model, ThrustModel::kFixed);
  EXPECT_EQ(d.smc.lambda_phi, 5.0);
  // agile_for(quad) follows another airframe.
  QuadParams<double> q = QuadParams<double>::paper();
  q.Ixx_kgm2 *= 4;
  q.Iyy_kgm2 *= 4;
  EXPECT_NEAR(ControllerConfig<double>::agile_for(q).smc.lambda_phi, k.lambda_att / 2, 1e-9);
}

// The SMC's own sampled-data check (ERRATA E9) and the MPC's DARE accept the design.
TEST(AgileDesign, SmcSampledCheckAndMpcAcceptIt) {
  const ControllerConfig<double> a = ControllerConfig<double>::agile();
  const ConfigIssues smc = Smc<double>::check(a.quad, a.smc, a.smc_options, "controller.");
  EXPECT_TRUE(smc.empty()) << (smc.empty() ? "" : smc[0].message());
  const ConfigIssues mpc = MpcModel<double, 10>::check(a.quad, a.mpc, a.mpc_options, "controller.");
  EXPECT_TRUE(mpc.empty()) << (mpc.empty() ? "" : mpc[0].message());
  EXPECT_TRUE(a.check_wiring().empty());
  EXPECT_TRUE(a.mpc_options.check().empty());
  EXPECT_TRUE(a.mpc.check().empty());
}

}  // namespace
}  // namespace smcmpc
