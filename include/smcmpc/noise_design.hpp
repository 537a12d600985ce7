/// @file
/// The noise-aware design of ControllerConfig::digital(const SensorNoise&): boundary layers and
/// the measurement filter sized from the sensor noise (docs/smc.md).
/// Included by controller.hpp after ControllerConfig; include controller.hpp, not this file.
#pragma once

#include "smcmpc/controller.hpp"

namespace smcmpc {

/// In progress (issue 17): the sizing rule is not written yet; the config stays digital().
template <typename Scalar>
void apply_noise_design(ControllerConfig<Scalar>& c, const SensorNoise<Scalar>& noise) {
  (void)c;
  (void)noise;
}

}  // namespace smcmpc
