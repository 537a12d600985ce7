/// @file
/// Sliding-mode attitude and altitude controller: the inner loop of Fig. 2 (paper Sec. III-A,
/// Eqs. (18)-(35)), with a sampled-data stability check and a setting that is stable when the law
/// is evaluated at a fixed rate with zero-order hold (ERRATA E9, derivation in docs/smc.md).
///
/// The four laws, with e = x - x_r and s = e_dot + lambda e (Eqs. (20), (30)-(32)):
///   tau_phi   = I_xx (-theta_dot psi_dot I_1 + phi_r_ddot   - lambda e_phi_dot   - k sgn(s))  (22)
///   tau_theta = I_yy (-phi_dot   psi_dot I_2 + theta_r_ddot - lambda e_theta_dot - k sgn(s))  (27)
///   tau_psi   = I_zz (-phi_dot theta_dot I_3 + psi_r_ddot   - lambda e_psi_dot   - k sgn(s))  (28)
///   F_z = m / (cos phi cos theta) (g + z_r_ddot - lambda e_z_dot - k sgn(s_z))               (29)
/// with k = f + eta from SmcGains (Eqs. (25), (33), ERRATA E5) and sgn one of SignMode.
///
/// Sampled-data stability (ERRATA E9). Inside the smoothing band the switching term is linear,
/// k sgn(s) ~ sigma s with the band slope sigma = 2 k mu / pi [1/s]. After the law cancels the
/// known dynamics, each axis is a double integrator of the error driven by a held acceleration,
/// and its zero-order-hold closed loop has the characteristic polynomial
///   z^2 - (2 - T (lambda + sigma) - T^2 lambda sigma / 2) z + 1 - T (lambda + sigma)
///       + T^2 lambda sigma / 2,
/// which is Schur stable exactly when T (lambda + sigma) < 2 (Jury; the other two conditions
/// hold whenever T lambda sigma / 2 < lambda + sigma, i.e. for any practical T). The "one-step
/// factor" 1 - T (lambda + sigma) is the reaching mode's multiplier; it must stay above -1. With
/// the paper's k = 410.01, mu = 10 and T = 1 ms it is -1.62: a period-2 limit cycle.
/// SmcOptions::sampled(T) keeps k and mu and limits the slope of the sign function to
/// c = (rho / T - lambda) / k (rho = band_product = 1: a dead-beat reaching mode): the paper's
/// arctan outside a thin layer around s = 0, a ramp inside it (BandSizing::kSlopeLimit).
/// input_delay_ticks = 1 analyses the loop with one tick of input delay instead.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>

#include "smcmpc/dynamics.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/status.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// Which function replaces sgn(s) in Eqs. (22), (27)-(29).
enum class SignMode : std::uint8_t {
  kArctan = 0,      ///< Eq. (35): (2/pi) atan(mu s); slope 2 mu / pi at 0 (the paper's choice)
  kSign = 1,        ///< the plain sign of Eq. (22): chatters at any sample rate
  kSaturation = 2,  ///< boundary layer clamp(2 mu s / pi, -1, 1): same slope at 0 as kArctan,
                    ///< half-width pi / (2 mu)
};

/// Short stable name, for logs and messages.
constexpr const char* to_string(SignMode m) noexcept {
  switch (m) {
    case SignMode::kArctan:
      return "arctan";
    case SignMode::kSign:
      return "sign";
    case SignMode::kSaturation:
      return "saturation";
  }
  return "unknown";
}

/// How SmcOptions::size_band_from_period lowers a band slope that is too steep for the period.
enum class BandSizing : std::uint8_t {
  /// sgn(s) -> sign(s) min(|sgn_mode(s)|, c |s|): the paper's function outside a thin layer,
  /// a ramp of slope c = sigma_max / k inside it. Keeps mu and k (the library's default).
  kSlopeLimit = 0,
  /// mu -> min(mu, pi sigma_max / (2 k)): the whole curve is widened.
  kScaleMu = 1,
};

/// Short stable name, for logs and messages.
constexpr const char* to_string(BandSizing b) noexcept {
  switch (b) {
    case BandSizing::kSlopeLimit:
      return "slope_limit";
    case BandSizing::kScaleMu:
      return "scale_mu";
  }
  return "unknown";
}

/// The inner loop's references: phi_r, theta_r from the MPC, psi_r and z_r from the path.
template <typename Scalar>
struct SmcReference {
  Scalar phi = Scalar(0), phi_dot = Scalar(0), phi_ddot = Scalar(0);        ///< [rad, /s, /s^2]
  Scalar theta = Scalar(0), theta_dot = Scalar(0), theta_ddot = Scalar(0);  ///< [rad, /s, /s^2]
  Scalar psi = Scalar(0), psi_dot = Scalar(0), psi_ddot = Scalar(0);        ///< [rad, /s, /s^2]
  Scalar z = Scalar(0), z_dot = Scalar(0), z_ddot = Scalar(0);              ///< [m, m/s, m/s^2]
};

