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

/// In-place right-looking LDL' factorisation (square-root free Cholesky) of the leading k x k
/// block of A (lower triangle read and written): A = L D L' with L unit lower (stored below the
/// diagonal), D on the diagonal, dinv = 1 ./ D. False if a pivot is not > tiny (or not finite).
/// No square roots: one division per pivot is the whole latency chain.
template <typename S, int m>
bool ldlt_lower(Eigen::Matrix<S, m, m>& A, Eigen::Matrix<S, m, 1>& dinv, int k,
                const S& tiny) noexcept {
  for (int c = 0; c < k; ++c) {
    const S d = A(c, c);
    if (!(d > tiny) || !is_finite(d)) return false;
    const S r = S(1) / d;
    dinv(c) = r;
    for (int j = c + 1; j < k; ++j) {
      const S ljc = A(j, c) * r;
      for (int i = j; i < k; ++i) A(i, j) -= A(i, c) * ljc;
    }
    for (int i = c + 1; i < k; ++i) A(i, c) *= r;
  }
  return true;
}

/// Two independent LDL' factorisations of full size m, interleaved step by step so that the
/// processor overlaps their (latency-bound) pivot chains.
template <typename S, int m>
void ldlt_lower_pair(Eigen::Matrix<S, m, m>& A0, Eigen::Matrix<S, m, 1>& d0, const S& tiny0,
                     bool& ok0, Eigen::Matrix<S, m, m>& A1, Eigen::Matrix<S, m, 1>& d1,
                     const S& tiny1, bool& ok1) noexcept {
  ok0 = ok1 = true;
  for (int c = 0; c < m; ++c) {
    const S p0 = A0(c, c), p1 = A1(c, c);
    if (!(p0 > tiny0)) ok0 = false;
    if (!(p1 > tiny1)) ok1 = false;
    const S r0 = ok0 ? S(1) / p0 : S(0), r1 = ok1 ? S(1) / p1 : S(0);
    d0(c) = r0;
    d1(c) = r1;
    for (int j = c + 1; j < m; ++j) {
      const S l0 = A0(j, c) * r0, l1 = A1(j, c) * r1;
      for (int i = j; i < m; ++i) A0(i, j) -= A0(i, c) * l0, A1(i, j) -= A1(i, c) * l1;
    }
    for (int i = c + 1; i < m; ++i) A0(i, c) *= r0, A1(i, c) *= r1;
  }
  for (int c = 0; c < m; ++c) {
    if (!is_finite(A0(c, c)) || !is_finite(d0(c))) ok0 = false;
    if (!is_finite(A1(c, c)) || !is_finite(d1(c))) ok1 = false;
  }
}

/// Solves L D L' z = b in place with the leading k x k block of an ldlt_lower factor.
template <typename S, int m>
void ldlt_solve(const Eigen::Matrix<S, m, m>& L, const Eigen::Matrix<S, m, 1>& dinv, int k,
                Eigen::Matrix<S, m, 1>& b) noexcept {
  for (int c = 0; c < k; ++c) {  // L y = b, column oriented
    const S y = b(c);
    for (int i = c + 1; i < k; ++i) b(i) -= L(i, c) * y;
  }
  for (int c = 0; c < k; ++c) b(c) *= dinv(c);  // D
  for (int c = k - 1; c >= 0; --c) {            // L' z = y, row oriented (no reduction chain)
    const S z = b(c);
    for (int p = 0; p < c; ++p) b(p) -= L(c, p) * z;
  }
}

/// y = A x + b for small fixed sizes, as column updates (Eigen would call its GEMV kernel).
template <typename S, int m>
void mat_vec_add(const Eigen::Matrix<S, m, m>& A, const Eigen::Matrix<S, m, 1>& x,
                 const Eigen::Matrix<S, m, 1>& b, Eigen::Matrix<S, m, 1>& y) noexcept {
  y = b;
  for (int j = 0; j < m; ++j) y += A.col(j) * x(j);
}

