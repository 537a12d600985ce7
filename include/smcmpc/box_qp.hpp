/// @file
/// Exact, allocation-free solver for the box-constrained QP of the MPC (paper Sec. III-B,
/// Eqs. (61)-(62)):  min 0.5 U'HU + g'U  s.t.  lower <= U <= upper,  H symmetric positive definite.
///
/// Method (see docs/solvers.md): a primal active-set method on the box that ends at the exact
/// optimum (every free variable stationary, every bound multiplier of the right sign).
/// - Warm start: the first subspace minimiser uses the previous active set; its projection onto
///   the box is the (feasible) starting point, and the clamped variables join the working set.
/// - Subspace solves pick the cheaper of two exact formulas: the free block H_FF (factorised
///   afresh, size |F|) or the Schur complement of the active block of H^-1 (size |W|), whose
///   columns come from the stored Cholesky factor of H and are cached for as long as H is
///   unchanged.
/// - Decoupled H: when H(even, odd) = 0 exactly (the paper's MPC: u_x and u_y do not interact),
///   set_hessian() detects it and solves two independent n/2 problems.
/// Only the lower triangle of H (i >= j) is used; the whole matrix is checked for NaN/Inf.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "smcmpc/status.hpp"
#include "smcmpc/types.hpp"

namespace smcmpc {
namespace detail {

/// Fast allFinite for plain floating-point matrices, value-wise for AutoDiff.
template <typename Derived>
bool all_finite_fast(const Eigen::MatrixBase<Derived>& m) {
  if constexpr (std::is_floating_point_v<typename Derived::Scalar>) {
    return m.allFinite();
  } else {
    return all_finite(m);
  }
}

/// One box QP of fixed size m: the Hessian, its Cholesky factor and the active-set iteration.
template <typename S, int m>
class BoxQpCore {
 public:
  using Vec = Eigen::Matrix<S, m, 1>;
  using Mat = Eigen::Matrix<S, m, m>;
  /// Per-variable state in the working set.
  enum : std::int8_t { kFree = 0, kLower = -1, kUpper = 1, kFixed = 2 };

  /// The Hessian buffer; fill it (fully symmetric), then call factorize().
  Mat& hessian() noexcept { return H_; }
  const Mat& hessian() const noexcept { return H_; }

  /// Cholesky factor H = R'R (upper R). kQpNotPositiveDefinite if a pivot is not clearly > 0.
  Status factorize() noexcept {
    inv_cached_.fill(false);
    R_ = H_;
    S dmax(0);
    for (int i = 0; i < m; ++i) dmax = std::max(dmax, abs_(H_(i, i)));
    h_scale_ = dmax;
    const S tiny = S(m) * Eigen::NumTraits<S>::epsilon() * dmax;
    status_ = chol_upper(R_, rinv_, m, tiny) ? Status::kOk : Status::kQpNotPositiveDefinite;
    return status_;
  }

  Status status() const noexcept { return status_; }

