/// @file
/// The design entry (issue 25): the choices a controller is designed from. Every preset of
/// ControllerConfig (controller_config.hpp) is one set of these choices, built by
/// ControllerConfig::design():
///
///  - paper():                 the paper's law; nothing else.
///  - digital():               the digital law (ERRATA E9, E10, the desaturating mixer).
///  - digital(SensorNoise):    digital() and the noise design for the stated noise.
///  - agile():                 digital() and the envelope design.
///  - flight(), flight(noise): agile() with the noise design, the offset-free estimate, the
///                             input reference led 2.4 / lambda, and roll/pitch reference
///                             rates from the path's yaw.
///
/// flight() is the one to fly (docs/presets.md says why and what it was measured against).
/// This file holds the choices only; controller_config.hpp includes it.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

#include "smcmpc/airframe.hpp"
#include "smcmpc/config_error.hpp"
#include "smcmpc/detail/checks.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/sensor_noise.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// Where the roll and pitch reference rates come from.
enum class ReferenceRates : std::uint8_t {
  kZero = 0,      ///< zero rates and accelerations (the paper, end of Sec. III-B)
  kFromPlan = 1,  ///< rate from the MPC's plan: (angle(u(k+1)) - angle(u(k))) / dt, with the
                  ///< angle ramped at that rate between outer steps; accelerations zero
  /// rate from the path's yaw: (angle(u(k), psi + psi_r_dot dt) - angle(u(k), psi)) / dt, the
  /// turn a held tilt makes in the body frame as the vehicle yaws (Eqs. (63)-(64)), ramped
  /// between outer steps; accelerations zero
  kFromYaw = 2
};

/// Short stable name, for logs.
constexpr const char* to_string(ReferenceRates r) noexcept {
  return r == ReferenceRates::kZero       ? "zero"
         : r == ReferenceRates::kFromPlan ? "from_plan"
                                          : "from_yaw";
}

/// The inner loop's law.
enum class SmcLaw : std::uint8_t {
  /// The paper's: the continuous-style SMC (Eq. (35), mu = 10, no sampled-data sizing), the
  /// psi ~ 0 sign rule of Eqs. (63)-(64) and the per-rotor clipping of Eq. (37).
  kPaper = 0,
  /// The digital law at the inner rate: the sampled-data band of ERRATA E9, the exact attitude
  /// inversion (ERRATA E10) and the desaturating mixer (docs/envelope.md).
  kDigital = 1
};

/// What a controller is designed from. Start from one of the named sets below and change
/// fields; ControllerConfig<Scalar>::design(d) builds the configuration, deriving every setting
/// from these (nothing else is read).
template <typename Scalar>
struct ControllerDesign {
  SmcLaw law = SmcLaw::kDigital;  ///< the inner loop's law
  /// The vehicle: its full description (mixer on its own geometry and limits, the laws on its
  /// diagonal model, Airframe::model()) ...
  std::optional<Airframe<Scalar>> airframe{};
  /// ... or, without one, this model with the + (or, with rotor_layout, X) frame of Eq. (17).
  QuadParams<Scalar> quad = QuadParams<Scalar>::paper();
  RotorLayout rotor_layout = RotorLayout::kPlus;  ///< used without an airframe only
  /// The envelope-aware outer loop of agile() (envelope.hpp, docs/envelope.md (E1)-(E8)).
  bool envelope = false;
  /// The rotors' first-order time constant the envelope design allows for [s] ((E6'): the roll
  /// and pitch slope at most 0.2 / tau_r, the outer loop following). Unset: the airframe's
  /// Airframe::rotor_time_constant_s, or none (the paper's ideal rotors) without an airframe.
  /// State your rotors' slowest: a design for ideal rotors rings on slow ones (docs/presets.md).
  std::optional<Scalar> rotor_time_constant_s{};
  /// The sensor noise to design for (noise_design.hpp, docs/smc.md Sec. 8); zero: none.
  SensorNoise<Scalar> noise{};
  /// The offset-free outer loop (disturbance_observer.hpp, docs/offset-free.md).
  bool offset_free = false;
  /// The path's acceleration as the MPC's input reference (docs/mpc.md, "The input reference").
  bool acceleration_feedforward = false;
  /// How far ahead the input reference reads the path [s] (ControllerConfig::
  /// feedforward_lead_s). Unset: with the envelope design, kLeadPerSlope / lambda (the roll and
  /// pitch slope it set: the attitude loop's lag behind the reference angles, docs/presets.md
  /// (F1)); else 0.
  std::optional<Scalar> feedforward_lead_s{};
  /// Where the roll and pitch reference rates come from (controller_config.hpp; zero, as in
  /// the paper; flight(): from the path's yaw, so that a tilt held against a wind turns with it).
  ReferenceRates reference_rates = ReferenceRates::kZero;
  /// The outer loop's poles times this: the MPC weights of (E8) with omega -> k omega
  /// (q_v / k^2, r / k^4); for the paper's weights of Table 2 the same scaling. 1: unchanged.
  Scalar outer_speedup = Scalar(1);
  Scalar inner_rate_hz = Scalar(1000);  ///< SMC + mixer rate [Hz]
  Scalar outer_rate_hz = Scalar(100);   ///< MPC rate [Hz] (its model step follows)

