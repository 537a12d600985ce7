// The preset the Cortex-M7 programs fly (size_main.cpp, replay_main.cpp) and the host recorder
// records (record.cpp): ControllerConfig::flight(), the one to fly (docs/presets.md), unless
// run.sh is run with SMCMPC_EMBEDDED_PRESET=digital (then digital(), the earlier build's).
#pragma once

#include "smcmpc/controller.hpp"

namespace smcmpc::embedded {

template <typename Scalar>
ControllerConfig<Scalar> preset() {
#ifdef SMCMPC_EMBEDDED_DIGITAL
  return ControllerConfig<Scalar>::digital();
#else
  return ControllerConfig<Scalar>::flight();
#endif
}

/// For the programs' messages.
constexpr const char* kPresetName =
#ifdef SMCMPC_EMBEDDED_DIGITAL
    "digital";
#else
    "flight";
#endif

}  // namespace smcmpc::embedded
