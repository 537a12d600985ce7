// The heaviest templates, instantiated once. Targets that link smcmpc_instances and define
// SMCMPC_EXTERN_TEMPLATES (the tests, benchmarks and harness) skip instantiating them in every
// source file: Mpc<double, 10> alone costs about 30 s of GCC time per file at -O0.
#include "smcmpc/controller.hpp"
#include "smcmpc/mpc.hpp"

namespace smcmpc {
template class MpcModel<double, 10>;
template class MpcData<double, 10>;
template class Mpc<double, 10>;
template class Controller<double, 10>;
}  // namespace smcmpc
