/// @file
/// The configuration of the integrated SMC-MPC controller (controller.hpp): ControllerConfig
/// with its presets paper(), digital(), digital(const SensorNoise&), agile() and flight(), each
/// a named ControllerDesign (design.hpp) built by ControllerConfig::design(), and
/// ReferenceRates. Below the designs that fill it in (noise_design.hpp: apply_noise_design(),
/// envelope.hpp: apply_agile_design()), which include this file; controller.hpp includes this
/// file and both designs. digital(const SensorNoise&) and agile() are defined by those designs:
/// include controller.hpp (or smcmpc.hpp) to call them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

#include "smcmpc/airframe.hpp"
#include "smcmpc/attitude_reference.hpp"
#include "smcmpc/config_error.hpp"
#include "smcmpc/design.hpp"
#include "smcmpc/detail/checks.hpp"
#include "smcmpc/disturbance_observer.hpp"
#include "smcmpc/envelope_settings.hpp"
#include "smcmpc/measurement_filter.hpp"
#include "smcmpc/mixer.hpp"
#include "smcmpc/mpc_model.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/sensor_noise.hpp"
#include "smcmpc/smc_options.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// When the controller says it has lost the vehicle (Status::kLossOfControl, step() only): the
/// vehicle has left what the controller can hold. Either criterion, held for its time, sets it;
/// it clears when the criterion does.
template <typename Scalar>
struct LossOfControlSettings {
  bool enabled = true;  ///< false: never reported
  /// Roll or pitch tracking error |phi - phi_r|, |theta - theta_r| beyond this [rad] ...
  Scalar attitude_error_rad = Scalar(0.5);
  /// ... for this long without a break [s]: the inner loop is not holding the attitude (e.g.
  /// the mixer spent the rotors on yaw, or the vehicle tumbles).
  Scalar attitude_hold_s = Scalar(0.2);
  /// Horizontal position error |(x, y) - (x_r, y_r)| beyond this [m] while the MPC's move sits
  /// on its bound (box or envelope) ...
  Scalar position_error_m = Scalar(1);
  /// ... for this long without a break [s]: the outer loop is at its limit and losing ground
  /// (e.g. a wind stronger than the tilt it may command).
  Scalar position_hold_s = Scalar(2);

  /// Every invalid field, named `<prefix>.<field>`. Empty when valid.
  ConfigIssues check(const std::string& prefix = "loss_of_control") const {
    ConfigIssues out;
    detail::check_positive(out, prefix + ".attitude_error_rad", attitude_error_rad);
    detail::check_nonnegative(out, prefix + ".attitude_hold_s", attitude_hold_s);
    detail::check_positive(out, prefix + ".position_error_m", position_error_m);
    detail::check_nonnegative(out, prefix + ".position_hold_s", position_hold_s);
    return out;
  }
};

template <typename Scalar>
struct ControllerConfig;
/// The noise-aware design of ControllerConfig::digital(const SensorNoise&) (noise_design.hpp).
template <typename Scalar>
void apply_noise_design(ControllerConfig<Scalar>& c, const SensorNoise<Scalar>& noise);
/// The envelope-aware design of ControllerConfig::agile() (envelope.hpp).
template <typename Scalar>
void apply_agile_design(ControllerConfig<Scalar>& c);
/// ... allowing for rotors of this time constant [s] (envelope.hpp, (E6')).
template <typename Scalar>
void apply_agile_design(ControllerConfig<Scalar>& c, const Scalar& rotor_time_constant_s);

