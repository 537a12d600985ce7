/// @file
/// The outer loop of Fig. 2: the condensed, box-constrained linear MPC of the horizontal motion
/// (paper Sec. III-B, Eqs. (41)-(62)).
///
/// Model (Eqs. (41)-(45)): xi = [x, x_dot, y, y_dot], u = [u_x, u_y],
///   xi(k+1) = A_d xi(k) + B_d u(k),  B_d = (F_z dt / m) [0 0; 1 0; 0 0; 0 1],
/// with F_z = m g by default (ERRATA E7). Output y = C xi, C = I: position AND velocity are
/// tracked (ERRATA E11).
///
/// Prediction (Eqs. (46)-(54), ERRATA E3): Xi = F xi + H U, xi(k+N) = A_d^N xi + B_bar U, where
/// block (i, j) of H (0-based) is A_d^(i-1-j) B_d for i > j, else 0, and block j of B_bar is
/// A_d^(N-1-j) B_d.
///
/// Cost (Eqs. (55)-(61)), written as  min 0.5 U' H_qp U + g' U  s.t. u_l <= U <= u_m (Eq. (62)):
///   H_qp = 2 (H' Q_bar H + R_bar + B_bar' Q_f B_bar),
///   g    = 2 (H' Q_bar (F xi - Y_r) + B_bar' Q_f (A_d^N xi - y_r(k+N))),
/// with Q_f the stabilising DARE solution of Eq. (60) (minus sign, ERRATA E2).
///
/// Precomputation. B_d = c B_1 with c = F_z dt / m, so H and B_bar scale with c. Everything that
/// does not depend on c (A_d^i, H_1' Q_bar H_1, H_1' Q_bar F, H_1' Q_bar, B_bar_1) is built once.
/// For the model thrust (fixed by default) the QP Hessian (factorised inside BoxQp) and the two
/// gradient maps
///   g = G_xi xi + G_r [y_r(k+1); ...; y_r(k+N)]
/// are formed at construction, so a step costs two small matrix-vector products, one warm-started
/// box-QP solve and nothing else. The (4N x 2N) prediction matrix itself is not stored.
/// With ThrustModel::kScheduled, update_thrust() rebuilds only what depends on c: Q_f (one DARE
/// solve), H_qp (and its factorisation) and the gradient maps.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "smcmpc/box_qp.hpp"
#include "smcmpc/dare.hpp"
#include "smcmpc/dynamics.hpp"
#include "smcmpc/params.hpp"
#include "smcmpc/status.hpp"
#include "smcmpc/trajectory.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {

/// Which thrust the MPC's model B_d (Eq. (44)) holds (ERRATA E7).
enum class ThrustModel : std::uint8_t {
  kFixed = 0,     ///< a constant F_z (m g unless MpcOptions::model_thrust_N is set)
  kScheduled = 1  ///< the latest achieved thrust, clipped to a positive band (update_thrust())
};

/// Short stable name, for logs.
constexpr const char* to_string(ThrustModel m) noexcept {
  return m == ThrustModel::kFixed ? "fixed" : "scheduled";
}

/// Options of the outer loop beyond the paper's Table 2 settings (MpcSettings).
template <typename Scalar>
struct MpcOptions {
  ThrustModel thrust_model = ThrustModel::kFixed;
  /// Model thrust F_z [N] of B_d (Eq. (44)); 0 selects m g (ERRATA E7). With kScheduled it is
  /// the thrust used until the first update_thrust().
  Scalar model_thrust_N = Scalar(0);
  /// kScheduled: the achieved thrust is clipped to [band_min, band_max] * m g before it enters
  /// B_d, so B_d never changes sign or vanishes (ERRATA E7).
  Scalar thrust_band_min = Scalar(0.5);
  Scalar thrust_band_max = Scalar(1.5);
  /// kScheduled: the model is rebuilt only when the clipped thrust differs from the model
  /// thrust by more than this fraction (0: on every change).
  Scalar reschedule_rel_tol = Scalar(0.01);
  /// Cap on the box QP's subspace solves per step; 0 selects the solver's default (4 n + 20).
  int qp_max_iter = 0;
  /// Warm start the QP from the previous active set shifted by one step (the receding horizon's
  /// natural guess) instead of the unshifted previous set.
  bool shift_warm_start = true;
  /// DARE settings for Q_f (Eq. (60)).
  DareSettings dare{};