  /// Solves with bounds already validated (l <= u, no NaN, l < +inf, u > -inf) and finite g.
  /// `state` holds the warm-start working set on entry (kLower/kUpper/other) and the final one
  /// on exit. x is written feasible. Returns the number of subspace solves in `iterations`.
  Status solve(const Vec& g, const Vec& l, const Vec& u, Vec& x, std::array<std::int8_t, m>& state,
               int max_iter, int& iterations, S& kkt) noexcept {
    using std::abs;
    iterations = 0;
    const S eps = Eigen::NumTraits<S>::epsilon();
    // Working set from the warm start: keep only the bounds that exist.
    for (int i = 0; i < m; ++i) {
      const bool lf = is_finite(l(i)), uf = is_finite(u(i));
      if (lf && uf && l(i) == u(i)) {
        state[i] = kFixed;
      } else if (state[i] == kLower && lf) {
        state[i] = kLower;
      } else if (state[i] == kUpper && uf) {
        state[i] = kUpper;
      } else {
        state[i] = kFree;
      }
    }
    x0_valid_ = false;
    Status st = Status::kQpMaxIterations;
    bool first = true;
    const int cap = max_iter < 1 ? 1 : max_iter;  // x is written by the first pass
    while (iterations < cap) {
      ++iterations;
      subspace_minimizer(g, l, u, state, xs_);  // x* on the current working set
      if (first) {
        // Projection warm start: any feasible point is a valid start of the primal method.
        first = false;
        for (int i = 0; i < m; ++i) {
          if (state[i] != kFree) {
            x(i) = xs_(i);
          } else if (xs_(i) < l(i)) {
            x(i) = l(i);
            state[i] = kLower;
          } else if (xs_(i) > u(i)) {
            x(i) = u(i);
            state[i] = kUpper;
          } else {
            x(i) = xs_(i);
          }
        }
        bool any_clamped = false;
        for (int i = 0; i < m; ++i) any_clamped |= (state[i] != kFree && xs_(i) != x(i));
        if (any_clamped) continue;  // re-solve on the enlarged working set
      } else {
        // Ratio test along x* - x over the free variables.
        S alpha(1);
        int block = -1;
        std::int8_t block_side = kFree;
        for (int i = 0; i < m; ++i) {
          if (state[i] != kFree) continue;
          const S ftol_l = S(8) * eps * (S(1) + abs(l(i)));
          const S ftol_u = S(8) * eps * (S(1) + abs(u(i)));
          if (xs_(i) < l(i) - ftol_l) {
            const S a = (l(i) - x(i)) / (xs_(i) - x(i));
            if (a < alpha) alpha = a, block = i, block_side = kLower;
          } else if (xs_(i) > u(i) + ftol_u) {
            const S a = (u(i) - x(i)) / (xs_(i) - x(i));
            if (a < alpha) alpha = a, block = i, block_side = kUpper;
          }
        }
        if (block >= 0) {
          if (alpha < S(0)) alpha = S(0);
          for (int i = 0; i < m; ++i) {
            if (state[i] == kFree) x(i) += alpha * (xs_(i) - x(i));
          }
          state[block] = block_side;
          x(block) = block_side == kLower ? l(block) : u(block);
          clamp_free(l, u, state, x);
          continue;
        }
        x = xs_;
        clamp_free(l, u, state, x);
      }
      // x is the minimiser on the working set: check the bound multipliers.
      grad_.noalias() = H_ * x;
      grad_ += g;
      const S tol = mult_tol(g, x);
      int worst = -1;
      S worst_v = tol;
      for (int i = 0; i < m; ++i) {
        S v(0);
        if (state[i] == kLower) {
          v = -grad_(i);
        } else if (state[i] == kUpper) {
          v = grad_(i);
        } else {
          continue;
        }
        if (v > worst_v) worst_v = v, worst = i;
      }
      if (worst < 0) {
        st = Status::kOk;
        break;
      }
      state[worst] = kFree;  // release the most violated bound
    }
    if (st != Status::kOk) {
      grad_.noalias() = H_ * x;
      grad_ += g;
    }
    kkt = S(0);
    for (int i = 0; i < m; ++i) {
      S r(0);
      if (state[i] == kFree) {
        r = abs(grad_(i));
      } else if (state[i] == kLower) {
        r = std::max(S(0), S(-grad_(i)));
      } else if (state[i] == kUpper) {
        r = std::max(S(0), S(grad_(i)));
      }
      if (r > kkt) kkt = r;
    }
    return st;
  }

 private:
  static S abs_(const S& v) {
    using std::abs;
    return abs(v);
  }

  /// In-place Cholesky of the leading k x k block of A (upper triangle read and written):
  /// A = R'R, rinv = 1 ./ diag(R). False if a pivot is <= tiny.
  static bool chol_upper(Mat& A, Vec& rinv, int k, const S& tiny) noexcept {
    using std::sqrt;
    for (int j = 0; j < k; ++j) {
      for (int i = 0; i < j; ++i) {
        S s = A(i, j);
        for (int p = 0; p < i; ++p) s -= A(p, i) * A(p, j);
        A(i, j) = s * rinv(i);
      }
      S d = A(j, j);
      for (int p = 0; p < j; ++p) d -= A(p, j) * A(p, j);
      if (!(d > tiny)) return false;
      A(j, j) = sqrt(d);
      rinv(j) = S(1) / A(j, j);
    }
    return true;
  }

  /// Solves R'R z = b in place for the leading k x k block.
  static void chol_solve(const Mat& A, const Vec& rinv, int k, Vec& b) noexcept {
    for (int j = 0; j < k; ++j) {
      S s = b(j);
      for (int p = 0; p < j; ++p) s -= A(p, j) * b(p);
      b(j) = s * rinv(j);
    }
    for (int j = k - 1; j >= 0; --j) {
      b(j) *= rinv(j);
      const S bj = b(j);
      for (int p = 0; p < j; ++p) b(p) -= A(p, j) * bj;
    }
  }

