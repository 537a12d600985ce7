// Fuzzes the whole cascade (Controller::step: MPC every 10th tick, SMC, mixer) with fuzzed
// states, including NaN, Inf, 100 m off the path and 50 rad/s rates, and a trajectory that can
// return NaN, given either as a Trajectory or as a ReferenceInput with the same samples: the
// rotor speeds are always finite and inside [0, w_max], and a non-finite input or reference
// never yields Status::kOk.
#include <limits>

#include "fuzz_common.hpp"
#include "smcmpc/controller.hpp"

namespace {

/// A trajectory whose samples the fuzzer chooses (NaN included).
class FuzzTrajectory final : public smcmpc::Trajectory<double> {
 public:
  smcmpc::TrajectoryPoint<double> p;
  void evaluate(const double&, smcmpc::TrajectoryPoint<double>& out) const noexcept override {
    out = p;
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  using namespace smcmpc;
  FuzzedDataProvider in(data, size);
  static Controller<double> digital(ControllerConfig<double>::digital());
  static Controller<double> paper(ControllerConfig<double>::paper());
  Controller<double>& c = in.ConsumeBool() ? digital : paper;
  c.reset();
  const double w_max = c.mixer().params().omega_max_rad_s();
  FuzzTrajectory traj;
  const bool direct = in.ConsumeBool();  // the ReferenceInput overload
  ReferenceInput<double, 10> ref;
  const int ticks = in.ConsumeIntegralInRange<int>(1, 25);
  for (int k = 0; k < ticks && in.remaining_bytes() > 0; ++k) {
    State<double> x;
    fuzz::fill(in, x, -100.0, 100.0);
    fuzz::fill(in, traj.p.pos_m, -100.0, 100.0);
    fuzz::fill(in, traj.p.vel_m_s, -5.0, 5.0);
    traj.p.acc_m_s2.setZero();
    traj.p.yaw_rad = in.ConsumeBool() ? 0.0 : fuzz::next_double(in, -1, 1);
    ControllerOutput<double> out;
    const bool due = c.outer_due();  // the window is read only then
    Status s = Status::kOk;
    if (direct) {
      for (int i = 0; i <= 10; ++i) {
        ref.window.col(i) << traj.p.pos_m(0), traj.p.vel_m_s(0), traj.p.pos_m(1), traj.p.vel_m_s(1);
      }
      ref.inner = InnerReference<double>::from(traj.p);
      s = c.step(0.001 * k, x, ref, out);
    } else {
      s = c.step(0.001 * k, x, traj, out);
    }
    FUZZ_CHECK(out.omega_rad_s.allFinite());
    FUZZ_CHECK((out.omega_rad_s.array() >= 0.0).all());
    FUZZ_CHECK((out.omega_rad_s.array() <= w_max * (1 + 1e-12)).all());
    const bool horizontal =
        traj.p.pos_m.head<2>().allFinite() && traj.p.vel_m_s.head<2>().allFinite();
    const bool finite = x.allFinite() && std::isfinite(traj.p.pos_m(2)) &&
                        std::isfinite(traj.p.vel_m_s(2)) && std::isfinite(traj.p.yaw_rad) &&
                        (horizontal || (direct && !due));
    if (!finite) FUZZ_CHECK(s != Status::kOk);
  }
  return 0;
}