/// One box QP of fixed size m: the Hessian, a Cholesky factor of it in a working-set order, the
/// lazily cached inverse and the active-set iteration.
template <typename S, int m>
class BoxQpCore {
 public:
  using Vec = Eigen::Matrix<S, m, 1>;
  using Mat = Eigen::Matrix<S, m, m>;
  using State = std::array<std::int8_t, m>;
  /// Per-variable state in the working set.
  enum : std::int8_t { kFree = 0, kLower = -1, kUpper = 1, kFixed = 2 };

  /// The Hessian buffer (symmetric); fill it, then call prepare() and factorize().
  Mat& hessian() noexcept { return H_; }
  const Mat& hessian() const noexcept { return H_; }

  /// Orders the variables free-first by `state` (the expected working set: then the leading
  /// block of the factor is the Cholesky factor of H_FF) and copies the permuted lower triangle.
  void prepare(const State& state) noexcept {
    int a = 0;
    for (int i = 0; i < m; ++i) {
      if (state[i] == kFree) perm_[a++] = i;
    }
    nprefix_ = a;
    for (int i = 0; i < m; ++i) {
      if (state[i] != kFree) perm_[a++] = i;
    }
    for (int i = 0; i < m; ++i) ffree_[perm_[i]] = i < nprefix_;
    if (nprefix_ == m) {
      L_ = H_;
    } else {
      for (int b = 0; b < m; ++b) {
        for (int r = b; r < m; ++r) L_(r, b) = H_(perm_[r], perm_[b]);
      }
    }
    S dmax(0);
    for (int i = 0; i < m; ++i) dmax = std::max(dmax, abs_(H_(i, i)));
    h_scale_ = dmax;
    tiny_ = S(m) * Eigen::NumTraits<S>::epsilon() * dmax;
    inv_cached_.fill(false);
    hinv_full_ = false;
    solves_ = 0;
  }
  Mat& factor() noexcept { return L_; }
  Vec& factor_dinv() noexcept { return linv_; }
  const S& pivot_tolerance() const noexcept { return tiny_; }
  void set_status(Status s) noexcept { status_ = s; }

  /// Factorises alone (see ldlt_lower_pair for two at once).
  Status factorize() noexcept {
    status_ = ldlt_lower<S, m>(L_, linv_, m, tiny_) ? Status::kOk : Status::kQpNotPositiveDefinite;
    return status_;
  }

  Status status() const noexcept { return status_; }

  /// Solves with bounds already validated (l <= u, no NaN, l < +inf, u > -inf) and finite g.
  /// `state` holds the warm-start working set on entry (kLower/kUpper/other) and the final one
  /// on exit. x is written feasible. Returns the number of subspace solves in `iterations`.
  Status solve(const Vec& g, const Vec& l, const Vec& u, Vec& x, State& state, int max_iter,
               int& iterations, S& kkt) noexcept {
    Status st = solve_once(g, l, u, x, state, max_iter, iterations, kkt);
    if (st == Status::kOk && !stationary(g, x, kkt)) {
      // A warm start on a bound of huge magnitude (or a garbage working set) can leave the
      // subspace solve without significant digits: the multiplier test passes while a free
      // variable is not stationary. Found by fuzzing; retry once from a cold start with the
      // iterations left, and never report kOk for a non-stationary point.
      if (iterations < max_iter) {
        for (int i = 0; i < m; ++i) state[i] = kFree;
        int more = 0;
        st = solve_once(g, l, u, x, state, max_iter - iterations, more, kkt);
        iterations += more;
      }
      if (st == Status::kOk && !stationary(g, x, kkt)) st = Status::kQpMaxIterations;
    }
    return st;
  }

