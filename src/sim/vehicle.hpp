/// @file
/// The true vehicle the harness flies, apart from the controller's model (cfg.quad): its own
/// airframe, first-order rotor lag, a rotor speed limit of its own, Gaussian noise and a delay
/// on the state the controller is fed, and wind (a constant acceleration plus first-order
/// Gauss-Markov gusts). VehicleParams::ideal(model) adds nothing: the vehicle is the model, as
/// in the paper, and simulate() without a VehicleParams flies exactly that. docs/plant.md
/// ("The true vehicle") derives the formulas cited here.
#pragma once

#include <cstdint>
#include <string>

#include "smcmpc/config_error.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/sensor_noise.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc::sim {

/// Wind as an acceleration of the vehicle's centre of mass, in the world frame: the force is the
/// TRUE mass times it (added to the disturbance profile's force).
struct WindSettings {
  Vec3<double> constant_m_s2 = Vec3<double>::Zero();    ///< constant acceleration [m/s^2]
  Vec3<double> gust_sigma_m_s2 = Vec3<double>::Zero();  ///< stationary sigma of the gusts [m/s^2]
  /// Correlation time of the first-order Gauss-Markov gusts [s] (> 0): the autocorrelation is
  /// sigma^2 exp(-|dt| / tau). Updated once per tick with the exact discrete recursion
  /// g_k+1 = a g_k + sigma sqrt(1 - a^2) n_k, a = exp(-T / tau), and held over the tick.
  double gust_time_constant_s = 1.0;

  bool has_gusts() const noexcept { return !(gust_sigma_m_s2.array() == 0.0).all(); }
  bool is_zero() const noexcept { return constant_m_s2.isZero(0.0) && !has_gusts(); }
  /// Every invalid field, named `<prefix>.<field>` (e.g. `plant.wind.gust_time_constant_s`).
  ConfigIssues check(const std::string& prefix = "plant.wind") const;
};

/// The true vehicle. Every field's default adds nothing to the paper's plant except `quad`,
/// which is the paper's airframe: use ideal(cfg.quad) to fly the controller's own model.
struct VehicleParams {
  QuadParams<double> quad = QuadParams<double>::paper();  ///< the TRUE airframe
  /// First-order lag of each rotor's speed behind its command [s]; 0 = ideal (the paper). With
  /// the command held over a tick, w(t) = w_c + (w_k - w_c) exp(-(t - t_k) / tau). Sampled
  /// inner mode only (the continuous mode has no held command: refused there).
  double rotor_time_constant_s = 0.0;
  /// The true rotors' largest speed [rad/s]: a command above it is clipped; 0 = no limit of
  /// their own (the controller's mixer limit still applies to the command).
  double rotor_speed_max_rad_s = 0.0;
  SensorNoise<double> noise{};  ///< Gaussian noise on the state the controller is fed (sigmas)
  /// The controller sees the (noisy) state of this many ticks ago; 0 = the current one. At most
  /// kMaxDelayTicks. Before the run has that many ticks, it sees the initial state.
  int measurement_delay_ticks = 0;
  WindSettings wind{};
  /// Every random input of the run (sensor noise, gusts) derives from it: a run is a pure
  /// function of (configuration, seed). Independent streams per input (src/sim/random.hpp).
  std::uint64_t seed = 1;

  /// Capacity of the delay line (fixed at compile time: no allocation in the loop).
  static constexpr int kMaxDelayTicks = 1000;

  /// The model itself, nothing added: simulate(cfg, ideal(cfg.quad), ...) = simulate(cfg, ...).
  static VehicleParams ideal(const QuadParams<double>& model);
  /// True when nothing but the airframe is set (no lag, limit, noise, delay or wind).
  bool adds_nothing() const noexcept;
  /// Every invalid field, named `<prefix>.<field>`: `plant.mass_kg = -1: must be > 0` (the quad
  /// fields as QuadParams::check(prefix) names them), `plant.rotor_time_constant_s`,
  /// `plant.rotor_speed_max_rad_s`, `plant.noise.<sigma>`, `plant.measurement_delay_ticks`,
  /// `plant.wind.<field>`.
  ConfigIssues check(const std::string& prefix = "plant") const;
};

}  // namespace smcmpc::sim