/// What one step computed.
template <typename Scalar>
struct SmcOutput {
  /// [tau_phi, tau_theta, tau_psi] [N m], F_z [N]: Eqs. (22), (27), (28), (29).
  Vec4<Scalar> wrench = Vec4<Scalar>::Zero();
  /// s_phi, s_theta, s_psi [rad/s], s_z [m/s]: Eqs. (20), (30)-(32).
  Vec4<Scalar> surface = Vec4<Scalar>::Zero();
  /// e_phi, e_theta, e_psi [rad], e_z [m] (x - x_r).
  Vec4<Scalar> error = Vec4<Scalar>::Zero();
};

/// How the law is evaluated: the sign function, the sample period and the guards.
template <typename Scalar>
struct SmcOptions {
  SignMode sign_mode = SignMode::kArctan;
  /// 0: the law is evaluated continuously (inside the integrator's right-hand side), as the paper
  /// does. > 0: the sample period T [s] of a zero-order-hold loop; the constructor then checks the
  /// sampled-data stability of every axis (ERRATA E9).
  Scalar period_s = Scalar(0);
  /// When true (and period_s > 0), each axis' band slope (the slope of k sgn(s) at s = 0,
  /// 2 k mu / pi) is lowered to at most sigma_max = band_product / T - lambda [1/s], in the way
  /// band_sizing says. k is unchanged. Needs kArctan or kSaturation.
  bool size_band_from_period = false;
  BandSizing band_sizing = BandSizing::kSlopeLimit;
  /// rho in (0, 2): the target T (lambda + sigma) of a capped axis. 1 puts the reaching mode's
  /// one-step factor at 0 (dead-beat) and leaves a gain margin of 2 either way.
  Scalar band_product = Scalar(1);
  /// A sampled configuration the check finds unstable (it would chatter) makes the constructor
  /// throw ConfigError with the numbers, unless this is true (for studies that want the chatter).
  bool allow_unstable_sampling = false;
  /// 0: the command acts during the tick it was computed in (zero-order hold, the simulator's
  /// model). 1: it acts one tick later (a computation or transport delay). The check then uses
  /// the delayed loop, which needs roughly T sigma < 1 instead of T (lambda + sigma) < 2.
  int input_delay_ticks = 0;
  /// Eq. (29) guard: cos(phi) cos(theta) is floored at this value; below it step() returns
  /// Status::kTiltLimit and clamps F_z to [0, max_thrust_N]. cos(84.3 deg) = 0.1.
  Scalar min_tilt_cos = Scalar(0.1);
  /// Thrust bound [N] applied under the tilt guard; 0 selects 4 b w_max^2 = 2 m g (ERRATA E8).
  Scalar max_thrust_N = Scalar(0);

  /// The paper: Eq. (35) with gains.mu, evaluated in continuous time.
  static SmcOptions paper() { return SmcOptions{}; }

  /// The library's stable sampled-data setting at period T [s] (ERRATA E9): the paper's arctan
  /// with mu and k unchanged, its slope limited to (1/T - lambda)/k inside a thin layer around
  /// s = 0 (band_product = 1, BandSizing::kSlopeLimit). See docs/smc.md for the choice.
  /// With `input_delay_ticks` = 1 the target is band_product = 0.5 instead (|z| = 0.71 for the
  /// delayed reaching mode z^2 - z + T sigma = 0, gain margin 2).
  static SmcOptions sampled(const Scalar& period_s, int input_delay_ticks = 0) {
    SmcOptions o;
    o.period_s = period_s;
    o.size_band_from_period = true;
    o.input_delay_ticks = input_delay_ticks;
    if (input_delay_ticks > 0) o.band_product = Scalar(0.5);
    return o;
  }

