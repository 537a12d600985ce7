// Tests for include/smcmpc/params.hpp: the paper's values, the derived gains, and a rejection
// naming the field for every invalid value of every field.
#include "smcmpc/params.hpp"

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace smcmpc {
namespace {

template <typename T>
struct Case {
  std::string field;  // the field name check() must report
  std::function<void(T&)> spoil;
};

bool names(const ConfigIssues& issues, const std::string& field) {
  for (const auto& i : issues) {
    if (i.field == field && i.message().find(field) != std::string::npos) return true;
  }
  return false;
}

template <typename S>
class ParamsTest : public ::testing::Test {};
TYPED_TEST_SUITE(ParamsTest, test::Scalars);

TYPED_TEST(ParamsTest, PaperValuesAreValid) {
  using S = TypeParam;
  EXPECT_TRUE(QuadParams<S>::paper().check().empty());
  EXPECT_TRUE(SmcGains<S>::paper().check().empty());
  EXPECT_TRUE(MpcSettings<S>::paper().check().empty());
}

TYPED_TEST(ParamsTest, PaperValuesMatchTables) {
  using S = TypeParam;
  const auto q = QuadParams<S>::paper();
  EXPECT_NEAR(value_of(q.mass_kg), 0.74, 1e-7);
  EXPECT_NEAR(value_of(q.Izz_kgm2), 0.0084, 1e-9);
  EXPECT_NEAR(value_of(q.d_f_Nms2) / 1.1e-6, 1.0, 1e-6);  // ERRATA E1
  EXPECT_NEAR(value_of(q.Jr_kgm2) / 6e-5, 1.0, 1e-6);     // ERRATA E4
  // w_max^2 = m g / (2 b) = 0.74 * 9.81 / 5.8e-5, Eq. (37).
  EXPECT_NEAR(value_of(q.omega_sq_max()) / (0.74 * 9.81 / 5.8e-5), 1.0, 1e-6);
  const auto g = SmcGains<S>::paper();
  // ERRATA E5: k_phi = k_theta = 410.01, k_psi = 50.015, k_z = 50.1.
  EXPECT_NEAR(value_of(g.k_phi()), 410.01, 1e-3);
  EXPECT_NEAR(value_of(g.k_theta()), 410.01, 1e-3);
  EXPECT_NEAR(value_of(g.k_psi()), 50.015, 1e-4);
  EXPECT_NEAR(value_of(g.k_z()), 50.1, 1e-4);
  const auto m = MpcSettings<S>::paper();
  EXPECT_EQ(m.horizon, 10);
  EXPECT_NEAR(value_of(m.Q(2, 2)), 100.0, 0);
  EXPECT_NEAR(value_of(m.u_max), 0.2, 1e-7);
}

TYPED_TEST(ParamsTest, EveryQuadFieldIsChecked) {
  using S = TypeParam;
  using T = QuadParams<S>;
  const S nan = S(std::numeric_limits<double>::quiet_NaN());
  const std::vector<Case<T>> cases = {
      {"quad.mass_kg", [](T& p) { p.mass_kg = S(0); }},
      {"quad.mass_kg", [&](T& p) { p.mass_kg = nan; }},
      {"quad.Ixx_kgm2", [](T& p) { p.Ixx_kgm2 = S(-0.004); }},
      {"quad.Iyy_kgm2", [](T& p) { p.Iyy_kgm2 = S(0); }},
      {"quad.Izz_kgm2", [](T& p) { p.Izz_kgm2 = S(-1); }},
      {"quad.b_Ns2", [](T& p) { p.b_Ns2 = S(0); }},
      {"quad.b_Ns2", [](T& p) { p.b_Ns2 = S(std::numeric_limits<double>::infinity()); }},
      {"quad.d_f_Nms2", [](T& p) { p.d_f_Nms2 = S(-1e-6); }},
      {"quad.l_m", [](T& p) { p.l_m = S(0); }},
      {"quad.Jr_kgm2", [](T& p) { p.Jr_kgm2 = S(-6e-5); }},
      {"quad.g_m_s2", [](T& p) { p.g_m_s2 = S(0); }},
  };
  for (const auto& c : cases) {
    T p = T::paper();
    c.spoil(p);
    const auto issues = p.check();
    EXPECT_EQ(issues.size(), 1u) << c.field;
    EXPECT_TRUE(names(issues, c.field)) << c.field;
    EXPECT_THROW(
        {
          QuadParams<S> copy = p;
          throw_if_invalid(copy.check());
        },
        ConfigError);
  }
}

TYPED_TEST(ParamsTest, EverySmcFieldIsChecked) {
  using S = TypeParam;
  using T = SmcGains<S>;
  const std::vector<Case<T>> cases = {
      {"smc.lambda_phi", [](T& p) { p.lambda_phi = S(0); }},
      {"smc.lambda_theta", [](T& p) { p.lambda_theta = S(-5); }},
      {"smc.lambda_psi", [](T& p) { p.lambda_psi = S(0); }},
      {"smc.lambda_z", [](T& p) { p.lambda_z = S(-1); }},
      {"smc.eta_phi", [](T& p) { p.eta_phi = S(0); }},
      {"smc.eta_theta", [](T& p) { p.eta_theta = S(-50); }},
      {"smc.eta_psi", [](T& p) { p.eta_psi = S(0); }},
      {"smc.eta_z", [](T& p) { p.eta_z = S(0); }},
      {"smc.f1", [](T& p) { p.f1 = S(-1); }},
      {"smc.f2", [](T& p) { p.f2 = S(-0.01); }},
      {"smc.f3", [](T& p) { p.f3 = S(-360); }},
      {"smc.f4", [](T& p) { p.f4 = S(std::numeric_limits<double>::quiet_NaN()); }},
      {"smc.f5", [](T& p) { p.f5 = S(-0.015); }},
      {"smc.f6", [](T& p) { p.f6 = S(-0.1); }},
      {"smc.mu", [](T& p) { p.mu = S(0); }},
  };
  for (const auto& c : cases) {
    T p = T::paper();
    c.spoil(p);
    const auto issues = p.check();
    EXPECT_EQ(issues.size(), 1u) << c.field;
    EXPECT_TRUE(names(issues, c.field)) << c.field;
  }
}

TYPED_TEST(ParamsTest, EveryMpcFieldIsChecked) {
  using S = TypeParam;
  using T = MpcSettings<S>;
  const std::vector<Case<T>> cases = {
      {"mpc.horizon", [](T& p) { p.horizon = -1; }},
      {"mpc.dt_s", [](T& p) { p.dt_s = S(0); }},
      {"mpc.dt_s", [](T& p) { p.dt_s = S(-0.01); }},
      {"mpc.Q", [](T& p) { p.Q(1, 1) = S(-1); }},      // not PSD
      {"mpc.Q(0,1)", [](T& p) { p.Q(0, 1) = S(1); }},  // not symmetric
      {"mpc.Q(3,3)", [](T& p) { p.Q(3, 3) = S(std::numeric_limits<double>::infinity()); }},
      {"mpc.R", [](T& p) { p.R(0, 0) = S(0); }},  // only PSD
      {"mpc.R", [](T& p) { p.R(1, 1) = S(-0.1); }},
      {"mpc.u_min", [](T& p) { p.u_min = S(0.3); }},  // u_l >= u_m
      {"mpc.u_min", [](T& p) { p.u_min = S(std::numeric_limits<double>::quiet_NaN()); }},
      {"mpc.u_max", [](T& p) { p.u_max = S(0.9); }},  // corner outside Eq. (40)
  };
  for (const auto& c : cases) {
    T p = T::paper();
    c.spoil(p);
    const auto issues = p.check();
    EXPECT_EQ(issues.size(), 1u) << c.field;
    EXPECT_TRUE(names(issues, c.field))
        << c.field << ": got " << (issues.empty() ? "" : issues[0].message());
  }
}

TEST(Params, EveryIssueIsReportedAtOnce) {
  auto q = QuadParams<double>::paper();
  q.mass_kg = -1;
  q.l_m = 0;
  q.Jr_kgm2 = -1;
  const auto issues = q.check();
  ASSERT_EQ(issues.size(), 3u);
  try {
    throw_if_invalid(issues);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("quad.mass_kg = -1: must be > 0"), std::string::npos) << what;
    EXPECT_NE(what.find("quad.l_m"), std::string::npos) << what;
    EXPECT_NE(what.find("quad.Jr_kgm2"), std::string::npos) << what;
    EXPECT_EQ(e.issues().size(), 3u);
  }
}

TEST(Params, PrefixNamesTheOwner) {
  auto g = SmcGains<double>::paper();
  g.mu = -1;
  const auto issues = g.check("controller.smc");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].field, "controller.smc.mu");
}

}  // namespace
}  // namespace smcmpc