/// Everything the controller needs. Start from paper() or digital() and change fields.
template <typename Scalar>
struct ControllerConfig {
  /// The airframe (QuadParams::paper(), the paper's quadcopter, by default).
  QuadParams<Scalar> quad = QuadParams<Scalar>::paper();
  /// The sliding-mode gains (SmcGains::paper() by default).
  SmcGains<Scalar> smc = SmcGains<Scalar>::paper();
  /// How the SMC law is evaluated: sign function, sample period, guards.
  SmcOptions<Scalar> smc_options = SmcOptions<Scalar>::paper();
  /// The MPC's Table 2 settings (MpcSettings::paper() by default).
  MpcSettings<Scalar> mpc = MpcSettings<Scalar>::paper();
  MpcOptions<Scalar> mpc_options{};  ///< thrust model (fixed m g by default, ERRATA E7), QP, DARE
  AttitudeMode attitude_mode = AttitudeMode::kExact;  ///< Eqs. (63)-(64) or ERRATA E10
  /// The airframe's rotor layout for the mixer: the paper's + frame (Eq. (17)) or an X frame
  /// built from `quad` (mixer.hpp and docs/plant.md give the numbering and spin directions of
  /// both), or kAirframe: the geometry, coefficients and limits of `airframe`.
  RotorLayout rotor_layout = RotorLayout::kPlus;
  /// The vehicle's own description (airframe.hpp), used by the mixer when rotor_layout is
  /// kAirframe (set by the presets that take an Airframe, with quad = airframe.model()).
  Airframe<Scalar> airframe = Airframe<Scalar>::paper();
  /// What the mixer does with a wrench the rotors cannot give: the paper's per-rotor clipping
  /// (Eq. (37), ERRATA E8) or the priority desaturation of docs/envelope.md.
  MixerMode mixer_mode = MixerMode::kClip;
  /// Envelope-aware bounds on the MPC's move in place of the box of Eq. (62) (envelope.hpp,
  /// docs/envelope.md); off by default.
  EnvelopeSettings<Scalar> envelope{};
  /// Where the roll and pitch reference rates come from (zero, as in the paper).
  ReferenceRates reference_rates = ReferenceRates::kZero;
  Scalar inner_rate_hz = Scalar(1000);  ///< SMC + mixer rate [Hz] (step() call rate)
  Scalar outer_rate_hz = Scalar(100);   ///< MPC rate [Hz]; inner / outer must be an integer
  /// The MPC's model step mpc.dt_s must equal the outer period 1 / outer_rate_hz unless this is
  /// set (a model step that differs from the hold time is a modelling choice, not a default).
  bool allow_mpc_dt_mismatch = false;
  /// Low-pass filter of the measured state before the MPC and SMC (step() only; off by default).
  MeasurementFilterOptions<Scalar> measurement_filter{};
  /// When step() reports Status::kLossOfControl.
  LossOfControlSettings<Scalar> loss_of_control{};
  /// The offset-free outer loop (disturbance_observer.hpp, docs/offset-free.md): the MPC
  /// cancels an estimated constant horizontal acceleration disturbance. Off by default (and in
  /// every preset): the paper's MPC.
  OffsetFreeSettings<Scalar> offset_free{};
  /// The path's own acceleration as the MPC's input reference (step() on a Trajectory only):
  /// Eq. (55)'s input term on the move beyond what the path needs (Mpc::set_input_reference).
  bool acceleration_feedforward = false;
  /// How far ahead of each horizon node the path's acceleration is read [s] (step() on a
  /// Trajectory with acceleration_feedforward): the inner loop's lag behind the reference
  /// angles, led (docs/mpc.md, "The input reference"). 0: at the node, as Eq. (55).
  Scalar feedforward_lead_s = Scalar(0);

  /// The configuration a design describes (design.hpp), every setting derived from its
  /// choices in one order: the law's base (paper or digital), the vehicle, the rates, the
  /// noise design (sized at the digital law's surface slopes), the envelope design of agile()
  /// (which sets the roll and pitch slopes of (E6) and the weights of (E8)), the outer loop's
  /// speed-up, the offset-free estimate and the input reference. Throws ConfigError naming
  /// `design.<field>` for an invalid choice.
  static ControllerConfig design(const ControllerDesign<Scalar>& d) { return design_with<>(d); }