  /// Every invalid field, named `<prefix>.<field>`. Empty when valid.
  ConfigIssues check(const std::string& prefix = "smc_options") const {
    ConfigIssues out;
    detail::check_nonnegative(out, prefix + ".period_s", period_s);
    if (sign_mode != SignMode::kArctan && sign_mode != SignMode::kSign &&
        sign_mode != SignMode::kSaturation) {
      out.push_back({prefix + ".sign_mode", double(sign_mode), "unknown SignMode"});
    }
    if (size_band_from_period) {
      if (sign_mode == SignMode::kSign) {
        out.push_back({prefix + ".size_band_from_period", 1.0,
                       "needs sign_mode arctan or saturation (the plain sign has no band)"});
      }
      if (is_finite(period_s) && !(value_of(period_s) > 0.0)) {
        out.push_back({prefix + ".period_s", value_of(period_s),
                       "must be > 0 when size_band_from_period is set"});
      }
      if (detail::check_finite(out, prefix + ".band_product", band_product) &&
          !(value_of(band_product) > 0.0 && value_of(band_product) < 2.0)) {
        out.push_back({prefix + ".band_product", value_of(band_product),
                       "must lie in (0, 2): the sampled loop is stable for T (lambda + "
                       "2 k mu / pi) < 2"});
      }
    }
    if (detail::check_finite(out, prefix + ".min_tilt_cos", min_tilt_cos) &&
        !(value_of(min_tilt_cos) > 0.0 && value_of(min_tilt_cos) <= 1.0)) {
      out.push_back({prefix + ".min_tilt_cos", value_of(min_tilt_cos), "must lie in (0, 1]"});
    }
    detail::check_nonnegative(out, prefix + ".max_thrust_N", max_thrust_N);
    if (input_delay_ticks != 0 && input_delay_ticks != 1) {
      out.push_back({prefix + ".input_delay_ticks", double(input_delay_ticks), "must be 0 or 1"});
    }
    return out;
  }
};

/// Sampled-data stability of one axis inside the smoothing band (plain doubles, also for
/// AutoDiff). See the file comment and docs/smc.md.
struct SmcAxisStability {
  const char* axis = "";        ///< "roll", "pitch", "yaw", "altitude"
  double lambda_1_s = 0;        ///< lambda [1/s]
  double k = 0;                 ///< switching gain k = f + eta [1/s^2 units of the axis]
  double mu_requested = 0;      ///< gains.mu
  double mu_used = 0;           ///< mu in use (lower than mu_requested only for kScaleMu)
  double band_slope_1_s = 0;    ///< sigma, slope of k sgn(s) at 0 [1/s]; +inf for SignMode::kSign
  double slope_limit = 0;       ///< c = sigma / k of the kSlopeLimit ramp [1/unit of s]; 0: none
  double layer_half_width = 0;  ///< |s| below which the ramp replaces sgn (kSlopeLimit); 0: none
  double factor = 1;            ///< one-step factor 1 - T (lambda + sigma) (ERRATA E9); 1 if T = 0
  double spectral_radius = 1;   ///< largest |z| of the exact ZOH linearisation; 1 if T = 0
  double mu_max_stable = 0;     ///< largest mu with T (lambda + 2 k mu / pi) < 2 at this T
  double rate_min_stable_hz = 0;    ///< lowest rate 1/T with T (lambda + sigma) < 2 at this sigma
  double paper_band_slope_1_s = 0;  ///< 2 k mu_requested / pi [1/s], the unsized slope
  bool capped = false;              ///< sigma was lowered to fit the period
  bool stable = true;               ///< T (lambda + sigma) < 2 (always true in continuous time)
};

/// Sampled-data stability of the whole inner loop.
struct SmcStability {
  bool sampled = false;       ///< options.period_s > 0
  double period_s = 0;        ///< T [s]
  int input_delay_ticks = 0;  ///< options.input_delay_ticks
  SignMode sign_mode = SignMode::kArctan;
  std::array<SmcAxisStability, 4> axes{};  ///< roll, pitch, yaw, altitude
  bool stable = true;                      ///< every axis stable
  int worst_axis = 0;                      ///< axis with the smallest (most negative) factor
};

