// Target side of the QEMU comparison: Controller<float, 10> (embedded::preset<float>(), preset.hpp)
// stepped open loop on the float states that record.cpp recorded from Case I on the host, with
// the paper's helix evaluated here on the target. Its rotor speeds are compared with the host's
// Controller<double, 10> on the same states (replay_data.hpp, generated in the build folder).
//
// Pass: every squared rotor speed within kTolSq * w_max^2 of the host double's, i.e. each rotor's
// thrust b w^2 within 0.1 % of its maximum m g / 2 (ERRATA E8). Why 1e-3: float rounding alone,
// amplified by the SMC's sampled band and the MPC's QP tolerance, gives about 2e-4 on the host
// (record.cpp prints it, and this program prints it beside its own figure); newlib's float libm
// and the target's instruction selection are of the same order; a real fault (a wrong float
// ABI, a bad build) moves rotor speeds by O(w_max).
//
// Under `qemu-system-arm -icount shift=0` one instruction advances the virtual clock by 1 ns, so
// SysTick (processor clock) counts instructions at a fixed ratio. The program measures that
// ratio on a loop of known instruction count and reports instructions per controller tick.
#include <cmath>
#include <cstdio>
#include <new>

#include "bsp.hpp"
#include "preset.hpp"
#include "replay_data.hpp"
#include "smcmpc/controller.hpp"
#include "smcmpc/trajectory.hpp"

namespace {
using Ctrl = smcmpc::Controller<float, 10>;
alignas(Ctrl) unsigned char g_storage[sizeof(Ctrl)];
constexpr double kTolSq = 1e-3;

std::uint32_t elapsed(std::uint32_t start, std::uint32_t stop) {
  return (start - stop) & 0x00FFFFFFu;  // SysTick counts down over 24 bits
}

// 2 * n instructions (subs + bne per iteration), plus a few.
__attribute__((noinline)) void known_loop(std::uint32_t n) {
  asm volatile(
      "1: subs %0, %0, #1\n\t"
      "bne 1b"
      : "+r"(n)
      :
      : "cc");
}

void print(const char* fmt, double a = 0, double b = 0, double c = 0, double d = 0) {
  char line[200];
  std::snprintf(line, sizeof line, fmt, a, b, c, d);
  bsp::write(line);
}
}  // namespace

int main() {
  using namespace smcmpc;
  bsp::systick_start();
  // SysTick counts per instruction, from 2e6 instructions.
  const std::uint32_t c0 = bsp::systick_now();
  known_loop(1000000u);
  const std::uint32_t c1 = bsp::systick_now();
  const double counts_per_insn = double(elapsed(c0, c1)) / 2.0e6;

  const ControllerConfig<float> cfg = embedded::preset<float>();
  Ctrl* c = new (g_storage) Ctrl(cfg);
  const HelixTrajectory<float> helix;
  const std::size_t stack_construct = bsp::stack_peak_bytes(),
                    heap_construct = bsp::heap_peak_bytes();
  bsp::stack_repaint();  // from here on: the 1 kHz loop only
  const double w2max = double(cfg.quad.omega_sq_max());
  ControllerOutput<float> out;
  double max_sq = 0, max_w = 0, sum_counts = 0, sum_outer = 0, sum_inner = 0;
  std::uint32_t max_counts = 0;
  int worst_tick = 0, n_outer = 0, n_inner = 0, not_ok = 0, qp_max = 0;
  for (int k = 0; k < replay::kTicks; ++k) {
    State<float> x;
    for (int i = 0; i < 12; ++i) x(i) = replay::kStates[k][i];
    const std::uint32_t s0 = bsp::systick_now();
    const Status st = c->step(float(k) * 1e-3f, x, helix, out);
    const std::uint32_t n = elapsed(s0, bsp::systick_now());
    sum_counts += n;
    if (n > max_counts) max_counts = n;
    if (out.outer_updated) {
      sum_outer += n;
      ++n_outer;
    } else {
      sum_inner += n;
      ++n_inner;
    }
    if (out.qp_iterations > qp_max) qp_max = out.qp_iterations;
    not_ok += (st == Status::kNonFiniteInput || st == Status::kTrajectoryNonFinite);
    for (int i = 0; i < 4; ++i) {
      const double wf = double(out.omega_rad_s(i)), wd = replay::kOmegaRef[k][i];
      const double dsq = std::abs(wf * wf - wd * wd) / w2max;
      if (dsq > max_sq) {
        max_sq = dsq;
        worst_tick = k;
      }
      if (std::abs(wf - wd) > max_w) max_w = std::abs(wf - wd);
    }
  }
  const double ipc = counts_per_insn > 0 ? 1.0 / counts_per_insn : 0.0;
  print("replay: %.0f ticks of Case I, Controller<float, 10> on the target vs the host's double\n",
        replay::kTicks);
  print(
      "replay: max |w^2 - w_ref^2| / w_max^2 = %.3e (tolerance %.0e; host float %.3e), at tick "
      "%.0f\n",
      max_sq, kTolSq, replay::kHostFloatMaxDeltaSq, worst_tick);
  print("replay: max |w - w_ref| = %.3e rad/s; max QP iterations %.0f; bad statuses %.0f\n", max_w,
        qp_max, not_ok);
  print("replay: SysTick counts per instruction %.4f (from a 2e6-instruction loop)\n",
        counts_per_insn);
  if (counts_per_insn > 0) {
    print(
        "replay: instructions per tick: mean %.0f, inner-only mean %.0f, with MPC mean %.0f, "
        "max %.0f\n",
        sum_counts / replay::kTicks * ipc, sum_inner / (n_inner ? n_inner : 1) * ipc,
        sum_outer / (n_outer ? n_outer : 1) * ipc, max_counts * ipc);
  }
  print(
      "replay: sizeof(Controller<float, 10>) = %.0f B; heap peak %.0f B after construction, %.0f B "
      "after the loop\n",
      sizeof(Ctrl), heap_construct, bsp::heap_peak_bytes());
  print("replay: stack peak: construction %.0f B, the stepping loop %.0f B\n", stack_construct,
        bsp::stack_peak_bytes());
  c->~Ctrl();
  const bool pass = max_sq <= kTolSq && not_ok == 0;
  bsp::write(pass ? "replay: PASS\n" : "replay: FAIL\n");
  return pass ? 0 : 1;
}
