// smcmpc::instances: the heaviest templates instantiated once, for float and double at the
// paper's horizon N = 10. A target that links smcmpc::instances gets SMCMPC_EXTERN_TEMPLATES,
// and the headers' `extern template` declarations then keep its own files from instantiating
// these again (Mpc<double, 10> alone costs about 30 s of GCC time per file at -O0). Our tests,
// benchmarks and harness link it; users may (find_package(smcmpc COMPONENTS instances)).
// Compile it in the same exception mode as the program that links it (docs/build_cost.md).
#include "smcmpc/controller.hpp"
#include "smcmpc/mpc.hpp"
#include "smcmpc/smc.hpp"

namespace smcmpc {
template class Smc<double>;
template class Smc<float>;
template class MpcModel<double, 10>;
template class MpcModel<float, 10>;
template class MpcData<double, 10>;
template class MpcData<float, 10>;
template class Mpc<double, 10>;
template class Mpc<float, 10>;
template class Controller<double, 10>;
template class Controller<float, 10>;
}  // namespace smcmpc