namespace detail {

/// atan for every supported scalar (Eigen's AutoDiffScalar has no atan of its own).
template <typename Scalar>
Scalar atan_of(const Scalar& x) noexcept {
  using std::atan;
  return atan(x);
}
template <typename Der>
Eigen::AutoDiffScalar<Der> atan_of(const Eigen::AutoDiffScalar<Der>& x) noexcept {
  using std::atan;
  using Real = typename Eigen::AutoDiffScalar<Der>::Real;
  const Real v = x.value();
  return Eigen::AutoDiffScalar<Der>(atan(v), x.derivatives() / (Real(1) + v * v));
}

/// Eq. (35) and its alternatives: the function that replaces sgn(s). `mu` [1/unit of s] sets
/// the slope 2 mu / pi at 0 for kArctan and kSaturation.
/// `slope_limit` > 0 applies BandSizing::kSlopeLimit: the result is sign(s) min(|f(s)|, c |s|).
template <typename Scalar>
Scalar smooth_sign(SignMode mode, const Scalar& s, const Scalar& mu,
                   const Scalar& slope_limit = Scalar(0)) noexcept {
  if (value_of(slope_limit) > 0.0 && mode != SignMode::kSign) {
    const Scalar f = smooth_sign(mode, s, mu);  // ERRATA E9: the ramp takes over near s = 0
    const Scalar ramp = slope_limit * s;
    using std::abs;
    return std::abs(value_of(ramp)) < std::abs(value_of(f)) ? ramp : f;
  }
  switch (mode) {
    case SignMode::kSign:
      return value_of(s) > 0.0 ? Scalar(1) : (value_of(s) < 0.0 ? Scalar(-1) : Scalar(0));
    case SignMode::kSaturation: {
      const Scalar v = Scalar(2) / Scalar(EIGEN_PI) * mu * s;  // boundary layer pi / (2 mu)
      if (value_of(v) > 1.0) return Scalar(1);
      if (value_of(v) < -1.0) return Scalar(-1);
      return v;
    }
    case SignMode::kArctan:
    default: {
      const Scalar ms = mu * s;
      return Scalar(2) / Scalar(EIGEN_PI) * atan_of(ms);  // Eq. (35)
    }
  }
}

/// Spectral radius of the ZOH closed loop of one axis: x = [e, e_dot], e_ddot = u held over T,
/// u = -lambda sigma e - (lambda + sigma) e_dot (the law inside the band after cancellation).
inline double zoh_spectral_radius(double T, double lambda, double sigma) {
  const double a = T * (lambda + sigma), b = T * T * lambda * sigma / 2.0;
  const double tr = 2.0 - a - b, det = 1.0 - a + b;
  const double disc = tr * tr - 4.0 * det;
  if (disc >= 0.0) {
    const double r = std::sqrt(disc);
    return std::max(std::abs((tr + r) / 2.0), std::abs((tr - r) / 2.0));
  }
  return std::sqrt(std::max(det, 0.0));
}

/// The same with one tick of input delay: x = [e, e_dot, u_prev], the command computed at tick k
/// acts during tick k + 1.
inline double zoh_delay_spectral_radius(double T, double lambda, double sigma) {
  Eigen::Matrix3d M;
  // clang-format off
  M << 1.0,             T,                 T * T / 2.0,
       0.0,             1.0,               T,
       -lambda * sigma, -(lambda + sigma), 0.0;
  // clang-format on
  return M.eigenvalues().cwiseAbs().maxCoeff();
}

/// Spectral radius for `delay` ticks (0 or 1).
inline double sampled_spectral_radius(int delay, double T, double lambda, double sigma) {
  return delay > 0 ? zoh_delay_spectral_radius(T, lambda, sigma)
                   : zoh_spectral_radius(T, lambda, sigma);
}

/// Formats a double compactly for diagnostic messages.
inline std::string fmt(double v, int precision = 4) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

}  // namespace detail

