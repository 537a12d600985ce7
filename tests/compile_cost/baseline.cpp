// Compile-cost baseline (tests/compile_cost/measure.sh): Eigen's dense module and one 20x20
// Cholesky factorisation, the yardstick of issue 13.
#include <Eigen/Dense>
#include <cstdio>

int main() {
  Eigen::Matrix<double, 20, 20> a = Eigen::Matrix<double, 20, 20>::Random();
  const Eigen::Matrix<double, 20, 20> spd =
      a * a.transpose() + 20.0 * Eigen::Matrix<double, 20, 20>::Identity();
  const Eigen::LLT<Eigen::Matrix<double, 20, 20>> llt(spd);
  const Eigen::Matrix<double, 20, 1> x = llt.solve(Eigen::Matrix<double, 20, 1>::Ones());
  std::printf("%d %g\n", int(llt.info()), x.sum());
  return 0;
}