  /// Every invalid field, named `<prefix>.<field>`. Empty when valid.
  ConfigIssues check(const std::string& prefix = "mpc_options") const {
    ConfigIssues out;
    if (thrust_model != ThrustModel::kFixed && thrust_model != ThrustModel::kScheduled) {
      out.push_back({prefix + ".thrust_model", double(thrust_model), "unknown ThrustModel"});
    }
    detail::check_nonnegative(out, prefix + ".model_thrust_N", model_thrust_N);
    const bool lo = detail::check_finite(out, prefix + ".thrust_band_min", thrust_band_min);
    const bool hi = detail::check_finite(out, prefix + ".thrust_band_max", thrust_band_max);
    if (lo && !(value_of(thrust_band_min) > 0.0)) {
      out.push_back({prefix + ".thrust_band_min", value_of(thrust_band_min),
                     "must be > 0 (B_d must keep its sign, ERRATA E7)"});
    }
    if (lo && hi && !(value_of(thrust_band_min) <= value_of(thrust_band_max))) {
      out.push_back({prefix + ".thrust_band_max", value_of(thrust_band_max),
                     "must be >= " + prefix + ".thrust_band_min"});
    }
    detail::check_nonnegative(out, prefix + ".reschedule_rel_tol", reschedule_rel_tol);
    if (qp_max_iter < 0) {
      out.push_back({prefix + ".qp_max_iter", double(qp_max_iter), "must be >= 0"});
    }
    if (dare.max_iter < 1) {
      out.push_back({prefix + ".dare.max_iter", double(dare.max_iter), "must be >= 1"});
    }
    if (!(dare.tol >= 0.0)) out.push_back({prefix + ".dare.tol", dare.tol, "must be >= 0"});
    return out;
  }
};

/// The condensed MPC of Eqs. (41)-(62) with horizon N (prediction = control horizon).
template <typename Scalar, int N = 10>
class Mpc {
 public:
  static_assert(N >= 1, "horizon must be positive");
  static constexpr int kNx = 4;          ///< xi = [x, x_dot, y, y_dot], Eq. (43)
  static constexpr int kNu = 2;          ///< u = [u_x, u_y]
  static constexpr int kNz = kNu * N;    ///< size of U_xy, Eq. (48)
  static constexpr int kNxi = kNx * N;   ///< size of Xi, Eq. (47)
  static constexpr int kNref = kNx * N;  ///< references that enter g: y_r(k+1..k+N)
  static_assert(sizeof(Scalar) * kNz * kNref <= 131072,
                "the gradient map (2N x 4N) exceeds Eigen's fixed-size limit of 128 KiB: "
                "use a smaller horizon");

  using Xi = Vec4<Scalar>;
  using Input = Vec2<Scalar>;
  using InputSeq = Eigen::Matrix<Scalar, kNz, 1>;
  using Hessian = Eigen::Matrix<Scalar, kNz, kNz>;
  using StateMat = Mat4<Scalar>;
  using InputMat = Eigen::Matrix<Scalar, kNx, kNu>;
  /// Columns y_r(k), y_r(k+1), ..., y_r(k+N) (ERRATA E11), each [x_r, x_r_dot, y_r, y_r_dot].
  using ReferenceWindow = Eigen::Matrix<Scalar, kNx, N + 1>;
  using PredictionF = Eigen::Matrix<Scalar, kNxi, kNx>;      ///< F of Eq. (50)
  using PredictionH = Eigen::Matrix<Scalar, kNxi, kNz>;      ///< H of Eq. (51)
  using TerminalB = Eigen::Matrix<Scalar, kNx, kNz>;         ///< B_bar of Eq. (53)
  using GradientXiMap = Eigen::Matrix<Scalar, kNz, kNx>;     ///< G_xi
  using GradientRefMap = Eigen::Matrix<Scalar, kNz, kNref>;  ///< G_r
  using Qp = BoxQp<Scalar, kNz>;