  /// Column j of H^-1, from the stored factor; cached while H is unchanged.
  const S* inv_col(int j) noexcept {
    if (!inv_cached_[j]) {
      tmp_.setZero();
      tmp_(j) = S(1);
      chol_solve(R_, rinv_, m, tmp_);
      Hinv_.col(j) = tmp_;
      inv_cached_[j] = true;
    }
    return Hinv_.col(j).data();
  }

  /// Unconstrained minimiser -H^-1 g (once per solve).
  void ensure_x0(const Vec& g) noexcept {
    if (x0_valid_) return;
    x0_ = -g;
    chol_solve(R_, rinv_, m, x0_);
    x0_valid_ = true;
  }

  static S bound_of(const Vec& l, const Vec& u, std::int8_t s, int i) {
    return s == kUpper ? u(i) : l(i);
  }

  /// x* = argmin 0.5 x'Hx + g'x s.t. x_W = bound_W (W = variables not kFree).
  void subspace_minimizer(const Vec& g, const Vec& l, const Vec& u,
                          const std::array<std::int8_t, m>& state, Vec& xs) noexcept {
    int nw = 0, nf = 0, uncached = 0;
    for (int i = 0; i < m; ++i) {
      if (state[i] == kFree) {
        fidx_[nf++] = i;
      } else {
        widx_[nw++] = i;
        uncached += inv_cached_[i] ? 0 : 1;
      }
    }
    if (nw == 0) {
      ensure_x0(g);
      xs = x0_;
      return;
    }
    // Cost estimates (multiply-adds) of the two exact formulas.
    const int cost_free = nf * nf * nf / 6 + nf * nf + nf * nw;
    const int cost_dual =
        uncached * m * m + (x0_valid_ ? 0 : m * m) + nw * nw * nw / 6 + nw * nw + nw * m;
    if (cost_free <= cost_dual) {
      // Free block: H_FF x_F = -(g_F + H_FW b_W).
      for (int b = 0; b < nf; ++b) {
        const int jb = fidx_[b];
        for (int a = 0; a <= b; ++a) W_(a, b) = H_(fidx_[a], jb);
        S r = -g(jb);
        for (int c = 0; c < nw; ++c) {
          const int w = widx_[c];
          r -= H_(jb, w) * bound_of(l, u, state[w], w);
        }
        rhs_(b) = r;
      }
      if (!chol_upper(W_, winv_, nf, S(0))) {  // cannot happen for PD H; stay finite
        for (int b = 0; b < nf; ++b) rhs_(b) = S(0), winv_(b) = S(0);
      }
      chol_solve(W_, winv_, nf, rhs_);
      for (int c = 0; c < nw; ++c) xs(widx_[c]) = bound_of(l, u, state[widx_[c]], widx_[c]);
      for (int b = 0; b < nf; ++b) xs(fidx_[b]) = rhs_(b);
    } else {
      // Active block of H^-1: x = x0 - Hinv(:,W) mu with Hinv_WW mu = x0_W - b_W.
      ensure_x0(g);
      for (int b = 0; b < nw; ++b) {
        const S* col = inv_col(widx_[b]);
        for (int a = 0; a <= b; ++a) W_(a, b) = col[widx_[a]];
        const int w = widx_[b];
        rhs_(b) = x0_(w) - bound_of(l, u, state[w], w);
      }
      if (!chol_upper(W_, winv_, nw, S(0))) {
        for (int b = 0; b < nw; ++b) rhs_(b) = S(0), winv_(b) = S(0);
      }
      chol_solve(W_, winv_, nw, rhs_);
      xs = x0_;
      for (int b = 0; b < nw; ++b) {
        const S* col = Hinv_.col(widx_[b]).data();
        const S mu = rhs_(b);
        for (int i = 0; i < m; ++i) xs(i) -= col[i] * mu;
      }
      for (int c = 0; c < nw; ++c) xs(widx_[c]) = bound_of(l, u, state[widx_[c]], widx_[c]);
    }
  }

  static void clamp_free(const Vec& l, const Vec& u, const std::array<std::int8_t, m>& state,
                         Vec& x) noexcept {
    for (int i = 0; i < m; ++i) {
      if (state[i] != kFree) continue;
      if (x(i) < l(i)) x(i) = l(i);
      if (x(i) > u(i)) x(i) = u(i);
    }
  }

