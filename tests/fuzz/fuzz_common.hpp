// Helpers shared by the fuzz targets: scalars that are often NaN, Inf or huge, and a check that
// aborts (so libFuzzer records the input) with a message when an invariant fails.
#pragma once

#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace smcmpc::fuzz {

/// A double that is usually in [lo, hi] but is NaN, +-Inf, huge, tiny or a raw bit pattern
/// often enough to exercise every guard.
inline double next_double(FuzzedDataProvider& in, double lo, double hi) {
  switch (in.ConsumeIntegralInRange<int>(0, 15)) {
    case 0:
      return std::numeric_limits<double>::quiet_NaN();
    case 1:
      return std::numeric_limits<double>::infinity();
    case 2:
      return -std::numeric_limits<double>::infinity();
    case 3: {
      const auto bits = in.ConsumeIntegral<unsigned long long>();
      double d;
      std::memcpy(&d, &bits, sizeof d);
      return d;
    }
    case 4:
      return in.ConsumeFloatingPointInRange(-1e300, 1e300);
    case 5:
      return in.ConsumeFloatingPointInRange(-1e-300, 1e-300);
    default:
      return in.ConsumeFloatingPointInRange(lo, hi);
  }
}

template <typename Vec>
void fill(FuzzedDataProvider& in, Vec&& v, double lo, double hi) {
  for (int i = 0; i < v.size(); ++i) v(i) = next_double(in, lo, hi);
}

[[noreturn]] inline void fail(const char* what) {
  std::fprintf(stderr, "invariant violated: %s\n", what);
  std::abort();
}

}  // namespace smcmpc::fuzz

#define FUZZ_CHECK(cond)                      \
  do {                                        \
    if (!(cond)) ::smcmpc::fuzz::fail(#cond); \
  } while (0)
