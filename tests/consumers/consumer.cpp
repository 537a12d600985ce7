// A tiny outside project: it only includes the umbrella header and runs the mixer at hover.
#include <smcmpc/smcmpc.hpp>

#include <cstdio>

int main() {
  const auto quad = smcmpc::QuadParams<double>::paper();
  const smcmpc::Mixer<double> mixer(quad);
  smcmpc::MixerOutput<double> out;
  const smcmpc::Vec4<double> hover(0, 0, 0, quad.hover_thrust_N());
  const smcmpc::Status s = mixer.mix(hover, out);
  std::printf("hover rotor speed %.2f rad/s, status %s\n", out.omega_rad_s(0),
              smcmpc::to_string(s));
  return smcmpc::ok(s) && out.omega_rad_s(0) > 0 ? 0 : 1;
}