/// Sampled-data stability of `gains` under `options` (no construction needed). Computed in
/// double. With period_s = 0 the axes still report mu_max_stable = 0 and rate_min_stable_hz, the
/// rate the continuous law would need if it were sampled.
template <typename Scalar>
SmcStability analyze_sampled_stability(const SmcGains<Scalar>& gains,
                                       const SmcOptions<Scalar>& options) {
  SmcStability r;
  const double T = value_of(options.period_s);
  r.sampled = T > 0.0;
  r.period_s = T;
  r.sign_mode = options.sign_mode;
  r.input_delay_ticks = options.input_delay_ticks;
  const int delay = options.input_delay_ticks;
  const double pi = EIGEN_PI;
  const double lam[4] = {value_of(gains.lambda_phi), value_of(gains.lambda_theta),
                         value_of(gains.lambda_psi), value_of(gains.lambda_z)};
  const double k[4] = {value_of(gains.k_phi()), value_of(gains.k_theta()), value_of(gains.k_psi()),
                       value_of(gains.k_z())};
  static const char* const names[4] = {"roll", "pitch", "yaw", "altitude"};
  const double mu = value_of(gains.mu);
  const double rho = value_of(options.band_product);
  const double inf = std::numeric_limits<double>::infinity();
  double worst = inf;
  for (int i = 0; i < 4; ++i) {
    SmcAxisStability& a = r.axes[i];
    a.axis = names[i];
    a.lambda_1_s = lam[i];
    a.k = k[i];
    a.mu_requested = mu;
    a.mu_used = mu;
    a.paper_band_slope_1_s = options.sign_mode == SignMode::kSign ? inf : 2.0 * k[i] * mu / pi;
    a.band_slope_1_s = a.paper_band_slope_1_s;
    if (r.sampled && options.size_band_from_period && options.sign_mode != SignMode::kSign) {
      // ERRATA E9: sigma <= sigma_max = rho / T - lambda, i.e. T (lambda + sigma) <= rho.
      const double sigma_max = rho / T - lam[i];
      if (sigma_max < a.paper_band_slope_1_s) {
        a.capped = true;
        a.band_slope_1_s = sigma_max;
        if (options.band_sizing == BandSizing::kScaleMu) {
          a.mu_used = pi * sigma_max / (2.0 * k[i]);
        } else {
          a.slope_limit = sigma_max / k[i];
          // Where the ramp c s meets the sign function: (2/pi) atan(mu s) = c s (bisection on
          // the concave arctan), or c s = 1 for the boundary layer.
          const double c = a.slope_limit;
          if (options.sign_mode == SignMode::kSaturation) {
            a.layer_half_width = 1.0 / c;
          } else {
            double lo = 0.0, hi = 1.0 / c;  // at s = 1/c the ramp is 1 > (2/pi) atan
            for (int it = 0; it < 200; ++it) {
              const double mid = 0.5 * (lo + hi);
              (2.0 / pi * std::atan(mu * mid) > c * mid ? lo : hi) = mid;
            }
            a.layer_half_width = 0.5 * (lo + hi);
          }
        }
      }
    }
    a.rate_min_stable_hz = (lam[i] + a.band_slope_1_s) / 2.0;
    if (delay > 0 && std::isfinite(a.band_slope_1_s)) {
      // Largest stable period by bisection on the delayed loop (stricter than the ZOH bound).
      double lo = 0.0, hi = 2.0 / (lam[i] + a.band_slope_1_s);
      for (int it = 0; it < 100; ++it) {
        const double mid = 0.5 * (lo + hi);
        (detail::zoh_delay_spectral_radius(mid, lam[i], a.band_slope_1_s) < 1.0 ? lo : hi) = mid;
      }
      a.rate_min_stable_hz = 1.0 / lo;
    }
    if (r.sampled) {
      a.mu_max_stable = pi * (2.0 / T - lam[i]) / (2.0 * k[i]);
      if (delay > 0) {
        double lo = 0.0, hi = 2.0 / T;  // band slope at the stability limit, by bisection
        for (int it = 0; it < 100; ++it) {
          const double mid = 0.5 * (lo + hi);
          (detail::zoh_delay_spectral_radius(T, lam[i], mid) < 1.0 ? lo : hi) = mid;
        }
        a.mu_max_stable = pi * lo / (2.0 * k[i]);
      }
      if (options.sign_mode == SignMode::kSign) {
        a.factor = -inf;  // the plain sign: a period-2 cycle of amplitude k T in s
        a.spectral_radius = inf;
        a.stable = false;
      } else {
        a.factor = 1.0 - T * (lam[i] + a.band_slope_1_s);  // ERRATA E9
        a.spectral_radius = detail::sampled_spectral_radius(delay, T, lam[i], a.band_slope_1_s);
        // Without delay Jury's test is exactly T (lambda + sigma) < 2; with delay, |z| < 1.
        a.stable = delay > 0 ? a.spectral_radius < 1.0 : T * (lam[i] + a.band_slope_1_s) < 2.0;
      }
      if (!a.stable) r.stable = false;
      if (a.factor < worst) {  // the largest T (lambda + sigma) is the worst, delay or not
        worst = a.factor;
        r.worst_axis = i;
      }
    } else {
      // Continuous time: the law is stable; report what sampling would need.
      if (a.rate_min_stable_hz > r.axes[r.worst_axis].rate_min_stable_hz) r.worst_axis = i;
    }
  }
  return r;
}