  /// Validates quad, settings (settings.horizon must equal N) and options, solves Eq. (60) for
  /// Q_f and builds the QP. Throws ConfigError naming the bad field.
  Mpc(const QuadParams<Scalar>& quad, const MpcSettings<Scalar>& settings,
      const MpcOptions<Scalar>& options = MpcOptions<Scalar>{})
      : quad_(quad), settings_(settings), options_(options), qp_(qp_settings(options)) {
    ConfigIssues issues = check_inputs(quad, settings, options, "");
    throw_if_invalid(issues);
    precompute_constant();
    const Status st = rebuild(initial_thrust());
    if (st != Status::kOk) throw_if_invalid({model_issue(st, "")});
    reset();
  }

  /// Every problem with this configuration, including a failed DARE (Eq. (60)) or QP Hessian;
  /// fields are named `<prefix>quad.*`, `<prefix>mpc.*`, `<prefix>mpc_options.*`. Empty when a
  /// Mpc can be built from it. Allocates (construction time only).
  static ConfigIssues check(const QuadParams<Scalar>& quad, const MpcSettings<Scalar>& settings,
                            const MpcOptions<Scalar>& options = MpcOptions<Scalar>{},
                            const std::string& prefix = "") {
    ConfigIssues issues = check_inputs(quad, settings, options, prefix);
    if (!issues.empty()) return issues;
    const Scalar F =
        value_of(options.model_thrust_N) > 0.0 ? options.model_thrust_N : quad.hover_thrust_N();
    const StateMat A = make_A(settings.dt_s);
    const InputMat B = make_B1() * (F * settings.dt_s / quad.mass_kg);
    const auto dare = solve_dare<Scalar, kNx, kNu>(A, B, settings.Q, settings.R, options.dare);
    if (dare.status != Status::kOk) issues.push_back(model_issue(dare.status, prefix));
    return issues;
  }

  // ---------------------------------------------------------------- real-time interface

  /// Eq. (43): xi = [x, x_dot, y, y_dot] from the 12-state.
  static Xi xi_from_state(const State<Scalar>& x) noexcept {
    using namespace state_index;
    return Xi(x(kX), x(kXd), x(kY), x(kYd));
  }

  /// ERRATA E11: column i of `out` is [x_r, x_r_dot, y_r, y_r_dot] at t + i dt, i = 0..N (the
  /// last column is y_r(k+N)). Returns kTrajectoryNonFinite (with `out` partly written) if the
  /// trajectory gives NaN/Inf. No allocation.
  static Status sample_reference(const Trajectory<Scalar>& traj, const Scalar& t_s,
                                 const Scalar& dt_s, ReferenceWindow& out) noexcept {
    TrajectoryPoint<Scalar> p;
    for (int i = 0; i <= N; ++i) {
      traj.evaluate(t_s + Scalar(i) * dt_s, p);
      out.col(i) << p.pos_m(0), p.vel_m_s(0), p.pos_m(1), p.vel_m_s(1);
    }
    return all_finite(out) ? Status::kOk : Status::kTrajectoryNonFinite;
  }

  /// Samples the window from `traj` at t_s (ERRATA E11) into the held reference. On NaN/Inf the
  /// last good window is kept and kTrajectoryNonFinite returned.
  Status update_reference(const Trajectory<Scalar>& traj, const Scalar& t_s) noexcept {
    const Status st = sample_reference(traj, t_s, settings_.dt_s, scratch_);
    if (st != Status::kOk) return st;
    reference_ = scratch_;
    has_reference_ = true;
    return Status::kOk;
  }

  /// Sets the held reference window directly. kTrajectoryNonFinite (window kept) on NaN/Inf.
  Status set_reference(const ReferenceWindow& yr) noexcept {
    if (!all_finite(yr)) return Status::kTrajectoryNonFinite;
    reference_ = yr;
    has_reference_ = true;
    return Status::kOk;
  }

