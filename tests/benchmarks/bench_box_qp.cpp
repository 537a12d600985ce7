// Box-QP and DARE timing on the paper's MPC problems (tests/data/mpc_qp_2k.bin or any file of
// the same format, path = first argument). Every time is reported as a ratio to one 20x20
// Eigen::LLT factorisation of the problem's H, timed in the same run (interleaved rounds, thread
// CPU time, medians). The DARE is timed on the paper's system and on its longest path (SDA to
// max_iter, then the classification doublings), the worst case of DareSettings' caps found.
//
//   bench_box_qp <data file> [google benchmark flags]
//
// Prints a table, then Google Benchmark's micro-benchmarks, then (last lines, exactly):
//   changing_H_us_per_qp=<mean us> llt20_us=<mean us>
//   changing_H_ratio=<ratio to LLT>
//   fixed_H_ratio=<ratio to LLT>
//   max_abs_error=<max over all problems of max |U - U*|>
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include "smcmpc/box_qp.hpp"
#include "smcmpc/dare.hpp"

namespace {

constexpr int kN = 10, kNz = 20, kRec = 530;
using Qp = smcmpc::BoxQp<double, kNz>;
using Mat = Qp::Mat;
using Vec = Qp::Vec;
using Mat4 = Eigen::Matrix4d;
using Mat42 = Eigen::Matrix<double, 4, 2>;

struct Problem {
  Mat H;
  Vec g, u_star;
  Eigen::Matrix<int, kNz, 1> active;
  Mat4 P;
  double c;
  Eigen::Vector4d xi;
  Eigen::Matrix<double, 4, kN + 1> yr;
};

struct Data {
  double dt = 0, mass = 0, g0 = 0, umin = 0, umax = 0, qw = 0, rw = 0;
  std::vector<Problem> p;
};

bool read_data(const char* path, Data& d) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  char magic[8];
  std::int64_t hdr[7];
  double hd[16];
  f.read(magic, 8);
  f.read(reinterpret_cast<char*>(hdr), sizeof hdr);
  f.read(reinterpret_cast<char*>(hd), sizeof hd);
  if (!f || std::memcmp(magic, "MPCQP01", 7) != 0 || hdr[1] != kNz || hdr[5] != kRec) return false;
  d.dt = hd[0], d.mass = hd[1], d.g0 = hd[2], d.umin = hd[3], d.umax = hd[4], d.qw = hd[5],
  d.rw = hd[6];
  std::vector<double> r(kRec);
  for (std::int64_t k = 0; k < hdr[0]; ++k) {
    f.read(reinterpret_cast<char*>(r.data()), kRec * sizeof(double));
    if (!f) return false;
    Problem p;
    p.c = r[2];
    for (int i = 0; i < 4; ++i) p.xi(i) = r[4 + i];
    for (int j = 0; j <= kN; ++j)
      for (int i = 0; i < 4; ++i) p.yr(i, j) = r[8 + 4 * j + i];
    for (int i = 0; i < 16; ++i) p.P(i / 4, i % 4) = r[52 + i];
    for (int i = 0; i < kNz; ++i) {
      for (int j = 0; j < kNz; ++j) p.H(i, j) = r[68 + kNz * i + j];
      p.g(i) = r[468 + i];
      p.u_star(i) = r[488 + i];
      p.active(i) = static_cast<int>(r[508 + i]);
    }
    d.p.push_back(p);
  }
  return !d.p.empty();
}

// clang-format off
Mat4 A_d(double dt) {  // Eq. (44)
  Mat4 A;
  A << 1, dt, 0, 0,
       0, 1,  0, 0,
       0, 0,  1, dt,
       0, 0,  0, 1;
  return A;
}
Mat42 B_d(double c) {  // Eq. (44), c = F_z dt / m
  Mat42 B;
  B << 0, 0,
       c, 0,
       0, 0,
       0, c;
  return B;
}
// clang-format on

// Condensed H, g of Eq. (61) (ERRATA E3, E11) for the fixed-H set: F_z = m g.
void condense(const Data& d, double c, const Mat4& P, const Problem& s, Mat& H, Vec& g) {
  const Mat4 A = A_d(d.dt);
  const Mat42 B = B_d(c);
  Eigen::Matrix<double, 4 * kN, kNz> Hb = Eigen::Matrix<double, 4 * kN, kNz>::Zero();
  Eigen::Matrix<double, 4, kNz> Bb;
  std::vector<Mat4> Ap(kN + 1);
  Ap[0] = Mat4::Identity();
  for (int i = 1; i <= kN; ++i) Ap[i] = A * Ap[i - 1];
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < i; ++j) Hb.block<4, 2>(4 * i, 2 * j) = Ap[i - 1 - j] * B;
  for (int j = 0; j < kN; ++j) Bb.block<4, 2>(0, 2 * j) = Ap[kN - 1 - j] * B;
  Eigen::Matrix<double, 4 * kN, 1> e;
  for (int i = 0; i < kN; ++i) e.segment<4>(4 * i) = Ap[i] * s.xi - s.yr.col(i);
  const Eigen::Vector4d eN = Ap[kN] * s.xi - s.yr.col(kN);
  H = 2.0 * (d.qw * Hb.transpose() * Hb + d.rw * Mat::Identity() + Bb.transpose() * P * Bb);
  H = (0.5 * (H + H.transpose())).eval();
  g = 2.0 * (d.qw * Hb.transpose() * e + Bb.transpose() * P * eN);
}

