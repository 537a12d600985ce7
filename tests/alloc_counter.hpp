// Replaces the global operator new/delete so that every allocation is counted in
// smcmpc::test::new_calls(). Include this in exactly one source file of a test executable.
#pragma once

#include <cstdlib>
#include <new>

#include "test_support.hpp"

// The replacements pair malloc with free; GCC's -Wmismatched-new-delete cannot see that and
// warns once they are inlined in Release builds.
#pragma GCC diagnostic push
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t n) {
  ++smcmpc::test::new_calls();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++smcmpc::test::new_calls();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

#pragma GCC diagnostic pop