  /// Multiplier tolerance: a few ulps of the gradient's size.
  S mult_tol(const Vec& g, const Vec& x) const noexcept {
    S gmax(0), xmax(0);
    for (int i = 0; i < m; ++i) {
      gmax = std::max(gmax, abs_(g(i)));
      xmax = std::max(xmax, abs_(x(i)));
    }
    return S(4 * m) * Eigen::NumTraits<S>::epsilon() * (gmax + h_scale_ * xmax);
  }

  Mat H_ = Mat::Identity();
  Mat R_ = Mat::Identity();
  Vec rinv_ = Vec::Ones();
  Mat Hinv_ = Mat::Zero();
  std::array<bool, m> inv_cached_{};
  Mat W_ = Mat::Zero();  // reduced system factor
  Vec winv_ = Vec::Zero();
  Vec rhs_ = Vec::Zero();
  Vec x0_ = Vec::Zero();
  Vec xs_ = Vec::Zero();
  Vec grad_ = Vec::Zero();
  Vec tmp_ = Vec::Zero();
  std::array<int, m> fidx_{}, widx_{};
  S h_scale_ = S(1);
  bool x0_valid_ = false;
  Status status_ = Status::kInvalidArgument;
};

}  // namespace detail

/// Box-constrained QP of fixed size n (Eq. (62) with the cost of Eq. (61)). Not thread-safe; one
/// object per controller. Memory: a few n x n matrices (fixed size, no heap).
template <typename S, int n>
class BoxQp {
  static_assert(n >= 1, "BoxQp needs n >= 1");
  static constexpr int kHalf = (n % 2 == 0 && n >= 2) ? n / 2 : 1;

 public:
  using Vec = Eigen::Matrix<S, n, 1>;
  using Mat = Eigen::Matrix<S, n, n>;
  /// Active flag per variable: -1 at the lower bound, +1 at the upper bound, 0 free.
  using ActiveSet = Eigen::Matrix<int, n, 1>;

  struct Settings {
    int max_iter = 4 * n + 20;       ///< cap on subspace solves per solve() (per half if split)
    bool exploit_decoupling = true;  ///< split into two n/2 problems when H(even, odd) = 0
  };
  struct Result {
    Status status;   ///< kOk, kQpMaxIterations, kQpNotPositiveDefinite, kNonFiniteInput,
                     ///< kQpInfeasibleBounds, kInvalidArgument (no Hessian set yet)
    int iterations;  ///< subspace solves (sum over both halves when split)
    S kkt_residual;  ///< max over i of |grad_i| (free) or the wrong-sign part of grad_i (bound)
  };

  explicit BoxQp(const Settings& settings = {}) : settings_(settings) { reset_warm_start(); }

  /// Stores and factorises H (SPD; the lower triangle is used). Call only when H changes; solve()
  /// reuses the factorisation (ERRATA E7 case). kQpNotPositiveDefinite / kNonFiniteInput on a bad
  /// H (then solve() returns that status too). Keeps the warm-start active set.
  Status set_hessian(const Mat& H) noexcept {
    if (!detail::all_finite_fast(H)) return hess_status_ = Status::kNonFiniteInput;
    bool split = settings_.exploit_decoupling && n % 2 == 0 && n >= 2;
    if (split) {
      for (int j = 0; j < n && split; ++j) {
        for (int i = (j + 1) % 2; i < n; i += 2) {
          if (H(i, j) != S(0)) {
            split = false;
            break;
          }
        }
      }
    }
    split_ = split;
    if (split_) {
      Status st = Status::kOk;
      for (int p = 0; p < 2; ++p) {
        auto& Hc = half_[p].hessian();
        for (int b = 0; b < kHalf; ++b) {
          for (int a = b; a < kHalf; ++a) {
            Hc(a, b) = H(2 * a + p, 2 * b + p);
            Hc(b, a) = Hc(a, b);
          }
        }
        const Status s = half_[p].factorize();
        if (s != Status::kOk) st = s;
      }
      return hess_status_ = st;
    }
    auto& Hf = full_.hessian();
    for (int b = 0; b < n; ++b) {
      for (int a = b; a < n; ++a) {
        Hf(a, b) = H(a, b);
        Hf(b, a) = H(a, b);
      }
    }
    return hess_status_ = full_.factorize();
  }

