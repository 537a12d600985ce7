// Fuzzes BoxQp (Eq. (62)): for any Hessian, gradient and bounds, the solution is finite, a
// non-ok status matches the defect in the data, and a kOk solution satisfies the KKT conditions
// (checked here independently) and the bounds. Sizes 3, 8 and 20 (the paper's MPC); the same
// object is reused across two solves so warm starts and the decoupled split are exercised.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <limits>

#include "fuzz_common.hpp"
#include "smcmpc/box_qp.hpp"

namespace {

template <int n>
void run(FuzzedDataProvider& in) {
  using namespace smcmpc;
  using Mat = Eigen::Matrix<double, n, n>;
  using Vec = Eigen::Matrix<double, n, 1>;
  const double inf = std::numeric_limits<double>::infinity();
  const int mode = in.ConsumeIntegralInRange<int>(0, 3);
  Mat H;
  if (mode == 0) {  // arbitrary entries: NaN, Inf, indefinite, non-symmetric
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) H(i, j) = fuzz::next_double(in, -10, 10);
  } else {  // SPD: G G' + delta I, optionally decoupled like the MPC's H(even, odd) = 0
    Mat G;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) G(i, j) = in.ConsumeFloatingPointInRange(-1.0, 1.0);
    H = G * G.transpose();
    H.diagonal().array() += in.ConsumeFloatingPointInRange(1e-3, 10.0);
    if (mode == 2) {
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          if ((i + j) % 2 == 1) H(i, j) = 0;
    }
  }
  BoxQp<double, n> qp;
  if (in.ConsumeBool()) {  // warm start from a garbage active set
    typename BoxQp<double, n>::ActiveSet a;
    for (int i = 0; i < n; ++i) a(i) = in.ConsumeIntegralInRange<int>(-3, 3);
    qp.set_active_set(a);
  }
  const Status hs = qp.set_hessian(H);
  if (!H.allFinite()) FUZZ_CHECK(hs == Status::kNonFiniteInput);
  for (int round = 0; round < 2; ++round) {
    Vec g, l, u;
    fuzz::fill(in, g, -10, 10);
    for (int i = 0; i < n; ++i) {
      const int kind = in.ConsumeIntegralInRange<int>(0, 5);
      const double a = fuzz::next_double(in, -1, 1), b = fuzz::next_double(in, -1, 1);
      l(i) = kind == 0 ? -inf : std::min(a, b);
      u(i) = kind == 1 ? inf : std::max(a, b);
      if (kind == 2) std::swap(l(i), u(i));  // possibly l > u
    }
    Vec U;
    if (std::getenv("FUZZ_TRACE")) {
      std::fprintf(stderr, "mode %d H", mode);
      for (int i = 0; i < n * n; ++i) std::fprintf(stderr, " %.17g", H.data()[i]);
      std::fprintf(stderr, "\nround %d active", round);
      for (int i = 0; i < n; ++i) std::fprintf(stderr, " %d", qp.active_set()(i));
      for (int i = 0; i < n; ++i)
        std::fprintf(stderr, "\n  g=%.17g l=%.17g u=%.17g", g(i), l(i), u(i));
      std::fprintf(stderr, "\n");
    }
    const auto r = qp.solve(g, l, u, U);
    FUZZ_CHECK(U.allFinite());
    bool feasible_data = g.allFinite() && !l.hasNaN() && !u.hasNaN();
    for (int i = 0; i < n; ++i) feasible_data &= l(i) <= u(i) && l(i) < inf && u(i) > -inf;
    if (!feasible_data) FUZZ_CHECK(r.status != Status::kOk);
    if (r.status != Status::kOk) continue;
    FUZZ_CHECK(hs == Status::kOk);
    // Bounds and an independent KKT check with the lower triangle (what set_hessian uses).
    const Mat Hs = H.template selfadjointView<Eigen::Lower>();
    const Vec grad = Hs * U + g;
    const double scale =
        1.0 + Hs.cwiseAbs().maxCoeff() * U.cwiseAbs().maxCoeff() + g.cwiseAbs().maxCoeff();
    // Tolerance scaled by the conditioning of the (valid) Hessian.
    Eigen::SelfAdjointEigenSolver<Mat> es(Hs, Eigen::EigenvaluesOnly);
    const double cond = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
    const double tol = 1e-12 * scale * std::max(1.0, cond);
    for (int i = 0; i < n; ++i) {
      FUZZ_CHECK(U(i) >= l(i) && U(i) <= u(i));
      const bool at_l = U(i) == l(i), at_u = U(i) == u(i);
      if (at_l && at_u) continue;  // fixed variable: any multiplier
      if (at_l) {
        FUZZ_CHECK(grad(i) >= -tol);
      } else if (at_u) {
        FUZZ_CHECK(grad(i) <= tol);
      } else {
        if (!(std::abs(grad(i)) <= tol))
          std::fprintf(stderr, "free %d grad %g tol %g U %.17g kkt %g\n", i, grad(i), tol, U(i),
                       double(r.kkt_residual));
        FUZZ_CHECK(std::abs(grad(i)) <= tol);
      }
    }
    if (!(r.kkt_residual <= tol)) {
      std::fprintf(stderr, "n=%d mode=%d kkt=%g tol=%g cond=%g scale=%g\n", n, mode,
                   double(r.kkt_residual), tol, cond, scale);
      for (int i = 0; i < n; ++i)
        std::fprintf(stderr, "  l=%.17g u=%.17g U=%.17g grad=%g g=%.17g\n", l(i), u(i), U(i),
                     grad(i), g(i));
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) std::fprintf(stderr, "H(%d,%d)=%.17g\n", i, j, H(i, j));
    }
    FUZZ_CHECK(r.kkt_residual <= tol);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  switch (in.ConsumeIntegralInRange<int>(0, 2)) {
    case 0:
      run<3>(in);
      break;
    case 1:
      run<8>(in);
      break;
    default:
      run<20>(in);
      break;
  }
  return 0;
}