  /// One MPC step on the held reference window: gradient, box QP (Eq. (62)), first move.
  Status step(const Xi& xi, Input& u) noexcept { return solve(xi, reference_, u); }

  /// One MPC step on the window `yr`. Non-finite xi (kNonFiniteInput) or yr
  /// (kTrajectoryNonFinite) hold the last applied u. A QP that stops at its iteration cap
  /// (kQpMaxIterations) still gives its best feasible iterate. `u` is always finite and inside
  /// [u_l, u_m].
  Status step(const Xi& xi, const ReferenceWindow& yr, Input& u) noexcept {
    return solve(xi, yr, u);
  }

  /// kScheduled only: the latest achieved thrust [N]. It is clipped to the band and, if it
  /// differs from the model thrust by more than reschedule_rel_tol, Q_f (Eq. (60)), the QP
  /// Hessian and the gradient maps are rebuilt. With kFixed this does nothing and returns kOk.
  /// Non-finite thrust: kNonFiniteInput, model kept. A failed rebuild keeps the old model.
  Status update_thrust(const Scalar& achieved_thrust_N) noexcept {
    if (options_.thrust_model != ThrustModel::kScheduled) return Status::kOk;
    if (!is_finite(achieved_thrust_N)) return Status::kNonFiniteInput;
    const Scalar mg = quad_.hover_thrust_N();
    Scalar F = achieved_thrust_N;
    const Scalar lo = options_.thrust_band_min * mg, hi = options_.thrust_band_max * mg;
    if (value_of(F) < value_of(lo)) F = lo;  // ERRATA E7: positive band
    if (value_of(F) > value_of(hi)) F = hi;
    using std::abs;
    if (value_of(abs(F - model_thrust_N_)) <=
        value_of(options_.reschedule_rel_tol * model_thrust_N_)) {
      return Status::kOk;  // close enough: keep the model
    }
    return rebuild(F);
  }

  /// Forgets the warm start and the last move (u = 0); keeps model and reference.
  void reset() noexcept {
    qp_.reset_warm_start();
    U_.setZero();
    u_last_.setZero();
    grad_.setZero();
    qp_iterations_ = 0;
    kkt_residual_ = Scalar(0);
  }

  // ---------------------------------------------------------------- inspection

  /// Eq. (44) with the current model thrust.
  const StateMat& A_d() const noexcept { return A_; }
  const InputMat& B_d() const noexcept { return B_; }
  /// Q_f = P of Eq. (60) (ERRATA E2) for the current model thrust.
  const StateMat& Q_f() const noexcept { return Qf_; }
  /// The infinite-horizon LQR gain K = (R + B'PB)^-1 B'PA from the DARE.
  const Eigen::Matrix<Scalar, kNu, kNx>& lqr_gain() const noexcept { return K_; }
  /// The QP Hessian 2 (H'Q_bar H + R_bar + B_bar' Q_f B_bar) (Eq. (61)).
  const Hessian& hessian() const noexcept { return Hqp_; }
  /// The gradient maps: g = G_xi xi + G_r [y_r(k+1); ...; y_r(k+N)].
  const GradientXiMap& gradient_xi_map() const noexcept { return Gxi_; }
  const GradientRefMap& gradient_ref_map() const noexcept { return Gr_; }
  /// g of the last step.
  const InputSeq& gradient() const noexcept { return grad_; }
  /// U of the last step (the whole planned sequence u(k), ..., u(k+N-1)).
  const InputSeq& solution() const noexcept { return U_; }
  /// The held reference window (update_reference / set_reference).
  const ReferenceWindow& reference() const noexcept { return reference_; }
  bool has_reference() const noexcept { return has_reference_; }
  /// The last applied first move u(k).
  const Input& last_input() const noexcept { return u_last_; }
  int qp_iterations() const noexcept { return qp_iterations_; }
  const Scalar& kkt_residual() const noexcept { return kkt_residual_; }
  /// F_z [N] in B_d now; c = F_z dt / m.
  const Scalar& model_thrust_N() const noexcept { return model_thrust_N_; }
  const Scalar& thrust_factor() const noexcept { return c_; }
  /// Number of model rebuilds (1 after construction; + each rescheduling).
  int rebuild_count() const noexcept { return rebuilds_; }
  const QuadParams<Scalar>& params() const noexcept { return quad_; }
  const MpcSettings<Scalar>& settings() const noexcept { return settings_; }
  const MpcOptions<Scalar>& options() const noexcept { return options_; }
  const Qp& qp() const noexcept { return qp_; }

