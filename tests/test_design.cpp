// The design entry (design.hpp, ControllerConfig::design): every named preset is one set of
// choices, and the entry builds exactly what the presets were built from before it existed.
// The independent method is the hand composition each preset used (a base, then the designs
// applied in turn), rebuilt here; two controllers, one from each, fed the same states must
// command the same rotor speeds to the last bit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "smcmpc/controller.hpp"

namespace smcmpc {
namespace {

using Cfg = ControllerConfig<double>;
using Design = ControllerDesign<double>;

/// The digital law's base, as digital() was written before the design entry.
Cfg hand_digital() {
  Cfg c;
  c.smc_options = SmcOptions<double>::sampled(1.0 / c.inner_rate_hz);
  c.attitude_mode = AttitudeMode::kExact;
  c.mixer_mode = MixerMode::kDesaturate;
  return c;
}

Airframe<double> x_frame() {
  return Airframe<double>::from(QuadParams<double>::paper(), RotorLayout::kX);
}

/// Steps both controllers through 600 ticks of the same made-up states (a vehicle swinging
/// about a point off the reference) and expects the same commands bit for bit.
void expect_same_commands(const Cfg& a, const Cfg& b, const std::string& what) {
  Controller<double> ca(a), cb(b);
  const HelixTrajectory<double> helix;
  ControllerOutput<double> oa, ob;
  for (int k = 0; k < 600; ++k) {
    const double t = 1e-3 * k;
    State<double> x = State<double>::Zero();
    x(0) = -1.0 + 0.3 * std::sin(2.0 * t);
    x(1) = 0.5 * std::cos(1.5 * t);
    x(2) = 0.2 * t;
    x(3) = 0.6 * std::cos(2.0 * t);
    x(4) = -0.75 * std::sin(1.5 * t);
    x(5) = 0.2;
    x(6) = 0.05 * std::sin(7.0 * t);
    x(7) = -0.04 * std::cos(5.0 * t);
    x(8) = 0.5 + 0.1 * t;
    x(9) = 0.35 * std::cos(7.0 * t);
    x(10) = 0.2 * std::sin(5.0 * t);
    x(11) = 0.1;
    const Status sa = ca.step(t, x, helix, oa);
    const Status sb = cb.step(t, x, helix, ob);
    ASSERT_EQ(sa, sb) << what << " tick " << k;
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(oa.omega_rad_s(i), ob.omega_rad_s(i)) << what << " tick " << k << " rotor " << i;
    }
  }
}

TEST(Design, NamedPresetsAreTheHandCompositions) {
  {
    Cfg c;  // paper(): the defaults with the paper's sign rule
    c.smc_options = SmcOptions<double>::paper();
    c.attitude_mode = AttitudeMode::kPaperSignRule;
    expect_same_commands(Cfg::paper(), c, "paper");
    EXPECT_EQ(Cfg::paper().mixer_mode, MixerMode::kClip);
  }
  expect_same_commands(Cfg::digital(), hand_digital(), "digital");
  {
    Cfg c = hand_digital();
    apply_noise_design(c, SensorNoise<double>::typical());
    expect_same_commands(Cfg::digital(SensorNoise<double>::typical()), c, "digital(noise)");
  }
  {
    Cfg c = hand_digital();
    apply_agile_design(c);
    expect_same_commands(Cfg::agile(), c, "agile");
  }
  {
    Cfg c = hand_digital();
    c.set_airframe(x_frame());
    apply_agile_design(c);
    expect_same_commands(Cfg::agile(x_frame()), c, "agile(airframe)");
  }
  {
    Cfg c = hand_digital();
    c.set_airframe(x_frame());
    apply_noise_design(c, SensorNoise<double>::typical());
    expect_same_commands(Cfg::digital(x_frame(), SensorNoise<double>::typical()), c,
                         "digital(airframe, noise)");
  }
  {
    QuadParams<double> q = QuadParams<double>::paper();
    q.mass_kg = 1.1;
    Cfg c = hand_digital();
    c.quad = q;
    apply_agile_design(c);
    expect_same_commands(Cfg::agile_for(q), c, "agile_for(quad)");
  }
}

// flight(): agile() with the offset-free estimate and the input reference read 2.4 / lambda
// ahead ((F1)); with noise, the noise design first (at the digital law's slopes), then agile's.
TEST(Design, FlightIsAgileOffsetFreeWithTheLedInputReference) {
  const Cfg agile = Cfg::agile();
  const Cfg flight = Cfg::flight();
  EXPECT_TRUE(flight.envelope.enabled);
  EXPECT_TRUE(flight.offset_free.enabled);
  EXPECT_TRUE(flight.acceleration_feedforward);
  EXPECT_EQ(flight.mixer_mode, MixerMode::kDesaturate);
  EXPECT_EQ(flight.mpc.Q, agile.mpc.Q);
  EXPECT_EQ(flight.mpc.R, agile.mpc.R);
  EXPECT_EQ(flight.smc.lambda_phi, agile.smc.lambda_phi);
  EXPECT_DOUBLE_EQ(flight.feedforward_lead_s, 2.4 / agile.smc.lambda_phi);
  EXPECT_EQ(agile.feedforward_lead_s, 0.0);

  const SensorNoise<double> n = SensorNoise<double>::typical();
  Cfg hand = hand_digital();
  apply_noise_design(hand, n);
  apply_agile_design(hand);
  hand.feedforward_lead_s = 2.4 / hand.smc.lambda_phi;
  hand.offset_free.enabled = true;
  hand.acceleration_feedforward = true;
  expect_same_commands(Cfg::flight(n), hand, "flight(noise)");
  EXPECT_GT(Cfg::flight(n).measurement_filter.velocity_cutoff_hz, 0.0);
  // Zero noise: no filter, the clean preset.
  EXPECT_EQ(Cfg::flight().measurement_filter.velocity_cutoff_hz, 0.0);
}

// The rates are the design's: the sampled band follows the inner rate, the MPC's model step the
// outer one (as set_inner_rate() and the scenario files' rates do).
TEST(Design, RatesFollowTheDesign) {
  Design d = Design::agile();
  d.inner_rate_hz = 500.0;
  d.outer_rate_hz = 50.0;
  const Cfg c = Cfg::design(d);
  EXPECT_EQ(c.inner_rate_hz, 500.0);
  EXPECT_EQ(c.outer_rate_hz, 50.0);
  EXPECT_DOUBLE_EQ(c.smc_options.period_s, 1.0 / 500.0);
  EXPECT_DOUBLE_EQ(c.mpc.dt_s, 1.0 / 50.0);
  Controller<double> ctrl(c);  // a valid configuration
  EXPECT_EQ(ctrl.config().rate_ratio(), 10);
  Design fast = Design::agile();
  fast.outer_speedup = 2.0;  // (E8) with omega -> 2 omega: q_v / 4, r / 16
  const Cfg f = Cfg::design(fast), a = Cfg::agile();
  EXPECT_DOUBLE_EQ(f.mpc.Q(1, 1), a.mpc.Q(1, 1) / 4.0);
  EXPECT_DOUBLE_EQ(f.mpc.R(1, 1), a.mpc.R(1, 1) / 16.0);
  EXPECT_EQ(f.mpc.Q(0, 0), a.mpc.Q(0, 0));
  Design p = Design::paper();
  p.inner_rate_hz = 500.0;
  EXPECT_EQ(Cfg::design(p).smc_options.period_s, 0.0);  // the paper's law stays continuous
}

// The rotors' time constant the envelope design allows for: stated, or the airframe's.
TEST(Design, RotorTimeConstantCapsTheEnvelopeDesign) {
  Design d = Design::flight();
  d.rotor_time_constant_s = 0.03;
  const Cfg slow = Cfg::design(d);
  EXPECT_NEAR(slow.smc.lambda_phi, 0.2 / 0.03, 1e-12);
  EXPECT_NEAR(slow.feedforward_lead_s, 2.4 * 0.03 / 0.2, 1e-12);  // (F1) follows the slope
  Airframe<double> af = x_frame();
  af.rotor_time_constant_s = 0.025;
  EXPECT_NEAR(Cfg::flight(af).smc.lambda_phi, 0.2 / 0.025, 1e-12);
  Design over = Design::flight();
  over.airframe = af;
  over.rotor_time_constant_s = 0.0;  // stated: ideal rotors, whatever the airframe says
  EXPECT_EQ(Cfg::design(over).smc.lambda_phi, Cfg::agile(x_frame()).smc.lambda_phi);
  Design neg = Design::flight();
  neg.rotor_time_constant_s = -0.01;
  EXPECT_THROW((void)Cfg::design(neg), ConfigError);
}

TEST(Design, InvalidChoicesAreRefusedByName) {
  const auto refused = [](const Design& d, const std::string& field) {
    try {
      (void)Cfg::design(d);
      ADD_FAILURE() << field << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  for (const double k : {0.0, -1.0, 11.0, std::numeric_limits<double>::quiet_NaN()}) {
    Design d = Design::flight();
    d.outer_speedup = k;
    refused(d, "design.outer_speedup");
  }
  Design d = Design::paper();
  d.noise = SensorNoise<double>::typical();
  refused(d, "design.noise");
  Design r = Design::digital();
  r.inner_rate_hz = 0.0;
  refused(r, "design.inner_rate_hz");
  Design o = Design::digital();
  o.outer_rate_hz = std::numeric_limits<double>::infinity();
  refused(o, "design.outer_rate_hz");
  // A build that left a design out refuses a design that asks for it.
  try {
    (void)Cfg::design_with<false, true>(Design::flight(SensorNoise<double>::typical()));
    ADD_FAILURE() << "noise accepted without the noise design";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("design.noise"), std::string::npos) << e.what();
  }
  try {
    (void)Cfg::design_with<true, false>(Design::agile());
    ADD_FAILURE() << "envelope accepted without the envelope design";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("design.envelope"), std::string::npos) << e.what();
  }
  expect_same_commands(Cfg::design_with<false, true>(Design::flight()),
                       Cfg::design(Design::flight()), "design_with<false, true>");
  Design bad_noise = Design::flight(SensorNoise<double>::typical());
  bad_noise.noise.velocity_m_s = -1.0;
  refused(bad_noise, "noise.velocity_m_s");
}

// flight() builds on the paper's + frame, a symmetric X and a micro quadcopter, and for float.
TEST(Design, FlightBuildsForEachAirframeAndScalar) {
  // A 30 g X frame of the Crazyflie class (thrust/weight about 2).
  const Airframe<double> micro = Airframe<double>::symmetric_x(0.030, 1.4e-5, 1.4e-5, 2.2e-5, 0.046,
                                                               2.9e-8, 7.2e-11, 1e-9, 2500.0);
  for (const Airframe<double>& a : {Airframe<double>::paper(), x_frame(), micro}) {
    Controller<double> c(Cfg::flight(a, SensorNoise<double>::typical()));
    EXPECT_TRUE(c.config().offset_free.enabled);
    EXPECT_EQ(c.config().rotor_layout, RotorLayout::kAirframe);
  }
  Controller<float> f(ControllerConfig<float>::flight(SensorNoise<float>::typical()));
  EXPECT_TRUE(f.config().envelope.enabled);
}

}  // namespace
}  // namespace smcmpc
