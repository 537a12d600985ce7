// What the offset-free and flight-preset tests share (test_closed_loop_offset_free.cpp,
// test_closed_loop_flight.cpp): a push along x over a time window (a wind step or a burst) and
// a recorder of the mean error, its RMS, the x estimate and the recovery after a time. Test
// code, not part of the library.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/run/simulator.hpp"
#include "smcmpc/disturbance.hpp"

namespace smcmpc::test {

/// A force m a along x [N] over [t0, t1) (a wind step when t1 is infinite, a burst otherwise).
class PushX final : public DisturbanceProfile<double> {
 public:
  PushX(double force_N, double t0_s, double t1_s) : f_(force_N), t0_(t0_s), t1_(t1_s) {}
  void evaluate(const double& t_s, Vec3<double>& force_N,
                Vec3<double>& torque_Nm) const noexcept override {
    force_N.setZero();
    torque_Nm.setZero();
    if (t_s >= t0_ && t_s < t1_) force_N(0) = f_;
  }
  int discontinuity_count() const noexcept override { return std::isfinite(t1_) ? 2 : 1; }
  double discontinuity(int i) const noexcept override { return i == 0 ? t0_ : t1_; }

 private:
  double f_, t0_, t1_;
};

/// Mean error vector and RMS over [from, end], the x estimate's history, the largest -x
/// excursion and the last time outside 1 cm after `after`.
class Recorder final : public sim::TickObserver {
 public:
  explicit Recorder(double from_s, double after_s = 1e9) : from_(from_s), after_(after_s) {}
  void on_tick(const sim::TickRecord& r) override {
    if (r.status == Status::kLossOfControl) lost = true;
    const Vec3<double> e = r.x.head<3>() - r.ref.pos_m;
    if (r.t_s >= from_) {
      mean += e;
      sq += e.squaredNorm();
      attitude_mean += Vec3<double>(r.x(state_index::kPhi) - r.ctrl.phi_r,
                                    r.x(state_index::kTheta) - r.ctrl.theta_r,
                                    r.x(state_index::kPsi) - r.ctrl.psi_r);
      estimate_sum += r.ctrl.disturbance_attitude_rad_s2;
      estimate_sq += r.ctrl.disturbance_attitude_rad_s2.cwiseAbs2();
      ++n;
    }
    attitude_estimate = r.ctrl.disturbance_attitude_rad_s2;
    if (r.t_s >= after_) {
      min_x = std::min(min_x, e(0));
      if (e.norm() > 0.01) last_outside_s = r.t_s;
    }
    dhat_x.push_back(r.ctrl.disturbance_m_s2(0));
    t.push_back(r.t_s);
    if (r.ctrl.envelope_limited) limited_t.push_back(r.t_s);
  }
  Vec3<double> offset() const { return n > 0 ? Vec3<double>(mean / double(n)) : mean; }
  double rms() const { return n > 0 ? std::sqrt(sq / double(n)) : 0.0; }
  /// The mean attitude error (phi - phi_r, theta - theta_r, psi - psi_r) over [from, end] [rad].
  Vec3<double> attitude_offset() const {
    return n > 0 ? Vec3<double>(attitude_mean / double(n)) : attitude_mean;
  }
  /// The attitude estimate's standard deviation per axis over [from, end] [rad/s^2].
  Vec3<double> attitude_estimate_sd() const {
    if (n < 2) return Vec3<double>::Zero();
    const Vec3<double> m = estimate_sum / double(n);
    return (estimate_sq / double(n) - m.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  }
  /// The first time from which the x estimate stays within `tol` of `value` [s].
  double settled_s(double value, double tol) const {
    double since = -1.0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const bool in = std::abs(dhat_x[i] - value) <= tol;
      if (in && since < 0) since = t[i];
      if (!in) since = -1.0;
    }
    return since;
  }
  bool lost = false;
  Vec3<double> mean = Vec3<double>::Zero(), attitude_mean = Vec3<double>::Zero();
  /// The last tick's attitude estimate (ControllerOutput::disturbance_attitude_rad_s2).
  Vec3<double> attitude_estimate = Vec3<double>::Zero();
  Vec3<double> estimate_sum = Vec3<double>::Zero(), estimate_sq = Vec3<double>::Zero();
  double sq = 0.0, min_x = 1e9, last_outside_s = -1.0;
  long n = 0;
  std::vector<double> dhat_x, t;
  std::vector<double> limited_t;  ///< the ticks on which the MPC's move was on its bound [s]

 private:
  double from_, after_;
};

}  // namespace smcmpc::test
