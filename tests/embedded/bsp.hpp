// The board support of bsp.cpp (QEMU mps2-an500): semihosting output and exit, memory figures,
// and SysTick as a counter of virtual time (an instruction count under `-icount shift=0`).
#pragma once

#include <cstddef>
#include <cstdint>

namespace bsp {
/// Writes a NUL-terminated string to the host (semihosting SYS_WRITE0).
void write(const char* s);
/// Ends the program; QEMU exits with `code` (semihosting SYS_EXIT_EXTENDED).
[[noreturn]] void exit(int code);
/// Reports `what` and exits with status 3.
[[noreturn]] void fail(const char* what);
/// Highest heap use since reset [bytes] (newlib's malloc through _sbrk).
std::size_t heap_peak_bytes();
/// Deepest stack use since reset or the last stack_repaint() [bytes].
std::size_t stack_peak_bytes();
/// Paints the stack below the caller's frame again, so that stack_peak_bytes() measures what
/// runs from here on (e.g. the step functions after construction).
void stack_repaint();
/// Starts SysTick on the processor clock, free-running over 24 bits.
void systick_start();
/// SysTick's current value (it counts down).
std::uint32_t systick_now();
}  // namespace bsp