  /// design() compiled with only the designs a build asks for: kNoise false leaves out the
  /// noise design (noise_design.hpp, about 20 KB of Cortex-M7 flash), kEnvelope false the
  /// envelope design. The presets that need neither use it, so a build that never designs for
  /// noise does not link it. A design asking for what was left out is refused by name
  /// (`design.noise`, `design.envelope`).
  template <bool kNoise = true, bool kEnvelope = true>
  static ControllerConfig design_with(const ControllerDesign<Scalar>& d) {
    ConfigIssues issues = d.check();
    if (!kNoise && !d.noise.is_zero()) {
      issues.push_back({"design.noise", value_of(d.noise.position_m),
                        "this build left the noise design out (design_with<false, ...>)"});
    }
    if (!kEnvelope && d.envelope) {
      issues.push_back({"design.envelope", 1.0,
                        "this build left the envelope design out (design_with<..., false>)"});
    }
    throw_if_invalid(std::move(issues));
    ControllerConfig c;
    if (d.law == SmcLaw::kPaper) {
      c.smc_options = SmcOptions<Scalar>::paper();
      c.attitude_mode = AttitudeMode::kPaperSignRule;
    } else {
      c.smc_options = SmcOptions<Scalar>::sampled(Scalar(1) / c.inner_rate_hz);
      c.attitude_mode = AttitudeMode::kExact;
      c.mixer_mode = MixerMode::kDesaturate;
    }
    if (d.airframe) {
      c.set_airframe(*d.airframe);
    } else {
      c.quad = d.quad;
      c.rotor_layout = d.rotor_layout;
    }
    if (value_of(d.inner_rate_hz) != value_of(c.inner_rate_hz)) c.set_inner_rate(d.inner_rate_hz);
    if (value_of(d.outer_rate_hz) != value_of(c.outer_rate_hz)) {
      c.outer_rate_hz = d.outer_rate_hz;
      c.mpc.dt_s = Scalar(1) / d.outer_rate_hz;  // the MPC's model step is its sample time
    }
    if constexpr (kNoise) {
      if (!d.noise.is_zero()) apply_noise_design(c, d.noise);
    }
    if constexpr (kEnvelope) {
      if (d.envelope) {
        apply_agile_design(c, d.rotor_time_constant_s ? *d.rotor_time_constant_s
                              : d.airframe            ? Scalar(d.airframe->rotor_time_constant_s)
                                                      : Scalar(0));
      }
    }
    if (value_of(d.outer_speedup) != 1.0) {
      // (E8): q_v = 2 q_p / omega^2, r = q_p g^2 / omega^4; omega -> k omega.
      const Scalar k2 = d.outer_speedup * d.outer_speedup;
      c.mpc.Q(1, 1) /= k2;
      c.mpc.Q(3, 3) /= k2;
      c.mpc.R /= k2 * k2;
    }
    c.offset_free.enabled = d.offset_free;
    c.acceleration_feedforward = d.acceleration_feedforward;
    c.reference_rates = d.reference_rates;
    if (d.feedforward_lead_s) {
      c.feedforward_lead_s = *d.feedforward_lead_s;
    } else if (d.envelope && d.acceleration_feedforward) {
      const Scalar& lambda = value_of(c.smc.lambda_phi) < value_of(c.smc.lambda_theta)
                                 ? c.smc.lambda_phi
                                 : c.smc.lambda_theta;
      c.feedforward_lead_s = Scalar(ControllerDesign<Scalar>::kLeadPerSlope) / lambda;  // (F1)
    }
    return c;
  }

  /// The paper: continuous-style SMC (Eq. (35) with mu = 10, no sampled-data sizing), the
  /// psi ~ 0 sign rule of Eqs. (63)-(64), zero roll/pitch reference rates.
  static ControllerConfig paper() {
    return design_with<false, false>(ControllerDesign<Scalar>::paper());
  }

  /// A digital controller at inner_rate_hz: the SMC's stable sampled-data setting at
  /// T = 1 / inner_rate_hz (ERRATA E9), the exact attitude inversion (ERRATA E10), and the
  /// desaturating mixer (docs/envelope.md): when the rotors cannot give the whole wrench it
  /// gives up yaw first and never roll/pitch for yaw (the paper's per-rotor clipping of
  /// Eq. (37), which paper() keeps, can spend an X frame's rotors on a yaw step and lose it;
  /// docs/results.md shows what this costs and gains on the paper's cases).
  static ControllerConfig digital() {
    return design_with<false, false>(ControllerDesign<Scalar>::digital());
  }

  /// digital() for an airframe (airframe.hpp): the laws' model quad = airframe.model(), the
  /// mixer on the airframe's own geometry, coefficients and limits (RotorLayout::kAirframe).
  static ControllerConfig digital(const Airframe<Scalar>& airframe) {
    ControllerDesign<Scalar> d = ControllerDesign<Scalar>::digital();
    d.airframe = airframe;
    return design_with<false, false>(d);
  }