/// One human-readable paragraph with the numbers of `st` (built at construction, not in step()).
inline std::string describe(const SmcStability& st) {
  using detail::fmt;
  std::string m;
  const SmcAxisStability& w = st.axes[st.worst_axis];
  if (!st.sampled) {
    m = "smc: continuous-time evaluation (period_s = 0), sign = ";
    m += to_string(st.sign_mode);
    if (st.sign_mode == SignMode::kSign) {
      m += "; if sampled, the plain sign chatters at any rate.";
      return m;
    }
    m += "; if sampled with zero-order hold, the band needs T (lambda + 2 k mu / pi) < 2: ";
    m += "rate >= " + fmt(w.rate_min_stable_hz) + " Hz on " + w.axis + " (k = " + fmt(w.k, 6) +
         ", mu = " + fmt(w.mu_used) + ", lambda = " + fmt(w.lambda_1_s) +
         "). Use SmcOptions::sampled(T) for a sampled loop.";
    return m;
  }
  m = "smc: sampled at T = " + fmt(st.period_s * 1e3) + " ms (" + fmt(1.0 / st.period_s) + " Hz" +
      (st.input_delay_ticks > 0 ? ", command applied one tick late" : "") +
      "), sign = " + to_string(st.sign_mode) + ": ";
  if (st.sign_mode == SignMode::kSign) {
    m += "UNSTABLE: the plain sign under zero-order hold chatters at period 2 with amplitude k T "
         "in s on every axis (k T = " +
         fmt(w.k * st.period_s) + " on " + w.axis +
         "). Use SmcOptions::sampled(T) (arctan with the band sized from T).";
    return m;
  }
  std::string bad, capped;
  for (const auto& a : st.axes) {
    if (!a.stable) bad += std::string(bad.empty() ? "" : ", ") + a.axis;
    if (a.capped) capped += std::string(capped.empty() ? "" : ", ") + a.axis;
  }
  const bool delayed = st.input_delay_ticks > 0;
  const std::string need = delayed ? "spectral radius < 1 (delayed loop)" : "factor > -1";
  if (!st.stable) {
    m += "UNSTABLE inside the smoothing band on " + bad +
         ": one-step factor 1 - T (lambda + 2 k mu / pi) = " + fmt(w.factor) + " on " + w.axis +
         " (k = " + fmt(w.k, 6) + ", mu = " + fmt(w.mu_used) + ", lambda = " + fmt(w.lambda_1_s) +
         ", spectral radius " + fmt(w.spectral_radius) + "); stability needs " + need +
         (delayed ? ". Expect a sustained oscillation of the torque (period about 6 ticks near "
                    "the limit)"
                  : ". Expect a period-2 limit cycle: the torque flips sign every tick and rotors "
                    "swing between 0 and maximum") +
         ". At this rate mu must be <= " + fmt(w.mu_max_stable) +
         "; at this mu the rate must be >= " + fmt(w.rate_min_stable_hz) +
         " Hz (T <= " + fmt(1e3 / w.rate_min_stable_hz) + " ms). Use SmcOptions::sampled(T" +
         std::string(delayed ? ", 1" : "") +
         "), which keeps k and sizes the band from T (ERRATA E9).";
    return m;
  }
  m += "stable inside the band on every axis; worst one-step factor " + fmt(w.factor) + " on " +
       w.axis + " (spectral radius " + fmt(w.spectral_radius) + ", needs " + need +
       "; mu <= " + fmt(w.mu_max_stable) + " at this rate).";
  if (!capped.empty()) {
    const SmcAxisStability* c = &w;
    for (const auto& a : st.axes) {
      if (a.capped) {
        c = &a;
        break;
      }
    }
    m += " Band slope sized from T on " + capped + ": " + fmt(c->band_slope_1_s) +
         " 1/s instead of " + fmt(c->paper_band_slope_1_s) + " 1/s on " + c->axis + ", k unchanged";
    if (c->slope_limit > 0.0) {
      m += ", mu unchanged; the ramp acts for |s| < " + fmt(c->layer_half_width) + ".";
    } else {
      m += ", mu = " + fmt(c->mu_used) + " instead of " + fmt(c->mu_requested) + ".";
    }
  }
  return m;
}

/// The sliding-mode inner loop: roll, pitch, yaw and altitude (Eqs. (20)-(35)).
template <typename Scalar>
class Smc {
 public:
  /// Validates quad, gains and options (check(): throws ConfigError naming the field), derives
  /// k = f + eta and runs the sampled-data check. A sampled configuration that would chatter
  /// throws unless options.allow_unstable_sampling is set; either way stability() holds the
  /// numbers.
  Smc(const QuadParams<Scalar>& quad, const SmcGains<Scalar>& gains,
      const SmcOptions<Scalar>& options = SmcOptions<Scalar>::paper())
      : quad_(quad), gains_(gains), options_(options) {
    throw_if_invalid(check(quad, gains, options));
    stability_ = analyze_sampled_stability(gains, options);
    message_ = describe(stability_);
    k_ << gains.k_phi(), gains.k_theta(), gains.k_psi(), gains.k_z();  // Eqs. (25), (33), E5
    lambda_ << gains.lambda_phi, gains.lambda_theta, gains.lambda_psi, gains.lambda_z;
    for (int i = 0; i < 4; ++i) {
      // The capped slope, rebuilt in Scalar so AutoDiff derivatives with respect to the gains
      // flow through the uncapped axes.
      mu_(i) = stability_.axes[i].mu_used < stability_.axes[i].mu_requested
                   ? Scalar(stability_.axes[i].mu_used)
                   : gains.mu;
      slope_limit_(i) = Scalar(stability_.axes[i].slope_limit);
      // Strictly inside the layer the ramp is below the sign function (concavity); the margin
      // keeps the boundary itself on the exact min() path.
      layer_half_width_[i] = stability_.axes[i].slope_limit > 0.0
                                 ? stability_.axes[i].layer_half_width * (1.0 - 1e-9)
                                 : 0.0;
    }
    I1_ = (quad.Iyy_kgm2 - quad.Izz_kgm2) / quad.Ixx_kgm2;  // Eq. (21)
    I2_ = (quad.Izz_kgm2 - quad.Ixx_kgm2) / quad.Iyy_kgm2;  // Eq. (30)
    I3_ = (quad.Ixx_kgm2 - quad.Iyy_kgm2) / quad.Izz_kgm2;  // Eq. (31)
    max_thrust_N_ = value_of(options.max_thrust_N) > 0.0
                        ? options.max_thrust_N
                        : Scalar(4) * quad.b_Ns2 * quad.omega_sq_max();  // ERRATA E8: 2 m g
  }