  /// min 0.5 U'HU + g'U s.t. lower <= U <= upper (entries may be +-inf). Warm-starts from the
  /// previous active set. Always writes a finite U; it respects the bounds unless l > u.
  Result solve(const Vec& g, const Vec& lower, const Vec& upper, Vec& U) noexcept {
    Result res{Status::kOk, 0, S(0)};
    // Bounds: NaN -> non-finite; l > u, l = +inf or u = -inf -> infeasible.
    bool nan_bound = false, infeasible = false;
    const S inf = std::numeric_limits<S>::infinity();
    for (int i = 0; i < n; ++i) {
      const double lo = value_of(lower(i)), hi = value_of(upper(i));
      if (std::isnan(lo) || std::isnan(hi)) {
        nan_bound = true;
      } else if (lo > hi || lo == value_of(inf) || hi == -value_of(inf)) {
        infeasible = true;
      }
    }
    if (nan_bound || !detail::all_finite_fast(g)) {
      res.status = Status::kNonFiniteInput;
    } else if (infeasible) {
      res.status = Status::kQpInfeasibleBounds;
    } else if (hess_status_ != Status::kOk) {
      res.status = hess_status_;
    }
    if (res.status != Status::kOk) {
      safe_point(lower, upper, U);
      res.kkt_residual = inf;
      return res;
    }
    if (split_) {
      int it_total = 0;
      Status worst = Status::kOk;
      for (int p = 0; p < 2; ++p) {
        for (int a = 0; a < kHalf; ++a) {
          hg_(a) = g(2 * a + p);
          hl_(a) = lower(2 * a + p);
          hu_(a) = upper(2 * a + p);
          hstate_[a] = state_[2 * a + p];
        }
        int it = 0;
        S kkt(0);
        const Status s = half_[p].solve(hg_, hl_, hu_, hx_, hstate_, settings_.max_iter, it, kkt);
        for (int a = 0; a < kHalf; ++a) {
          U(2 * a + p) = hx_(a);
          state_[2 * a + p] = hstate_[a];
        }
        it_total += it;
        if (kkt > res.kkt_residual) res.kkt_residual = kkt;
        if (s != Status::kOk) worst = s;
      }
      res.iterations = it_total;
      res.status = worst;
    } else {
      res.status = full_.solve(g, lower, upper, U, state_, settings_.max_iter, res.iterations,
                               res.kkt_residual);
    }
    if (!all_finite(U)) {  // cannot happen for valid data; never hand out NaN
      safe_point(lower, upper, U);
      res.status = Status::kNonFiniteInput;
      reset_warm_start();
    }
    return res;
  }

  /// Forget the active set: the next solve() starts from the unconstrained minimiser.
  void reset_warm_start() noexcept {
    for (auto& s : state_) s = 0;
  }

  /// Sets the warm-start active set (-1 lower, +1 upper, anything else free); for tests and
  /// for callers that keep their own. Bounds that do not exist at solve time are ignored.
  void set_active_set(const ActiveSet& a) noexcept {
    for (int i = 0; i < n; ++i) state_[i] = a(i) == -1 ? -1 : (a(i) == 1 ? 1 : 0);
  }

  /// The active set after the last solve (-1 at lower, +1 at upper, 0 free). A fixed variable
  /// (lower == upper) reports -1.
  ActiveSet active_set() const noexcept {
    ActiveSet a;
    for (int i = 0; i < n; ++i) a(i) = state_[i] == 2 ? -1 : state_[i];
    return a;
  }

  /// True when the last set_hessian() found H(even, odd) = 0 and split the problem.
  bool decoupled() const noexcept { return split_; }
  const Settings& settings() const noexcept { return settings_; }

 private:
  /// Finite fallback: clamp(0, l, u); midpoint (or the finite end) when l > u.
  static void safe_point(const Vec& l, const Vec& u, Vec& U) noexcept {
    for (int i = 0; i < n; ++i) {
      const bool lf = is_finite(l(i)), uf = is_finite(u(i));
      S v(0);
      if (lf && uf && l(i) > u(i)) {
        v = (l(i) + u(i)) / S(2);
      } else {
        if (lf && v < l(i)) v = l(i);
        if (uf && v > u(i)) v = u(i);
      }
      U(i) = v;
    }
  }

  Settings settings_;
  detail::BoxQpCore<S, n> full_;
  std::array<detail::BoxQpCore<S, kHalf>, 2> half_;
  std::array<std::int8_t, n> state_{};
  std::array<std::int8_t, kHalf> hstate_{};
  Eigen::Matrix<S, kHalf, 1> hg_, hl_, hu_, hx_;
  Status hess_status_ = Status::kInvalidArgument;
  bool split_ = false;
};

}  // namespace smcmpc