  /// digital(airframe) with the noise-aware design for that airframe (noise_design.hpp).
  static ControllerConfig digital(const Airframe<Scalar>& airframe,
                                  const SensorNoise<Scalar>& noise) {
    ControllerDesign<Scalar> d = ControllerDesign<Scalar>::digital(noise);
    d.airframe = airframe;
    return design_with<true, false>(d);
  }

  /// agile() for an airframe: every derived setting follows its thrust limit and its torque
  /// authority (envelope.hpp).
  static ControllerConfig agile(const Airframe<Scalar>& airframe) {
    ControllerDesign<Scalar> d = ControllerDesign<Scalar>::agile();
    d.airframe = airframe;
    return design_with<false, true>(d);
  }

  /// The preset to fly on a real vehicle (design.hpp, docs/presets.md): agile()'s envelope
  /// with a 1.5x faster outer loop, the path's acceleration as the input reference, the
  /// offset-free estimate, and the noise design for the sensor noise you state (none for
  /// zero noise).
  static ControllerConfig flight(const SensorNoise<Scalar>& noise) {
    return design(ControllerDesign<Scalar>::flight(noise));
  }
  /// flight() for ideal sensors (no noise design linked).
  static ControllerConfig flight() {
    return design_with<false, true>(ControllerDesign<Scalar>::flight());
  }
  /// flight() for an airframe.
  static ControllerConfig flight(const Airframe<Scalar>& airframe,
                                 const SensorNoise<Scalar>& noise) {
    ControllerDesign<Scalar> d = ControllerDesign<Scalar>::flight(noise);
    d.airframe = airframe;
    return design(d);
  }
  /// flight(airframe) for ideal sensors (no noise design linked).
  static ControllerConfig flight(const Airframe<Scalar>& airframe) {
    ControllerDesign<Scalar> d = ControllerDesign<Scalar>::flight();
    d.airframe = airframe;
    return design_with<false, true>(d);
  }

  /// Describes the vehicle by an Airframe: quad = airframe.model() (the laws' diagonal model),
  /// `airframe` for the mixer, rotor_layout = kAirframe. Derived settings (agile, noise) are not
  /// redone: call the preset that takes the airframe instead, or this first.
  void set_airframe(const Airframe<Scalar>& a) {
    airframe = a;
    quad = a.model();
    rotor_layout = RotorLayout::kAirframe;
  }

  /// The mixer this configuration describes (throws ConfigError naming the field if invalid).
  Mixer<Scalar> make_mixer() const {
    return rotor_layout == RotorLayout::kAirframe ? Mixer<Scalar>(airframe, mixer_mode)
                                                  : Mixer<Scalar>(quad, rotor_layout, mixer_mode);
  }

  /// digital() with its boundary layers and measurement filter sized for sensor noise of this
  /// size (noise_design.hpp; the rule is derived in docs/smc.md). digital() itself is unchanged.
  static ControllerConfig digital(const SensorNoise<Scalar>& noise) {
    return design_with<true, false>(ControllerDesign<Scalar>::digital(noise));
  }

  /// digital() with envelope-aware MPC bounds from the airframe, the scheduled thrust model,
  /// the desaturating mixer and MPC and attitude settings derived from c.quad (envelope.hpp,
  /// docs/envelope.md). Set quad first when starting from another airframe: agile_for(quad).
  static ControllerConfig agile() {
    return design_with<false, true>(ControllerDesign<Scalar>::agile());
  }
  /// agile() for another airframe: every derived setting follows `quad`.
  static ControllerConfig agile_for(const QuadParams<Scalar>& quad) {
    ControllerDesign<Scalar> d = ControllerDesign<Scalar>::agile();
    d.quad = quad;
    return design_with<false, true>(d);
  }

  /// Sets the inner (step()) rate [Hz]. A sampled SMC (smc_options.period_s > 0) follows: its
  /// period becomes 1 / inner_rate_hz, so the Smc built from this config sizes its band for the
  /// new period (ERRATA E9); a continuous law (period 0) stays continuous. The outer rate must
  /// still divide the new rate (Controller::check says so if not).
  void set_inner_rate(const Scalar& inner_hz) {
    inner_rate_hz = inner_hz;
    if (value_of(smc_options.period_s) > 0.0) smc_options.period_s = Scalar(1) / inner_hz;
  }