/// DareResult::classify_iterations where it exists (so this file also builds against older
/// headers for a before/after comparison), else -1.
template <typename R, typename = void>
struct HasClassify : std::false_type {};
template <typename R>
struct HasClassify<R, std::void_t<decltype(std::declval<R>().classify_iterations)>>
    : std::true_type {};
template <typename R>
int classify_iterations(const R& r) {
  if constexpr (HasClassify<R>::value) {
    return r.classify_iterations;
  } else {
    return -1;
  }
}

/// The paper's A with y_r's input removed: the y double integrator (eigenvalue 1) is not
/// reachable. The SDA runs to max_iter without converging, then the classification doublings
/// run: the longest path of solve_dare found (see docs/solvers.md).
Mat42 B_worst(double c) {
  Mat42 B = B_d(c);
  B(3, 1) = 0.0;
  return B;
}

Data g_data;
std::vector<Mat> g_fixed_H;  // one H (hover) ...
std::vector<Vec> g_fixed_g;  // ... and each record's state
double g_sink = 0;

// Thread CPU time [us]: on a shared, loaded machine it is not inflated by preemption.
double now_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * double(ts.tv_sec) + 1e-3 * double(ts.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// ---- Google Benchmark micro-benchmarks (cycling through the file) ----
void BM_Llt20(benchmark::State& st) {
  std::size_t k = 0;
  for (auto _ : st) {
    Eigen::LLT<Mat> llt(g_data.p[k].H);
    benchmark::DoNotOptimize(llt.matrixLLT().data());
    k = (k + 1) % g_data.p.size();
  }
}
void BM_BoxQpChangingH(benchmark::State& st) {
  Qp qp;
  const Vec l = Vec::Constant(g_data.umin), u = Vec::Constant(g_data.umax);
  Vec U;
  std::size_t k = 0;
  for (auto _ : st) {
    (void)qp.set_hessian(g_data.p[k].H);
    benchmark::DoNotOptimize(qp.solve(g_data.p[k].g, l, u, U));
    k = (k + 1) % g_data.p.size();
  }
}
void BM_BoxQpFixedH(benchmark::State& st) {
  Qp qp;
  (void)qp.set_hessian(g_fixed_H[0]);
  const Vec l = Vec::Constant(g_data.umin), u = Vec::Constant(g_data.umax);
  Vec U;
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(qp.solve(g_fixed_g[k], l, u, U));
    k = (k + 1) % g_fixed_g.size();
  }
}
void BM_DarePaper(benchmark::State& st) {
  const Mat4 A = A_d(g_data.dt);
  const Mat42 B = B_d(g_data.g0 * g_data.dt);
  const Mat4 Q = g_data.qw * Mat4::Identity();
  const Eigen::Matrix2d R = g_data.rw * Eigen::Matrix2d::Identity();
  for (auto _ : st) {
    auto r = smcmpc::solve_dare<double, 4, 2>(A, B, Q, R);
    benchmark::DoNotOptimize(r.P.data());
  }
}
void BM_DareWorstCase(benchmark::State& st) {
  const Mat4 A = A_d(g_data.dt);
  const Mat42 B = B_worst(g_data.g0 * g_data.dt);
  const Mat4 Q = g_data.qw * Mat4::Identity();
  const Eigen::Matrix2d R = g_data.rw * Eigen::Matrix2d::Identity();
  for (auto _ : st) {
    auto r = smcmpc::solve_dare<double, 4, 2>(A, B, Q, R);
    benchmark::DoNotOptimize(r.P.data());
  }
}
BENCHMARK(BM_Llt20);
BENCHMARK(BM_BoxQpChangingH);
BENCHMARK(BM_BoxQpFixedH);
BENCHMARK(BM_DarePaper);
BENCHMARK(BM_DareWorstCase);

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <mpc_qp data file> [benchmark flags]\n", argv[0]);
    return 2;
  }
  if (!read_data(argv[1], g_data)) {
    std::fprintf(stderr, "cannot read %s\n", argv[1]);
    return 2;
  }
  const int np = static_cast<int>(g_data.p.size());
  const Vec l = Vec::Constant(g_data.umin), u = Vec::Constant(g_data.umax);

  // Accuracy pass: changing H, warm-started along the file (it is in closed-loop order).
  double max_err = 0, max_dare = 0, max_dare_res = 0, max_kkt = 0;
  long it_sum = 0;
  int it_max = 0, n_active = 0, set_mismatch = 0, not_ok = 0, dare_not_ok = 0, n_split = 0;
  {
    Qp qp;
    Vec U;
    for (const Problem& p : g_data.p) {
      if (qp.set_hessian(p.H) != smcmpc::Status::kOk) ++not_ok;
      n_split += qp.decoupled() ? 1 : 0;
      const auto r = qp.solve(p.g, l, u, U);
      if (r.status != smcmpc::Status::kOk) ++not_ok;
      max_err = std::max(max_err, (U - p.u_star).cwiseAbs().maxCoeff());
      max_kkt = std::max(max_kkt, r.kkt_residual);
      set_mismatch += (qp.active_set() != p.active) ? 1 : 0;
      n_active += p.active.cwiseAbs().sum() > 0 ? 1 : 0;
      it_sum += r.iterations;
      it_max = std::max(it_max, r.iterations);
      const auto dr =
          smcmpc::solve_dare<double, 4, 2>(A_d(g_data.dt), B_d(p.c), g_data.qw * Mat4::Identity(),
                                           g_data.rw * Eigen::Matrix2d::Identity());
      if (dr.status != smcmpc::Status::kOk) ++dare_not_ok;
      max_dare = std::max(max_dare, (dr.P - p.P).norm() / p.P.norm());
      max_dare_res = std::max(max_dare_res, dr.relative_residual);
    }
  }
  // Fixed-H set: hover thrust F_z = m g (ERRATA E7), each record's state and reference.
  const double c0 = g_data.g0 * g_data.dt;
  const auto dare0 =
      smcmpc::solve_dare<double, 4, 2>(A_d(g_data.dt), B_d(c0), g_data.qw * Mat4::Identity(),
                                       g_data.rw * Eigen::Matrix2d::Identity());
  double max_condense = 0;  // our condensation reproduces the file's H, g (validates the set)
  for (int k = 0; k < np; ++k) {
    Mat H;
    Vec g;
    if (k < 50) {
      condense(g_data, g_data.p[k].c, g_data.p[k].P, g_data.p[k], H, g);
      max_condense = std::max(max_condense, (H - g_data.p[k].H).cwiseAbs().maxCoeff() /
                                                g_data.p[k].H.cwiseAbs().maxCoeff());
    }
    condense(g_data, c0, dare0.P, g_data.p[k], H, g);
    if (k == 0) g_fixed_H.push_back(H);
    g_fixed_g.push_back(g);
  }
  long fit_sum = 0;
  int fit_max = 0, f_active = 0;
  double f_kkt = 0;
  {
    Qp qp;
    Vec U;
    (void)qp.set_hessian(g_fixed_H[0]);
    for (int k = 0; k < np; ++k) {
      const auto r = qp.solve(g_fixed_g[k], l, u, U);
      if (r.status != smcmpc::Status::kOk) ++not_ok;
      fit_sum += r.iterations;
      fit_max = std::max(fit_max, r.iterations);
      f_active += qp.active_set().cwiseAbs().sum() > 0 ? 1 : 0;
      f_kkt = std::max(f_kkt, r.kkt_residual);
    }
  }

  // Timing: interleaved rounds over the whole file; medians of the per-round means.
  const int rounds = 31;
  std::vector<double> t_llt, t_chg, t_fix, t_dare, t_worst, r_chg, r_fix, r_dare, r_worst;
  Qp qc, qf;
  Vec U;
  (void)qf.set_hessian(g_fixed_H[0]);
  const Mat4 A = A_d(g_data.dt);
  const Mat42 B = B_d(c0);
  const Mat4 Q = g_data.qw * Mat4::Identity();
  const Eigen::Matrix2d R = g_data.rw * Eigen::Matrix2d::Identity();
  const int n_dare = std::min(np, 400), n_worst = 20;
  const Mat42 Bw = B_worst(c0);
  const auto worst0 = smcmpc::solve_dare<double, 4, 2>(A, Bw, Q, R);
  for (int round = 0; round < rounds; ++round) {
    double t0 = now_us();
    for (int k = 0; k < np; ++k) {
      Eigen::LLT<Mat> llt(g_data.p[k].H);
      g_sink += llt.matrixLLT()(kNz - 1, kNz - 1);
    }
    double t1 = now_us();
    for (int k = 0; k < np; ++k) {
      (void)qc.set_hessian(g_data.p[k].H);
      g_sink += qc.solve(g_data.p[k].g, l, u, U).iterations + U(0);
    }
    double t2 = now_us();
    for (int k = 0; k < np; ++k) g_sink += qf.solve(g_fixed_g[k], l, u, U).iterations + U(0);
    double t3 = now_us();
    for (int k = 0; k < n_dare; ++k) g_sink += smcmpc::solve_dare<double, 4, 2>(A, B, Q, R).P(0, 0);
    double t4 = now_us();
    for (int k = 0; k < n_worst; ++k)
      g_sink += smcmpc::solve_dare<double, 4, 2>(A, Bw, Q, R).P(0, 0);
    double t5 = now_us();
    t_llt.push_back((t1 - t0) / np);
    t_chg.push_back((t2 - t1) / np);
    t_fix.push_back((t3 - t2) / np);
    t_dare.push_back((t4 - t3) / n_dare);
    r_chg.push_back(t_chg.back() / t_llt.back());
    r_fix.push_back(t_fix.back() / t_llt.back());
    r_dare.push_back(t_dare.back() / t_llt.back());
    t_worst.push_back((t5 - t4) / n_worst);
    r_worst.push_back(t_worst.back() / t_llt.back());
  }
  const double llt = median(t_llt), chg = median(t_chg), fix = median(t_fix), dare = median(t_dare);
  const double rc = median(r_chg), rf = median(r_fix), rd = median(r_dare);
  const double worst = median(t_worst), rw = median(r_worst);

  std::printf("bench_box_qp: %d problems from %s (%d rounds, medians)\n", np, argv[1], rounds);
  std::printf("  H decoupled (even/odd) and split: %d of %d\n", n_split, np);
  std::printf("  our condensation vs the file's H (first 50): max rel. diff %.2e\n", max_condense);
  std::printf("  %-34s %10s %10s %8s %8s %12s\n", "case", "us/QP", "ratio LLT", "mean it", "max it",
              "active share");
  std::printf("  %-34s %10.3f %10.2f %8s %8s %12s\n", "LLT 20x20 of H (baseline)", llt, 1.0, "-",
              "-", "-");
  std::printf("  %-34s %10.3f %10.2f %8.2f %8d %11.1f%%\n", "changing H (set_hessian + solve)", chg,
              rc, double(it_sum) / np, it_max, 100.0 * n_active / np);
  std::printf("  %-34s %10.3f %10.2f %8.2f %8d %11.1f%%\n", "fixed H (solve, hover H)", fix, rf,
              double(fit_sum) / np, fit_max, 100.0 * f_active / np);
  std::printf("  %-34s %10.3f %10.2f %8d %8s %12s\n", "DARE paper 4x4 (SDA)", dare, rd,
              dare0.iterations, "-", "-");
  std::printf("  %-34s %10.3f %10.2f %8d %8d %12s\n", "DARE worst path (y unreachable)", worst, rw,
              worst0.iterations, classify_iterations(worst0), "-");
  std::printf("    (mean it = SDA doublings, max it = classification doublings; status %s)\n",
              smcmpc::to_string(worst0.status));
  std::printf(
      "  anchors (issue, as ratios to their LLT 0.96 us): DAQP %.2f, qpOASES %.2f, OSQP %.1f;"
      " fixed H: DAQP %.2f, qpOASES %.2f; scipy DARE %.0f\n",
      3.5 / 0.96, 5.0 / 0.96, 33 / 0.96, 1.35 / 0.96, 1.7 / 0.96, 240 / 0.96);
  std::printf(
      "  accuracy: max |U-U*| %.2e, active sets differing %d, max KKT residual %.2e "
      "(fixed H %.2e), statuses not ok %d\n",
      max_err, set_mismatch, max_kkt, f_kkt, not_ok);
  std::printf(
      "  DARE: paper residual %.2e, max over the file: rel. P error %.2e, residual %.2e, "
      "not ok %d\n",
      dare0.relative_residual, max_dare, max_dare_res, dare_not_ok);
  std::fflush(stdout);

  // Google Benchmark micro-benchmarks (the data path is not one of its flags).
  int bargc = argc - 1;
  std::vector<char*> bargv(argv, argv + argc);
  bargv.erase(bargv.begin() + 1);
  benchmark::Initialize(&bargc, bargv.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  std::printf("(sink %g)\n", g_sink > 0 ? 1.0 : 0.0);
  std::printf("changing_H_us_per_qp=%.4f llt20_us=%.4f\n", chg, llt);
  std::printf("changing_H_ratio=%.4f\n", rc);
  std::printf("fixed_H_ratio=%.4f\n", rf);
  std::printf("max_abs_error=%.3e\n", max_err);
  return 0;
}
