// Tests for include/smcmpc/config_error.hpp in a build with exceptions: the message format, what
// ConfigError carries, throw_if_invalid, and the handler's installation (its use without
// exceptions is tests/no_exceptions/test_no_exceptions.cpp).
#include "smcmpc/config_error.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace smcmpc {
namespace {

static_assert(SMCMPC_HAS_EXCEPTIONS == 1, "the unit tests are built with exceptions");

TEST(ConfigError, MessageNamesFieldValueAndReason) {
  EXPECT_EQ((ConfigIssue{"quad.mass_kg", -1.0, "must be > 0"}.message()),
            "quad.mass_kg = -1: must be > 0");
  EXPECT_EQ((ConfigIssue{"mpc.R", 1.5e-7, "r"}.message()), "mpc.R = 1.5e-07: r");
  EXPECT_EQ((ConfigIssue{"x", 123456789.0, "r"}.message()), "x = 1.23457e+08: r");
  EXPECT_EQ((ConfigIssue{"x", std::numeric_limits<double>::quiet_NaN(), "r"}.message()),
            "x = nan: r");
  EXPECT_EQ((ConfigIssue{"x", -std::numeric_limits<double>::infinity(), "r"}.message()),
            "x = -inf: r");
}

TEST(ConfigError, ThrowIfInvalidThrowsEveryIssue) {
  EXPECT_NO_THROW(throw_if_invalid({}));
  const ConfigIssues issues = {{"a.b", 1.0, "must be < 1"}, {"c", 0.0, "must be > 0"}};
  try {
    throw_if_invalid(issues);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {  // ConfigError is an invalid_argument
    EXPECT_STREQ(e.what(),
                 "invalid smcmpc configuration:\n  a.b = 1: must be < 1\n  c = 0: must be > 0");
    const auto* ce = dynamic_cast<const ConfigError*>(&e);
    ASSERT_NE(ce, nullptr);
    ASSERT_EQ(ce->issues().size(), 2u);
    EXPECT_EQ(ce->issues()[1].field, "c");
  }
}

void ignore(const ConfigError&) {}

// With exceptions the handler is installed and reported, but constructors throw.
TEST(ConfigError, HandlerIsReplaceableAndRestorable) {
  EXPECT_EQ(config_error_handler(), &default_config_error_handler);
  EXPECT_EQ(set_config_error_handler(&ignore), &default_config_error_handler);
  EXPECT_EQ(config_error_handler(), &ignore);
  EXPECT_THROW(throw_if_invalid({{"x", 0.0, "r"}}), ConfigError);
  EXPECT_EQ(set_config_error_handler(nullptr), &ignore);
  EXPECT_EQ(config_error_handler(), &default_config_error_handler);
}

TEST(ConfigErrorDeathTest, DefaultHandlerPrintsAndAborts) {
  EXPECT_DEATH(default_config_error_handler(ConfigError({{"quad.l_m", 0.0, "must be > 0"}})),
               "invalid smcmpc configuration:\n  quad.l_m = 0: must be > 0");
}

}  // namespace
}  // namespace smcmpc