 private:
  /// The reported KKT residual is small against the data's scale (sqrt(eps) relative: loose
  /// enough for cond(H) up to 1e8 in double, tight enough to catch a lost subspace solve).
  bool stationary(const Vec& g, const Vec& x, const S& kkt) const noexcept {
    double scale = 1.0;  // plain values: also for AutoDiff scalars
    const double hs = value_of(h_scale_);
    for (int i = 0; i < m; ++i) {
      scale = std::max(scale, std::abs(value_of(g(i))));
      scale = std::max(scale, hs * std::abs(value_of(x(i))));
    }
    const double eps = ScalarTraits<S>::epsilon();
    return value_of(kkt) <= std::sqrt(eps) * scale;
  }

  Status solve_once(const Vec& g, const Vec& l, const Vec& u, Vec& x, State& state, int max_iter,
                    int& iterations, S& kkt) noexcept {
    using std::abs;
    iterations = 0;
    const S eps = Eigen::NumTraits<S>::epsilon();
    // H used again: cache its whole inverse (the fixed-H case of ERRATA E7).
    if (++solves_ == 2) build_inverse();
    // Working set from the warm start: keep only the bounds that exist.
    S gmax(0);
    for (int i = 0; i < m; ++i) {
      gmax = std::max(gmax, abs_(g(i)));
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
        bool any_clamped = false;
        for (int i = 0; i < m; ++i) {
          S v = xs_(i);
          if (state[i] == kFree) {
            if (v < l(i)) {
              v = l(i);
              state[i] = kLower;
              any_clamped = true;
            } else if (v > u(i)) {
              v = u(i);
              state[i] = kUpper;
              any_clamped = true;
            }
          }
          x(i) = v;
        }
        if (any_clamped) continue;  // re-solve on the enlarged working set
      } else {
        // Ratio test along x* - x over the free variables.
        S alpha(1);
        int block = -1;
        std::int8_t block_side = kFree;
        for (int i = 0; i < m; ++i) {
          if (state[i] != kFree) continue;
          if (xs_(i) < l(i) - S(8) * eps * (S(1) + abs(l(i)))) {
            const S a = (l(i) - x(i)) / (xs_(i) - x(i));
            if (a < alpha) alpha = a, block = i, block_side = kLower;
          } else if (xs_(i) > u(i) + S(8) * eps * (S(1) + abs(u(i)))) {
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
      // x is the minimiser on the working set: check the bound multipliers (and, in the same
      // pass, the KKT residual that is reported when this is the last iteration).
      mat_vec_add<S, m>(H_, x, g, grad_);
      int worst = -1;
      S worst_v(0), xmax(0);
      kkt = kkt_pass(x, state, worst, worst_v, xmax);
      // Tolerance on a multiplier's sign: a few ulps of the gradient's size.
      const S tol = S(4 * m) * eps * (gmax + h_scale_ * xmax);
      if (worst < 0 || !(worst_v > tol)) {
        st = Status::kOk;
        break;
      }
      state[worst] = kFree;  // release the most violated bound
    }
    if (st != Status::kOk) {
      mat_vec_add<S, m>(H_, x, g, grad_);
      int worst = -1;
      S worst_v(0), xmax(0);
      kkt = kkt_pass(x, state, worst, worst_v, xmax);
      // The cap can fall on the pass that reached the optimum (e.g. every variable clamped by
      // the projection with the right multiplier signs): then it is solved.
      if (kkt == S(0)) st = Status::kOk;
    }
    return st;
  }

  static S abs_(const S& v) {
    using std::abs;
    return abs(v);
  }

  /// z = H^-1 b through the permuted factor: P' H P = L L'.
  void full_solve(const Vec& b, Vec& z) noexcept {
    for (int a = 0; a < m; ++a) tmp_(a) = b(perm_[a]);
    ldlt_solve<S, m>(L_, linv_, m, tmp_);
    for (int a = 0; a < m; ++a) z(perm_[a]) = tmp_(a);
  }

  void build_inverse() noexcept {
    for (int j = 0; j < m; ++j) inv_col(j);
    hinv_full_ = true;
  }

  /// Column j of H^-1, from the stored factor; cached while H is unchanged.
  const S* inv_col(int j) noexcept {
    if (!inv_cached_[j]) {
      e_.setZero();
      e_(j) = S(1);
      full_solve(e_, col_);
      Hinv_.col(j) = col_;
      inv_cached_[j] = true;
    }
    return Hinv_.col(j).data();
  }

  /// Unconstrained minimiser -H^-1 g (once per solve).
  void ensure_x0(const Vec& g) noexcept {
    if (x0_valid_) return;
    if (hinv_full_) {
      mat_vec_add<S, m>(Hinv_, -g, Vec::Zero(), x0_);
    } else {
      full_solve(-g, x0_);
    }
    x0_valid_ = true;
  }

  static S bound_of(const Vec& l, const Vec& u, std::int8_t s, int i) {
    return s == kUpper ? u(i) : l(i);
  }

  /// x* = argmin 0.5 x'Hx + g'x s.t. x_W = bound_W (W = variables not kFree).
  void subspace_minimizer(const Vec& g, const Vec& l, const Vec& u, const State& state,
                          Vec& xs) noexcept {
    int nw = 0, nf = 0, uncached = 0;
    bool prefix = true;  // free set equals the one the factor was ordered for
    for (int i = 0; i < m; ++i) {
      const bool fr = state[i] == kFree;
      prefix &= (fr == ffree_[i]);
      if (fr) {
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
    // Cost estimates (multiply-adds; triangular solves are latency-bound, weight 2).
    const int cost_prefix = prefix ? 2 * nf * nf + nf * nw : 1 << 30;
    const int cost_free = nf * nf * nf / 6 + 2 * nf * nf + nf * nw + nf * nf / 2;
    const int cost_dual = uncached * 2 * m * m +
                          (x0_valid_ ? 0 : (hinv_full_ ? m * m / 2 : 2 * m * m)) +
                          nw * nw * nw / 6 + 2 * nw * nw + nw * m;
    if (cost_prefix <= cost_free && cost_prefix <= cost_dual) {
      // Leading block of the permuted factor = chol(H_FF): x_F = -H_FF^-1 (g_F + H_FW b_W).
      for (int i = 0; i < m; ++i) {
        e_(i) = state[i] == kFree ? S(0) : bound_of(l, u, state[i], i);
      }
      mat_vec_add<S, m>(H_, e_, g, col_);  // g + H b_W (b_W zero-padded)
      for (int a = 0; a < nf; ++a) rhs_(a) = -col_(perm_[a]);
      ldlt_solve<S, m>(L_, linv_, nf, rhs_);
      for (int a = 0; a < nf; ++a) xs(perm_[a]) = rhs_(a);
      for (int c = nf; c < m; ++c) xs(perm_[c]) = bound_of(l, u, state[perm_[c]], perm_[c]);
    } else if (cost_free <= cost_dual) {
      // Free block, factorised afresh: H_FF x_F = -(g_F + H_FW b_W).
      for (int b = 0; b < nf; ++b) {
        const int jb = fidx_[b];
        for (int a = b; a < nf; ++a) W_(a, b) = H_(fidx_[a], jb);
        S r = -g(jb);
        for (int c = 0; c < nw; ++c) {
          const int w = widx_[c];
          r -= H_(jb, w) * bound_of(l, u, state[w], w);
        }
        rhs_(b) = r;
      }
      if (!ldlt_lower<S, m>(W_, winv_, nf, S(0))) {  // cannot happen for PD H; stay finite
        for (int b = 0; b < nf; ++b) rhs_(b) = S(0), winv_(b) = S(0);
      }
      ldlt_solve<S, m>(W_, winv_, nf, rhs_);
      for (int c = 0; c < nw; ++c) xs(widx_[c]) = bound_of(l, u, state[widx_[c]], widx_[c]);
      for (int b = 0; b < nf; ++b) xs(fidx_[b]) = rhs_(b);
    } else {
      // Active block of H^-1: x = x0 - Hinv(:,W) mu with Hinv_WW mu = x0_W - b_W.
      ensure_x0(g);
      for (int b = 0; b < nw; ++b) {
        const S* col = inv_col(widx_[b]);
        for (int a = b; a < nw; ++a) W_(a, b) = col[widx_[a]];
        const int w = widx_[b];
        rhs_(b) = x0_(w) - bound_of(l, u, state[w], w);
      }
      if (!ldlt_lower<S, m>(W_, winv_, nw, S(0))) {
        for (int b = 0; b < nw; ++b) rhs_(b) = S(0), winv_(b) = S(0);
      }
      ldlt_solve<S, m>(W_, winv_, nw, rhs_);
      xs = x0_;
      for (int b = 0; b < nw; ++b) {
        const S* col = Hinv_.col(widx_[b]).data();
        const S mu = rhs_(b);
        for (int i = 0; i < m; ++i) xs(i) -= col[i] * mu;
      }
      for (int c = 0; c < nw; ++c) xs(widx_[c]) = bound_of(l, u, state[widx_[c]], widx_[c]);
    }
  }

  static void clamp_free(const Vec& l, const Vec& u, const State& state, Vec& x) noexcept {
    for (int i = 0; i < m; ++i) {
      if (state[i] != kFree) continue;
      if (x(i) < l(i)) x(i) = l(i);
      if (x(i) > u(i)) x(i) = u(i);
    }
  }

  /// One pass over grad_: the KKT residual (|grad| on free variables, the wrong-sign part on
  /// bound ones), the most violated bound multiplier and max |x|.
  S kkt_pass(const Vec& x, const State& state, int& worst, S& worst_v, S& xmax) const noexcept {
    S kkt(0);
    for (int i = 0; i < m; ++i) {
      const S gi = grad_(i);
      xmax = std::max(xmax, abs_(x(i)));
      S v(0);
      if (state[i] == kFree) {
        v = abs_(gi);
      } else if (state[i] == kLower) {
        v = -gi;
      } else if (state[i] == kUpper) {
        v = gi;
      }
      if (v > kkt) kkt = v;
      if (state[i] != kFree && state[i] != kFixed && v > worst_v) worst_v = v, worst = i;
    }
    return kkt;
  }

  Mat H_ = Mat::Identity();
  Mat L_ = Mat::Identity();  // P' H P = L L', P from perm_
  Vec linv_ = Vec::Ones();
  Mat Hinv_ = Mat::Zero();
  std::array<bool, m> inv_cached_{};
  std::array<bool, m> ffree_{};  // free in the factor's order (the leading block)
  std::array<int, m> perm_{};
  Mat W_ = Mat::Zero();  // reduced system factor
  Vec winv_ = Vec::Zero();
  Vec rhs_ = Vec::Zero();
  Vec x0_ = Vec::Zero();
  Vec xs_ = Vec::Zero();
  Vec grad_ = Vec::Zero();
  Vec tmp_ = Vec::Zero();
  Vec e_ = Vec::Zero();
  Vec col_ = Vec::Zero();
  std::array<int, m> fidx_{}, widx_{};
  S h_scale_ = S(1);
  S tiny_ = S(0);
  int nprefix_ = m;
  int solves_ = 0;
  bool x0_valid_ = false;
  bool hinv_full_ = false;
  Status status_ = Status::kInvalidArgument;
};

}  // namespace detail

/// Box-constrained QP of fixed size n (Eq. (62) with the cost of Eq. (61)). Not thread-safe; one
/// object per controller. Memory: a few n x n matrices (fixed size, no heap).
template <typename S, int n>
class BoxQp {
  static_assert(n >= 1, "BoxQp needs n >= 1");
  static constexpr bool kSplittable = n % 2 == 0 && n >= 2;
  static constexpr int kHalf = kSplittable ? n / 2 : 1;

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
    using std::abs;
    bool checked = false;
    if constexpr (kSplittable) {
      if (settings_.exploit_decoupling) {
        // One pass: H(even, odd) = 0 exactly? gather the two diagonal blocks; NaN/Inf check.
        auto& H0 = half_[0].hessian();
        auto& H1 = half_[1].hessian();
        using Strided = Eigen::Map<const Eigen::Matrix<S, kHalf, 1>, 0, Eigen::InnerStride<2>>;
        Eigen::Matrix<S, kHalf, 1> acc = Eigen::Matrix<S, kHalf, 1>::Zero();
        bool off_zero = true;
        for (int b = 0; b < kHalf; ++b) {
          const Strided e0(H.col(2 * b).data()), o0(H.col(2 * b).data() + 1);
          const Strided o1(H.col(2 * b + 1).data()), e1(H.col(2 * b + 1).data() + 1);
          H0.col(b) = e0;
          H1.col(b) = e1;
          acc += e0 * S(0) + e1 * S(0);  // NaN unless all entries are finite
          off_zero =
              off_zero && (o0.array() == S(0)).all() && (o1.array() == S(0)).all();  // NaN fails
        }
        const bool fin = is_finite(acc.sum());
        if (!fin) return hess_status_ = Status::kNonFiniteInput;
        checked = off_zero;  // else the off-diagonal blocks still need the finiteness check
        if (off_zero) {
          split_ = true;
          // Only the lower triangle counts, also in the gradient: mirror it (found by fuzzing a
          // non-symmetric H, which gave a wrong U with a zero reported KKT residual).
          for (int b = 0; b < kHalf; ++b) {
            for (int a = b + 1; a < kHalf; ++a) {
              H0(b, a) = H0(a, b);
              H1(b, a) = H1(a, b);
            }
          }
          half_[0].prepare(hstate_of(0));
          half_[1].prepare(hstate_of(1));
          bool ok0 = false, ok1 = false;
          detail::ldlt_lower_pair<S, kHalf>(
              half_[0].factor(), half_[0].factor_dinv(), half_[0].pivot_tolerance(), ok0,
              half_[1].factor(), half_[1].factor_dinv(), half_[1].pivot_tolerance(), ok1);
          const Status st = ok0 && ok1 ? Status::kOk : Status::kQpNotPositiveDefinite;
          half_[0].set_status(st);
          half_[1].set_status(st);
          return hess_status_ = st;
        }
      }
    }
    if (!checked && !detail::all_finite_fast(H)) return hess_status_ = Status::kNonFiniteInput;
    split_ = false;
    full_.hessian() = H.template selfadjointView<Eigen::Lower>();  // lower triangle only
    full_.prepare(state_);
    return hess_status_ = full_.factorize();
  }

  /// min 0.5 U'HU + g'U s.t. lower <= U <= upper (entries may be +-inf). Warm-starts from the
  /// previous active set. Always writes a finite U; it respects the bounds unless l > u.
  Result solve(const Vec& g, const Vec& lower, const Vec& upper, Vec& U) noexcept {
    Result res{Status::kOk, 0, S(0)};
    // Bounds: NaN -> non-finite; l > u, l = +inf or u = -inf -> infeasible.
    bool nan_bound = false, infeasible = false;
    const double inf = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const double lo = value_of(lower(i)), hi = value_of(upper(i));
      if (std::isnan(lo) || std::isnan(hi)) {
        nan_bound = true;
      } else if (lo > hi || lo == inf || hi == -inf) {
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
      res.kkt_residual = S(inf);
      return res;
    }
    if (kSplittable && split_) {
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

  /// The warm-start working set of half p (variables p, p + 2, ...).
  const std::array<std::int8_t, kHalf>& hstate_of(int p) noexcept {
    for (int a = 0; a < kHalf; ++a) hstate_[a] = state_[2 * a + p];
    return hstate_;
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