  /// g = G_xi xi + G_r [y_r(k+1); ...; y_r(k+N)] for any (xi, window), without solving.
  void gradient(const Xi& xi, const ReferenceWindow& yr, InputSeq& g) const noexcept {
    g.noalias() = Gxi_ * xi;
    g.noalias() += Gr_ * Eigen::Map<const Eigen::Matrix<Scalar, kNref, 1>>(yr.data() + kNx);
  }

  // ---------------------------------------------------------------- building blocks

  /// Eq. (44): A_d for the sample time dt [s].
  static StateMat make_A(const Scalar& dt_s) {
    StateMat A;
    // clang-format off
    A << Scalar(1), dt_s,      Scalar(0), Scalar(0),   // Eq. (44)
         Scalar(0), Scalar(1), Scalar(0), Scalar(0),
         Scalar(0), Scalar(0), Scalar(1), dt_s,
         Scalar(0), Scalar(0), Scalar(0), Scalar(1);
    // clang-format on
    return A;
  }
  /// B_d of Eq. (44) divided by c = F_z dt / m.
  static InputMat make_B1() {
    InputMat B;
    // clang-format off
    B << Scalar(0), Scalar(0),   // Eq. (44) / c
         Scalar(1), Scalar(0),
         Scalar(0), Scalar(0),
         Scalar(0), Scalar(1);
    // clang-format on
    return B;
  }

  /// Eqs. (50), (51) (ERRATA E3) and (53): F, H, B_bar and A_d^N from A_d and B_d.
  static void build_prediction(const StateMat& A, const InputMat& B, PredictionF& F, PredictionH& H,
                               TerminalB& Bbar, StateMat& AN) {
    // AkB[i] = A_d^i B_d, i = 0..N-1.
    Eigen::Matrix<Scalar, kNx, kNz> AkB;
    StateMat Ak = StateMat::Identity();
    for (int i = 0; i < N; ++i) {
      F.template block<kNx, kNx>(kNx * i, 0) = Ak;                  // Eq. (50): A_d^i
      AkB.template block<kNx, kNu>(0, kNu * i).noalias() = Ak * B;  // A_d^i B_d
      const StateMat next = Ak * A;
      Ak = next;
    }
    AN = Ak;  // Eq. (53): A_d^N
    H.setZero();
    for (int i = 1; i < N; ++i) {
      for (int j = 0; j < i; ++j) {  // Eq. (51), ERRATA E3: block (i, j) = A_d^(i-1-j) B_d
        H.template block<kNx, kNu>(kNx * i, kNu * j) =
            AkB.template block<kNx, kNu>(0, kNu * (i - 1 - j));
      }
    }
    for (int j = 0; j < N; ++j) {  // Eq. (53): block j of B_bar = A_d^(N-1-j) B_d
      Bbar.template block<kNx, kNu>(0, kNu * j) =
          AkB.template block<kNx, kNu>(0, kNu * (N - 1 - j));
    }
  }

 private:
  static typename Qp::Settings qp_settings(const MpcOptions<Scalar>& o) {
    typename Qp::Settings s;
    if (o.qp_max_iter > 0) s.max_iter = o.qp_max_iter;
    return s;
  }

