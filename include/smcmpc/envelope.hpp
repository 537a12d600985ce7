/// @file
/// The airframe's flight envelope for ControllerConfig::agile(): envelope-aware MPC bounds,
/// the scheduled thrust model and the desaturating mixer (docs/envelope.md).
/// Included by controller.hpp after ControllerConfig; include controller.hpp, not this file.
#pragma once

#include "smcmpc/controller.hpp"

namespace smcmpc {

/// In progress (issue 15): for now agile() is digital() with the scheduled thrust model only.
template <typename Scalar>
void apply_agile_design(ControllerConfig<Scalar>& c) {
  c.mpc_options.thrust_model = ThrustModel::kScheduled;
}

}  // namespace smcmpc
