/// @file
/// Sampled-data stability of the sliding-mode law (layer 3, ERRATA E9, derivation in
/// docs/smc.md): Jury's conditions on each axis' characteristic polynomial, the limits of rate and
/// mu, the band sizing, and describe(), the paragraph a constructor reports. Plain double
/// arithmetic, no eigen-solver: the polynomials' coefficients are in closed form.
///
/// Inside the smoothing band the switching term is linear, k sgn(s) ~ sigma s with the band slope
/// sigma = 2 k mu / pi [1/s]. After the law cancels the known dynamics, each axis is a double
/// integrator of the error driven by a held acceleration. With a = T (lambda + sigma) and
/// b = T^2 lambda sigma / 2, its zero-order-hold closed loop x = [e, e_dot] has the
/// characteristic polynomial
///   p0(z) = (z - 1)^2 + a (z - 1) + b (z + 1) = z^2 - (2 - a - b) z + 1 - a + b,
/// Schur stable (Jury) exactly when p0(1) = 2 b > 0, p0(-1) = 4 - 2 a > 0 and |1 - a + b| < 1,
/// which for lambda T < 2 is T (lambda + sigma) < 2. The "one-step factor" 1 - T (lambda + sigma)
/// is the reaching mode's multiplier; it must stay above -1. With the paper's k = 410.01, mu = 10
/// and T = 1 ms it is -1.62: a period-2 limit cycle. With one tick of input delay (x = [e, e_dot,
/// u_prev]) the polynomial is the cubic
///   p1(z) = z (z - 1)^2 + a (z - 1) + b (z + 1) = z^3 - 2 z^2 + (1 + a + b) z - (a - b),
/// and Jury's conditions for a monic cubic z^3 + c2 z^2 + c1 z + c0 are p1(1) > 0, p1(-1) < 0,
/// |c0| < 1 and 1 - c0^2 > |c1 - c0 c2|.
/// SmcOptions::sampled(T) keeps k and mu and limits the slope of the sign function to
/// c = (rho / T - lambda) / k (rho = band_product = 1: a dead-beat reaching mode): the paper's
/// arctan outside a thin layer around s = 0, a ramp inside it (BandSizing::kSlopeLimit).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "smcmpc/detail/checks.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/smc_options.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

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

/// Coefficients of the monic characteristic polynomial of one axis' sampled loop inside the band
/// (see the file comment), lowest power first: z^degree + c[degree-1] z^(degree-1) + ... + c[0].
/// degree = 2 without delay, 3 with one tick of input delay. T [s], lambda and sigma [1/s].
struct SampledCharPoly {
  int degree = 2;
  double c[3] = {0, 0, 0};
};

inline SampledCharPoly sampled_char_poly(int delay, double T, double lambda, double sigma) {
  const double a = T * (lambda + sigma), b = T * T * lambda * sigma / 2.0;
  SampledCharPoly p;
  if (delay > 0) {  // z (z - 1)^2 + a (z - 1) + b (z + 1)
    p.degree = 3;
    p.c[2] = -2.0;
    p.c[1] = 1.0 + a + b;
    p.c[0] = b - a;
  } else {  // (z - 1)^2 + a (z - 1) + b (z + 1)
    p.degree = 2;
    p.c[1] = -(2.0 - a - b);
    p.c[0] = 1.0 - a + b;
  }
  return p;
}

/// p(z) for real z (Horner).
inline double eval_poly(const SampledCharPoly& p, double z) {
  double v = 1.0;
  for (int i = p.degree - 1; i >= 0; --i) v = v * z + p.c[i];
  return v;
}

/// Jury's conditions: true when every root of `p` lies strictly inside the unit circle.
inline bool jury_schur_stable(const SampledCharPoly& p) {
  const double p1 = eval_poly(p, 1.0), pm1 = eval_poly(p, -1.0);
  if (p.degree == 2) {  // z^2 + c1 z + c0
    return p1 > 0.0 && pm1 > 0.0 && std::abs(p.c[0]) < 1.0;
  }
  const double c0 = p.c[0], c1 = p.c[1], c2 = p.c[2];  // z^3 + c2 z^2 + c1 z + c0
  return p1 > 0.0 && pm1 < 0.0 && std::abs(c0) < 1.0 && 1.0 - c0 * c0 > std::abs(c1 - c0 * c2);
}

/// Largest root magnitude of the monic quadratic z^2 + b1 z + b0 (closed form).
inline double quadratic_root_radius(double b1, double b0) {
  const double disc = b1 * b1 - 4.0 * b0;
  if (disc < 0.0) return std::sqrt(std::max(b0, 0.0));  // complex pair: |z|^2 = b0
  const double q = -0.5 * (b1 + (b1 < 0.0 ? -1.0 : 1.0) * std::sqrt(disc));  // no cancellation
  const double r1 = std::abs(q), r2 = q != 0.0 ? std::abs(b0 / q) : 0.0;
  return std::max(r1, r2);
}

/// Largest root magnitude of `p`: closed form for the quadratic; for the cubic one real root by
/// bisection on Cauchy's bound (at most 200 halvings), then the deflated quadratic.
inline double poly_root_radius(const SampledCharPoly& p) {
  if (p.degree == 2) return quadratic_root_radius(p.c[1], p.c[0]);
  const double c0 = p.c[0], c1 = p.c[1], c2 = p.c[2];
  const double bound = 1.0 + std::max({std::abs(c0), std::abs(c1), std::abs(c2)});
  double lo = -bound, hi = bound;  // p(lo) < 0 < p(hi): a monic cubic
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    (eval_poly(p, mid) < 0.0 ? lo : hi) = mid;
  }
  const double r = 0.5 * (lo + hi);
  // z^3 + c2 z^2 + c1 z + c0 = (z - r) (z^2 + (c2 + r) z + (c1 + r (c2 + r)))
  const double b1 = c2 + r, b0 = c1 + r * b1;
  return std::max(std::abs(r), quadratic_root_radius(b1, b0));
}

/// Jury's test of one axis' sampled loop (`delay` = 0 or 1 ticks of input delay).
inline bool sampled_loop_stable(int delay, double T, double lambda, double sigma) {
  return jury_schur_stable(sampled_char_poly(delay, T, lambda, sigma));
}

/// Spectral radius of one axis' sampled loop: the largest |z| of its characteristic polynomial,
/// the same as of the ZOH transition matrix (for reports; the decision is Jury's).
inline double sampled_spectral_radius(int delay, double T, double lambda, double sigma) {
  return poly_root_radius(sampled_char_poly(delay, T, lambda, sigma));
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
        (detail::sampled_loop_stable(delay, mid, lam[i], a.band_slope_1_s) ? lo : hi) = mid;
      }
      a.rate_min_stable_hz = 1.0 / lo;
    }
    if (r.sampled) {
      a.mu_max_stable = pi * (2.0 / T - lam[i]) / (2.0 * k[i]);
      if (delay > 0) {
        double lo = 0.0, hi = 2.0 / T;  // band slope at the stability limit, by bisection
        for (int it = 0; it < 100; ++it) {
          const double mid = 0.5 * (lo + hi);
          (detail::sampled_loop_stable(delay, T, lam[i], mid) ? lo : hi) = mid;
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
        // Jury's conditions on the characteristic polynomial; without delay they reduce to
        // T (lambda + sigma) < 2.
        a.stable = detail::sampled_loop_stable(delay, T, lam[i], a.band_slope_1_s);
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

}  // namespace smcmpc