  /// @name The named designs (ControllerConfig's presets)
  /// @{
  /// ControllerConfig::paper()'s: the paper's law.
  static ControllerDesign paper() {
    ControllerDesign d;
    d.law = SmcLaw::kPaper;
    return d;
  }
  /// ControllerConfig::digital()'s: the defaults.
  static ControllerDesign digital() { return ControllerDesign{}; }
  /// ControllerConfig::digital(SensorNoise)'s: the noise design for `n`.
  static ControllerDesign digital(const SensorNoise<Scalar>& n) {
    ControllerDesign d;
    d.noise = n;
    return d;
  }
  /// ControllerConfig::agile()'s: the envelope design.
  static ControllerDesign agile() {
    ControllerDesign d;
    d.envelope = true;
    return d;
  }
  /// The preset to fly (docs/presets.md): agile()'s envelope, the path's acceleration as the
  /// input reference read kLeadPerSlope / lambda ahead ((F1)), the offset-free estimate, and
  /// the noise design for `n` (none for zero noise).
  static ControllerDesign flight(const SensorNoise<Scalar>& n = SensorNoise<Scalar>{}) {
    ControllerDesign d;
    d.envelope = true;
    d.noise = n;
    d.offset_free = true;
    d.acceleration_feedforward = true;
    d.reference_rates = ReferenceRates::kFromYaw;
    return d;
  }
  /// @}

  /// (F1): the input reference's lead in units of 1 / lambda (docs/presets.md, "How flight()
  /// was chosen": the figure-eights' RMS is least near 2.4 / lambda on the paper's airframe).
  static constexpr double kLeadPerSlope = 2.4;

  /// Every invalid choice, named `<prefix>.<field>`. Empty when valid. The noise (named
  /// `noise.<field>`) is checked by its design, the airframe and the rest by the Controller.
  ConfigIssues check(const std::string& prefix = "design") const {
    ConfigIssues out;
    if (law != SmcLaw::kPaper && law != SmcLaw::kDigital) {
      out.push_back({prefix + ".law", double(law), "unknown SmcLaw"});
    }
    detail::check_positive(out, prefix + ".outer_speedup", outer_speedup);
    if (value_of(outer_speedup) > 10.0) {
      out.push_back({prefix + ".outer_speedup", value_of(outer_speedup), "must be at most 10"});
    }
    if (rotor_time_constant_s) {
      detail::check_nonnegative(out, prefix + ".rotor_time_constant_s", *rotor_time_constant_s);
    }
    if (feedforward_lead_s) {
      detail::check_nonnegative(out, prefix + ".feedforward_lead_s", *feedforward_lead_s);
    }
    detail::check_positive(out, prefix + ".inner_rate_hz", inner_rate_hz);
    detail::check_positive(out, prefix + ".outer_rate_hz", outer_rate_hz);
    if (law == SmcLaw::kPaper && !noise.is_zero()) {
      out.push_back({prefix + ".noise", value_of(noise.position_m),
                     "the noise design sizes the digital law's band: law must be digital"});
    }
    return out;
  }
};

}  // namespace smcmpc
