// A minimal board support package for QEMU's mps2-an500 (Cortex-M7, FPv5 double-precision FPU):
// the vector table and reset handler, semihosting output and exit, a bounded _sbrk that records
// the heap's high-water mark, stack painting, and the stubs a -fno-exceptions build needs:
// getentropy (Debian's newlib references it), operator new/delete and the libstdc++ __throw_*
// helpers (which would otherwise pull in the unwinder and the verbose terminate handler). Every
// stub ends in bsp_fail(), which reports and stops: none of them is reached by a valid
// configuration, and the step functions never allocate.
#include "bsp.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>

extern "C" {
// Symbols of mps2_an500.ld.
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack, _stack_bottom;
extern char end;
extern void __libc_init_array();
int main();
void Reset_Handler();
void Default_Handler();
}

namespace {

constexpr std::uint32_t kStackPaint = 0xC0FFEE11u;
char* g_brk = nullptr;       // current program break
char* g_brk_peak = nullptr;  // highest break seen

// ARM semihosting call (BKPT 0xAB on M-profile): op in r0, argument block in r1.
int semihost(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

namespace bsp {

void write(const char* s) { (void)semihost(0x04, s); }  // SYS_WRITE0

[[noreturn]] void exit(int code) {
  // SYS_EXIT_EXTENDED: {reason, subcode}; QEMU returns the subcode as its own exit status.
  const std::uint32_t block[2] = {0x20026u /* ADP_Stopped_ApplicationExit */,
                                  static_cast<std::uint32_t>(code)};
  (void)semihost(0x20, block);
  for (;;) {
  }
}

[[noreturn]] void fail(const char* what) {
  write("bsp: ");
  write(what);
  write("\n");
  exit(3);
}

std::size_t heap_peak_bytes() { return g_brk_peak ? std::size_t(g_brk_peak - &end) : 0; }

std::size_t stack_peak_bytes() {
  const auto* p = reinterpret_cast<const std::uint32_t*>(&_stack_bottom);
  const auto* top = reinterpret_cast<const std::uint32_t*>(&_estack);
  while (p < top && *p == kStackPaint) ++p;
  return std::size_t(reinterpret_cast<const char*>(top) - reinterpret_cast<const char*>(p));
}

__attribute__((noinline)) void stack_repaint() {
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &_stack_bottom; p < sp - 16; ++p) *p = kStackPaint;
}

std::uint32_t systick_now() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E018u); }

void systick_start() {
  volatile auto* syst = reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
  syst[0] = 0;            // SYST_CSR: off
  syst[1] = 0x00FFFFFFu;  // SYST_RVR: full 24-bit range
  syst[2] = 0;            // SYST_CVR: clear
  syst[0] = 0x5u;         // enable, processor clock, no interrupt
}

}  // namespace bsp

extern "C" {

// ---------------------------------------------------------------- startup

__attribute__((section(".isr_vector"), used)) void (*const g_vectors[16])() = {
    reinterpret_cast<void (*)()>(&_estack),  // initial stack pointer
    Reset_Handler,
    Default_Handler,  // NMI
    Default_Handler,  // HardFault
    Default_Handler,  // MemManage
    Default_Handler,  // BusFault
    Default_Handler,  // UsageFault
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,
    Default_Handler,  // PendSV
    Default_Handler,  // SysTick
};

void Default_Handler() { bsp::fail("fault or unexpected interrupt"); }

void Reset_Handler() {
  // Enable CP10/CP11 (the FPU) before any floating-point instruction.
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u) |= (0xFu << 20);
  asm volatile("dsb\n\tisb" ::: "memory");
  std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  // Paint the stack below the current frame, to measure its peak use at the end.
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &_stack_bottom; p < sp - 16; ++p) *p = kStackPaint;
  __libc_init_array();
  bsp::exit(main());
}

// ---------------------------------------------------------------- newlib and libstdc++ stubs

// newlib's malloc grows the heap here; it may not run into the stack region of the linker script.
void* _sbrk(std::ptrdiff_t incr) {
  if (!g_brk) g_brk = &end;
  char* limit = reinterpret_cast<char*>(&_stack_bottom);
  if (incr > limit - g_brk) {
    errno = ENOMEM;
    return reinterpret_cast<void*>(-1);
  }
  char* old = g_brk;
  g_brk += incr;
  if (g_brk > g_brk_peak) g_brk_peak = g_brk;
  return old;
}

// Debian's newlib references getentropy (arc4random); a board with a TRNG would read it here.
int getentropy(void*, std::size_t) {
  errno = ENOSYS;
  return -1;
}

void _exit(int code) { bsp::exit(code); }

// Linked with -nostartfiles: no crti/crtn or crtbegin, so the hooks they would provide.
void _init() {}
void _fini() {}
void* __dso_handle = nullptr;
void abort() { bsp::fail("abort"); }

}  // extern "C"

void* operator new(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) bsp::fail("out of memory");
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

// Every function of libstdc++'s functexcept.o, so that the archive member (whose versions throw,
// pulling in the unwinder and the verbose terminate handler) is never linked.
namespace std {
void __throw_bad_exception() { bsp::fail("bad_exception"); }
void __throw_bad_alloc() { bsp::fail("bad_alloc"); }
void __throw_bad_array_new_length() { bsp::fail("bad_array_new_length"); }
void __throw_bad_cast() { bsp::fail("bad_cast"); }
void __throw_bad_typeid() { bsp::fail("bad_typeid"); }
void __throw_logic_error(const char* s) { bsp::fail(s); }
void __throw_domain_error(const char* s) { bsp::fail(s); }
void __throw_invalid_argument(const char* s) { bsp::fail(s); }
void __throw_length_error(const char* s) { bsp::fail(s); }
void __throw_out_of_range(const char* s) { bsp::fail(s); }
void __throw_out_of_range_fmt(const char* s, ...) { bsp::fail(s); }
void __throw_runtime_error(const char* s) { bsp::fail(s); }
void __throw_range_error(const char* s) { bsp::fail(s); }
void __throw_overflow_error(const char* s) { bsp::fail(s); }
void __throw_underflow_error(const char* s) { bsp::fail(s); }
}  // namespace std