  /// Inner ticks per outer step, rounded (valid only when check() is empty).
  int rate_ratio() const {
    return static_cast<int>(std::lround(value_of(inner_rate_hz) / value_of(outer_rate_hz)));
  }

  /// Checks of this struct's own fields and their consistency (not the members' own checks; the
  /// Controller constructor runs all of them). Fields named `<prefix>.<field>`.
  ConfigIssues check_wiring(const std::string& prefix = "controller") const {
    ConfigIssues out;
    detail::check_positive(out, prefix + ".inner_rate_hz", inner_rate_hz);
    detail::check_nonnegative(out, prefix + ".feedforward_lead_s", feedforward_lead_s);
    if (value_of(feedforward_lead_s) > 1.0) {
      out.push_back(
          {prefix + ".feedforward_lead_s", value_of(feedforward_lead_s), "must be at most 1 s"});
    }
    detail::check_positive(out, prefix + ".outer_rate_hz", outer_rate_hz);
    if (attitude_mode != AttitudeMode::kExact && attitude_mode != AttitudeMode::kPaperSignRule) {
      out.push_back({prefix + ".attitude_mode", double(attitude_mode), "unknown AttitudeMode"});
    }
    if (rotor_layout != RotorLayout::kPlus && rotor_layout != RotorLayout::kX &&
        rotor_layout != RotorLayout::kAirframe) {
      out.push_back({prefix + ".rotor_layout", double(rotor_layout), "unknown RotorLayout"});
    }
    if (rotor_layout == RotorLayout::kAirframe) {
      const ConfigIssues a = airframe.check(prefix + ".airframe");
      out.insert(out.end(), a.begin(), a.end());
    }
    {
      const ConfigIssues l = loss_of_control.check(prefix + ".loss_of_control");
      out.insert(out.end(), l.begin(), l.end());
    }
    if (offset_free.enabled) {
      const ConfigIssues o = offset_free.check(prefix + ".offset_free");
      out.insert(out.end(), o.begin(), o.end());
    }
    if (mixer_mode != MixerMode::kClip && mixer_mode != MixerMode::kDesaturate) {
      out.push_back({prefix + ".mixer_mode", double(mixer_mode), "unknown MixerMode"});
    }
    {
      const ConfigIssues e = envelope.check(prefix + ".envelope");
      out.insert(out.end(), e.begin(), e.end());
    }
    if (reference_rates != ReferenceRates::kZero && reference_rates != ReferenceRates::kFromPlan &&
        reference_rates != ReferenceRates::kFromYaw) {
      out.push_back(
          {prefix + ".reference_rates", double(reference_rates), "unknown ReferenceRates"});
    }
    if (!out.empty()) return out;
    const double fi = value_of(inner_rate_hz), fo = value_of(outer_rate_hz);
    const double ratio = fi / fo;
    // Relative tolerance: a few ulps of Scalar (float configs), at least 1e-9.
    const double tol = std::max(1e-9, 64.0 * ScalarTraits<Scalar>::epsilon());
    const double r = std::round(ratio);
    if (!(r >= 1.0) || std::abs(ratio - r) > tol * r || r > 1e6) {
      out.push_back({prefix + ".outer_rate_hz", fo,
                     "must divide " + prefix + ".inner_rate_hz = " + detail::fmt(fi, 10) +
                         " into an integer number (>= 1) of inner ticks"});
    }
    const double T = value_of(smc_options.period_s);
    if (T > 0.0 && std::abs(T * fi - 1.0) > tol) {
      out.push_back({prefix + ".smc_options.period_s", T,
                     "must equal 1 / " + prefix + ".inner_rate_hz = " + detail::fmt(1.0 / fi, 10) +
                         " s (the SMC is sampled at the inner rate), or 0 for a continuous law"});
    }
    const double dt = value_of(mpc.dt_s);
    if (!allow_mpc_dt_mismatch && std::isfinite(dt) && std::abs(dt * fo - 1.0) > tol) {
      out.push_back({prefix + ".mpc.dt_s", dt,
                     "must equal 1 / " + prefix + ".outer_rate_hz = " + detail::fmt(1.0 / fo, 10) +
                         " s (or set " + prefix + ".allow_mpc_dt_mismatch)"});
    }
    return out;
  }
};

}  // namespace smcmpc