  static ConfigIssues check_inputs(const QuadParams<Scalar>& quad,
                                   const MpcSettings<Scalar>& settings,
                                   const MpcOptions<Scalar>& options, const std::string& prefix) {
    ConfigIssues issues = quad.check(prefix + "quad");
    ConfigIssues s = settings.check(prefix + "mpc");
    ConfigIssues o = options.check(prefix + "mpc_options");
    issues.insert(issues.end(), s.begin(), s.end());
    issues.insert(issues.end(), o.begin(), o.end());
    if (settings.horizon != N) {
      issues.push_back({prefix + "mpc.horizon", double(settings.horizon),
                        "must equal the compiled horizon N = " + std::to_string(N) +
                            " (use Mpc<Scalar, " + std::to_string(settings.horizon) + ">)"});
    }
    return issues;
  }

  static ConfigIssue model_issue(Status st, const std::string& prefix) {
    return {prefix + "mpc.Q", double(static_cast<int>(st)),
            std::string("the terminal weight Q_f (DARE, Eq. (60)) or the QP Hessian could not be "
                        "built: ") +
                to_string(st) + " (value = status code)"};
  }

  Scalar initial_thrust() const {
    return value_of(options_.model_thrust_N) > 0.0 ? options_.model_thrust_N
                                                   : quad_.hover_thrust_N();  // ERRATA E7
  }

  /// The parts that do not depend on the thrust (built once).
  void precompute_constant() {
    A_ = make_A(settings_.dt_s);
    PredictionF F;
    PredictionH H1;
    build_prediction(A_, make_B1(), F, H1, Bbar1_, AN_);
    // H_1' Q_bar, block column i = (block row i of H_1)' Q (Eq. (57): Q_bar = diag(Q)).
    Eigen::Matrix<Scalar, kNz, kNxi> HtQ;
    for (int i = 0; i < N; ++i) {
      HtQ.template block<kNz, kNx>(0, kNx * i).noalias() =
          H1.template block<kNx, kNz>(kNx * i, 0).transpose() * settings_.Q;
    }
    HtQH1_.noalias() = HtQ * H1;  // H_1' Q_bar H_1
    HtQF1_.noalias() = HtQ * F;   // H_1' Q_bar F
    // Block row 0 of H is zero (Xi starts at xi(k), ERRATA E11), so y_r(k) does not enter g.
    HtQ1r_ = HtQ.template rightCols<kNref - kNx>();
    Rbar_.setZero();
    for (int i = 0; i < N; ++i) {
      Rbar_.template block<kNu, kNu>(kNu * i, kNu * i) = settings_.R;  // Eq. (58)
    }
    lower_.setConstant(settings_.u_min);  // Eq. (62)
    upper_.setConstant(settings_.u_max);
  }

  /// Everything that depends on F_z: B_d, Q_f (Eq. (60)), the QP Hessian and the gradient maps.
  /// Keeps the old model and returns the status if the DARE or the factorisation fails.
  Status rebuild(const Scalar& thrust_N) noexcept {
    const Scalar c = thrust_N * settings_.dt_s / quad_.mass_kg;  // Eq. (44): F_z dt / m
    const InputMat B = make_B1() * c;
    const auto dare = solve_dare<Scalar, kNx, kNu>(A_, B, settings_.Q, settings_.R, options_.dare);
    if (dare.status != Status::kOk) return dare.status;
    // Eq. (61): H_qp = 2 (c^2 H_1'Q_bar H_1 + R_bar + c^2 B_bar_1' Q_f B_bar_1)
    Eigen::Matrix<Scalar, kNx, kNz> PB;
    PB.noalias() = dare.P * Bbar1_;
    Hessian Hn = Rbar_;
    Hn.noalias() += (c * c) * HtQH1_;
    Hn.noalias() += (c * c) * (Bbar1_.transpose() * PB);
    Hn *= Scalar(2);
    const Status hs = qp_.set_hessian(Hn);
    if (hs != Status::kOk) {
      (void)qp_.set_hessian(Hqp_);  // restore the previous factorisation
      return hs;
    }
    Hqp_ = Hn;
    // Eq. (61): g = 2c (H_1'Q_bar F + B_bar_1' Q_f A_d^N) xi
    //              - 2c [H_1'Q_bar (blocks 1..N-1) | B_bar_1' Q_f] [y_r(k+1); ...; y_r(k+N)]
    Gxi_ = HtQF1_;
    Gxi_.noalias() += PB.transpose() * AN_;
    Gxi_ *= Scalar(2) * c;
    Gr_.template leftCols<kNref - kNx>() = (Scalar(-2) * c) * HtQ1r_;
    Gr_.template rightCols<kNx>() = (Scalar(-2) * c) * PB.transpose();
    B_ = B;
    Qf_ = dare.P;
    K_ = dare.K;
    c_ = c;
    model_thrust_N_ = thrust_N;
    ++rebuilds_;
    return Status::kOk;
  }