  /// Every problem the constructor would report, without constructing (and without throwing):
  /// the fields of quad, gains and options, the band sizing's lambda T < band_product, and the
  /// sampled-data check of ERRATA E9 (an unstable sampled configuration is an issue on
  /// `<prefix>smc_options.period_s` unless options.allow_unstable_sampling is set). Field names
  /// are `<prefix>quad.*`, `<prefix>smc.*`, `<prefix>smc_options.*`. Allocates.
  static ConfigIssues check(const QuadParams<Scalar>& quad, const SmcGains<Scalar>& gains,
                            const SmcOptions<Scalar>& options = SmcOptions<Scalar>::paper(),
                            const std::string& prefix = "") {
    ConfigIssues issues = quad.check(prefix + "quad");
    ConfigIssues g = gains.check(prefix + "smc");
    ConfigIssues o = options.check(prefix + "smc_options");
    issues.insert(issues.end(), g.begin(), g.end());
    issues.insert(issues.end(), o.begin(), o.end());
    if (!issues.empty()) return issues;
    if (options.size_band_from_period) {
      const double T = value_of(options.period_s), rho = value_of(options.band_product);
      const double lam[4] = {value_of(gains.lambda_phi), value_of(gains.lambda_theta),
                             value_of(gains.lambda_psi), value_of(gains.lambda_z)};
      static const char* const fields[4] = {"lambda_phi", "lambda_theta", "lambda_psi", "lambda_z"};
      for (int i = 0; i < 4; ++i) {
        if (!(lam[i] * T < rho)) {
          issues.push_back({prefix + "smc." + fields[i], lam[i],
                            "must be < smc_options.band_product / smc_options.period_s = " +
                                detail::fmt(rho / T) + " to size the band from the period"});
        }
      }
      if (!issues.empty()) return issues;
    }
    const SmcStability st = analyze_sampled_stability(gains, options);
    if (st.sampled && !st.stable && !options.allow_unstable_sampling) {
      issues.push_back({prefix + "smc_options.period_s", st.period_s,
                        describe(st) + " (set smc_options.allow_unstable_sampling to build it)"});
    }
    return issues;
  }

