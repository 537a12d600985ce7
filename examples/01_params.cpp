// Prints the paper's configuration and what follows from it: the derived switching gains
// (Eqs. (25), (33)), the rotor limit (Eq. (37)), and the sampled-data factor of ERRATA E9.
#include <cstdio>

#include "smcmpc/smcmpc.hpp"

int main() {
  using namespace smcmpc;
  const auto quad = QuadParams<double>::paper();
  const auto smc = SmcGains<double>::paper();
  const auto mpc = MpcSettings<double>::paper();
  std::printf(
      "airframe (Table 1, ERRATA E1/E4): m = %.3f kg, Ixx = %.4f, Iyy = %.4f, Izz = %.4f kg m^2\n",
      quad.mass_kg, quad.Ixx_kgm2, quad.Iyy_kgm2, quad.Izz_kgm2);
  std::printf("  b = %.2e N s^2, d_f = %.2e N m s^2, l = %.2f m, J_r = %.1e kg m^2\n", quad.b_Ns2,
              quad.d_f_Nms2, quad.l_m, quad.Jr_kgm2);
  std::printf("  w_max = sqrt(m g / 2b) = %.1f rad/s (Eq. (37), ERRATA E8)\n",
              quad.omega_max_rad_s());
  std::printf(
      "SMC gains (Tables 2-3, ERRATA E5): k_phi = %.3f, k_theta = %.3f, k_psi = %.3f, "
      "k_z = %.3f, mu = %.1f\n",
      smc.k_phi(), smc.k_theta(), smc.k_psi(), smc.k_z(), smc.mu);
  const double T = 0.001;
  const double factor = 1.0 - T * (smc.lambda_phi + 2.0 * smc.k_phi() * smc.mu / EIGEN_PI);
  std::printf(
      "  sampled at 1 kHz: one-step factor inside the band 1 - T(lambda + 2 k mu / pi) = "
      "%.3f (ERRATA E9: |factor| < 1 needed)\n",
      factor);
  std::printf("MPC (Table 2): N = %d, dt = %.3f s, Q = %.0f I, R = %.0f I, u in [%.2f, %.2f]\n",
              mpc.horizon, mpc.dt_s, mpc.Q(0, 0), mpc.R(0, 0), mpc.u_min, mpc.u_max);
  return 0;
}
