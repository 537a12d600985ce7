// The size program of the Cortex-M7 build: constructs one Controller<float, 10> from
// embedded::preset<float>() (preset.hpp: flight() by default) in static storage (so it counts
// in .bss) and steps it for 1 s at 1 kHz on a hovering state with the paper's helix as the
// path. run.sh holds its flash (text + data) and RAM (data + bss) to the limits and
// runs it under QEMU.
#include <new>

#include "bsp.hpp"
#include "preset.hpp"
#include "smcmpc/controller.hpp"
#include "smcmpc/trajectory.hpp"

namespace {
using Ctrl = smcmpc::Controller<float, 10>;
alignas(Ctrl) unsigned char g_storage[sizeof(Ctrl)];
volatile float g_sink = 0.0f;  // keeps the outputs alive
}  // namespace

int main() {
  using namespace smcmpc;
  Ctrl* c = new (g_storage) Ctrl(embedded::preset<float>());
  const HelixTrajectory<float> helix;
  State<float> x = State<float>::Zero();
  x(state_index::kX) = -1.0f;  // ERRATA E14's initial state
  x(state_index::kY) = 0.5f;
  x(state_index::kPsi) = 0.5f;
  ControllerOutput<float> out;
  int bad = 0;
  for (int k = 0; k < 1000; ++k) {
    const Status s = c->step(0.001f * float(k), x, helix, out);
    if (s == Status::kNonFiniteInput || !all_finite(out.omega_rad_s)) ++bad;
    g_sink = g_sink + out.omega_rad_s.sum();
  }
  c->~Ctrl();
  bsp::write(bad == 0 ? "size program: 1000 steps, finite rotor speeds\n"
                      : "size program: non-finite output\n");
  return bad == 0 ? 0 : 1;
}