  /// One evaluation of Eqs. (20)-(35). No allocation, no throw, bounded work.
  /// On NaN/Inf in `x` or `ref` (or an overflowing result) it writes the hover wrench
  /// [0, 0, 0, m g], zero surfaces and errors, and returns Status::kNonFiniteInput. When
  /// |cos phi cos theta| < options.min_tilt_cos it returns Status::kTiltLimit with the floored
  /// denominator and F_z clamped to [0, max_thrust_N].
  Status step(const State<Scalar>& x, const SmcReference<Scalar>& ref,
              SmcOutput<Scalar>& out) const noexcept {
    using namespace state_index;
    using std::cos;
    if (!all_finite(x) || !reference_finite(ref)) {
      safe_output(out);
      return Status::kNonFiniteInput;
    }
    const SignMode mode = options_.sign_mode;
    const Scalar phid = x(kPhid), thetad = x(kThetad), psid = x(kPsid);
    // Errors e = x - x_r and their rates.
    out.error << x(kPhi) - ref.phi, x(kTheta) - ref.theta, x(kPsi) - ref.psi, x(kZ) - ref.z;
    const Vec4<Scalar> ed(phid - ref.phi_dot, thetad - ref.theta_dot, psid - ref.psi_dot,
                          x(kZd) - ref.z_dot);
    out.surface = ed + lambda_.cwiseProduct(out.error);  // Eqs. (20), (30), (31), (32)
    Vec4<Scalar> sw;                                     // k sgn(s), sgn from Eq. (35) or mode
    for (int i = 0; i < 4; ++i) {
      const Scalar& s = out.surface(i);
      // ERRATA E9: inside the kSlopeLimit layer the ramp is the smaller one; skip the arctan.
      if (std::abs(value_of(s)) < layer_half_width_[i]) {
        sw(i) = k_(i) * slope_limit_(i) * s;
      } else {
        sw(i) = k_(i) * detail::smooth_sign(mode, s, mu_(i), slope_limit_(i));
      }
    }
    // Eq. (22)
    out.wrench(0) =
        quad_.Ixx_kgm2 * (-thetad * psid * I1_ + ref.phi_ddot - lambda_(0) * ed(0) - sw(0));
    // Eq. (27)
    out.wrench(1) =
        quad_.Iyy_kgm2 * (-phid * psid * I2_ + ref.theta_ddot - lambda_(1) * ed(1) - sw(1));
    // Eq. (28)
    out.wrench(2) =
        quad_.Izz_kgm2 * (-phid * thetad * I3_ + ref.psi_ddot - lambda_(2) * ed(2) - sw(2));
    // Eq. (29), guarded near 90 deg of tilt.
    Status status = Status::kOk;
    Scalar c = cos(x(kPhi)) * cos(x(kTheta));
    const bool tilt = !(value_of(c) >= value_of(options_.min_tilt_cos));
    if (tilt) {
      c = options_.min_tilt_cos;
      status = Status::kTiltLimit;
    }
    Scalar Fz = quad_.mass_kg / c * (quad_.g_m_s2 + ref.z_ddot - lambda_(3) * ed(3) - sw(3));
    if (tilt) {
      if (!(value_of(Fz) > 0.0)) Fz = Scalar(0);
      if (value_of(Fz) > value_of(max_thrust_N_)) Fz = max_thrust_N_;
    }
    out.wrench(3) = Fz;
    if (!all_finite(out.wrench) || !all_finite(out.surface)) {  // overflow of huge inputs
      safe_output(out);
      return Status::kNonFiniteInput;
    }
    return status;
  }

  /// The sampled-data check computed at construction (ERRATA E9).
  const SmcStability& stability() const noexcept { return stability_; }
  /// stability() as one readable paragraph with the numbers.
  const std::string& stability_message() const noexcept { return message_; }
  /// False when the configuration is sampled and would chatter inside the band.
  bool sampled_stable() const noexcept { return stability_.stable; }

  /// k = f + eta per axis (roll, pitch, yaw, altitude), Eqs. (25), (33) with ERRATA E5.
  const Vec4<Scalar>& k() const noexcept { return k_; }
  /// lambda per axis [1/s].
  const Vec4<Scalar>& lambda() const noexcept { return lambda_; }
  /// The slope parameter mu used per axis (gains.mu unless sized from the period).
  const Vec4<Scalar>& mu() const noexcept { return mu_; }
  /// The kSlopeLimit ramp slope c per axis [1/unit of s]; 0 where none.
  const Vec4<Scalar>& slope_limit() const noexcept { return slope_limit_; }
  /// Thrust bound used under the tilt guard [N].
  const Scalar& max_thrust_N() const noexcept { return max_thrust_N_; }
  const QuadParams<Scalar>& params() const noexcept { return quad_; }
  const SmcGains<Scalar>& gains() const noexcept { return gains_; }
  const SmcOptions<Scalar>& options() const noexcept { return options_; }

 private:
  static bool reference_finite(const SmcReference<Scalar>& r) noexcept {
    return is_finite(r.phi) && is_finite(r.phi_dot) && is_finite(r.phi_ddot) &&
           is_finite(r.theta) && is_finite(r.theta_dot) && is_finite(r.theta_ddot) &&
           is_finite(r.psi) && is_finite(r.psi_dot) && is_finite(r.psi_ddot) && is_finite(r.z) &&
           is_finite(r.z_dot) && is_finite(r.z_ddot);
  }
  void safe_output(SmcOutput<Scalar>& out) const noexcept {
    out.wrench << Scalar(0), Scalar(0), Scalar(0), quad_.mass_kg * quad_.g_m_s2;  // hover
    out.surface.setZero();
    out.error.setZero();
  }

  QuadParams<Scalar> quad_;
  SmcGains<Scalar> gains_;
  SmcOptions<Scalar> options_;
  SmcStability stability_;
  std::string message_;
  Vec4<Scalar> k_, lambda_, mu_, slope_limit_;
  Scalar I1_, I2_, I3_, max_thrust_N_;
  double layer_half_width_[4] = {0, 0, 0, 0};  ///< |s| below which the ramp applies (kSlopeLimit)
};

using SmcD = Smc<double>;

}  // namespace smcmpc