  Status solve(const Xi& xi, const ReferenceWindow& yr, Input& u) noexcept {
    if (!all_finite(xi)) {
      u = u_last_;
      return Status::kNonFiniteInput;
    }
    if (!all_finite(yr)) {
      u = u_last_;
      return Status::kTrajectoryNonFinite;
    }
    gradient(xi, yr, grad_);  // Eq. (61), linear term
    if (options_.shift_warm_start) shift_active_set();
    const typename Qp::Result r = qp_.solve(grad_, lower_, upper_, U_);  // Eq. (62)
    qp_iterations_ = r.iterations;
    kkt_residual_ = r.kkt_residual;
    if (r.status != Status::kOk && r.status != Status::kQpMaxIterations) {
      qp_.reset_warm_start();
      u = u_last_;
      return r.status;
    }
    for (int i = 0; i < kNu; ++i) {  // the solver guarantees the box; keep it exact anyway
      Scalar v = U_(i);
      if (value_of(v) < value_of(settings_.u_min)) v = settings_.u_min;
      if (value_of(v) > value_of(settings_.u_max)) v = settings_.u_max;
      u(i) = v;
    }
    u_last_ = u;
    return r.status;
  }

  /// Receding-horizon warm start: the active set of u(k+1..k+N-1) becomes that of u(k..k+N-2);
  /// the last step repeats.
  void shift_active_set() noexcept {
    typename Qp::ActiveSet a = qp_.active_set();
    for (int i = 0; i + kNu < kNz; ++i) a(i) = a(i + kNu);
    qp_.set_active_set(a);
  }

  QuadParams<Scalar> quad_;
  MpcSettings<Scalar> settings_;
  MpcOptions<Scalar> options_;
  Qp qp_;
  // Constant (built once).
  StateMat A_, AN_;
  TerminalB Bbar1_;
  Hessian HtQH1_, Rbar_;
  GradientXiMap HtQF1_;
  Eigen::Matrix<Scalar, kNz, kNref - kNx> HtQ1r_;
  InputSeq lower_, upper_;
  // Depend on the model thrust.
  InputMat B_;
  StateMat Qf_;
  Eigen::Matrix<Scalar, kNu, kNx> K_;
  Hessian Hqp_ = Hessian::Identity();
  GradientXiMap Gxi_;
  GradientRefMap Gr_;
  Scalar c_ = Scalar(0), model_thrust_N_ = Scalar(0);
  int rebuilds_ = 0;
  // Workspace and warm start.
  InputSeq grad_, U_;
  Input u_last_ = Input::Zero();
  ReferenceWindow reference_ = ReferenceWindow::Zero(), scratch_ = ReferenceWindow::Zero();
  bool has_reference_ = false;
  int qp_iterations_ = 0;
  Scalar kkt_residual_ = Scalar(0);
};

using MpcD = Mpc<double, 10>;
using MpcF = Mpc<float, 10>;

#ifdef SMCMPC_EXTERN_TEMPLATES
// Opt-in compile-time saver: a project that instantiates these once in one source file
// (`template class smcmpc::Mpc<double, 10>;`, see src/instances.cpp) can define
// SMCMPC_EXTERN_TEMPLATES elsewhere, so that other files do not instantiate them again.
extern template class Mpc<double, 10>;
#endif

}  // namespace smcmpc
