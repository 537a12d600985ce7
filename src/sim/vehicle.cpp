// The true vehicle: see vehicle.hpp and docs/plant.md ("The true vehicle").
#include "sim/vehicle.hpp"

#include <cmath>

#include "smcmpc/detail/checks.hpp"

namespace smcmpc::sim {

ConfigIssues WindSettings::check(const std::string& prefix) const {
  ConfigIssues out;
  static constexpr const char* kAxis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    detail::check_finite(out, prefix + ".constant_m_s2." + kAxis[i], constant_m_s2(i));
    detail::check_nonnegative(out, prefix + ".gust_sigma_m_s2." + kAxis[i], gust_sigma_m_s2(i));
  }
  detail::check_positive(out, prefix + ".gust_time_constant_s", gust_time_constant_s);
  return out;
}

VehicleParams VehicleParams::ideal(const QuadParams<double>& model) {
  VehicleParams v;
  v.quad = model;
  return v;
}

bool VehicleParams::adds_nothing() const noexcept {
  return rotor_time_constant_s == 0.0 && rotor_speed_max_rad_s == 0.0 && noise.is_zero() &&
         measurement_delay_ticks == 0 && wind.is_zero();
}

ConfigIssues VehicleParams::check(const std::string& prefix) const {
  ConfigIssues out = quad.check(prefix);
  auto add = [&out](const ConfigIssues& more) { out.insert(out.end(), more.begin(), more.end()); };
  detail::check_nonnegative(out, prefix + ".rotor_time_constant_s", rotor_time_constant_s);
  detail::check_nonnegative(out, prefix + ".rotor_speed_max_rad_s", rotor_speed_max_rad_s);
  add(noise.check(prefix + ".noise"));
  if (measurement_delay_ticks < 0 || measurement_delay_ticks > kMaxDelayTicks) {
    out.push_back({prefix + ".measurement_delay_ticks", double(measurement_delay_ticks),
                   "must be in [0, " + std::to_string(kMaxDelayTicks) +
                       "] (the delay line's fixed capacity, in inner ticks)"});
  }
  add(wind.check(prefix + ".wind"));
  return out;
}

}  // namespace smcmpc::sim
