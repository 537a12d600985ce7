#!/usr/bin/env bash
# The Cortex-M7 build of Controller<float, 10> and its QEMU comparison (issue 13, item 3).
#
#   tests/embedded/run.sh [build-folder]        (default: build/embedded)
#
# 1. Builds size.elf (size_main.cpp + bsp.cpp): one Controller<float, 10> from
#    the preset of preset.hpp (ControllerConfig<float>::flight(); SMCMPC_EMBEDDED_PRESET=digital:
#    digital()) in static storage, stepped for 1 s; arm-none-eabi-g++
#    -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -Os -fno-exceptions -fno-rtti,
#    -ffunction-sections -fdata-sections, linked with --gc-sections, nosys.specs and nano.specs.
#    Fails if flash (text + data) > 128 KiB or RAM (data + bss) > 32 KiB; prints the largest
#    symbols either way.
# 2. Builds and runs record (host): Case I's first seconds flown by the host double controller
#    with the library's plant and RK4; writes replay_data.hpp into the build folder.
# 3. Builds replay.elf (replay_main.cpp) with the same flags and runs both programs under
#    qemu-system-arm -M mps2-an500 (a Cortex-M7) with semihosting and -icount shift=0: the target
#    float controller's rotor speeds against the host double's, and instructions per tick.
# Exits non-zero on any failure. Needs (Debian 12): gcc-arm-none-eabi libnewlib-arm-none-eabi
# libstdc++-arm-none-eabi-newlib qemu-system-arm, plus a host C++ compiler and libeigen3-dev.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
out=${1:-$repo/build/embedded}
mkdir -p "$out"
out=$(cd "$out" && pwd)

FLASH_LIMIT=$((128 * 1024))
RAM_LIMIT=$((32 * 1024))
REPLAY_SECONDS=${SMCMPC_EMBEDDED_SECONDS:-3}
QEMU_TIMEOUT=${SMCMPC_EMBEDDED_QEMU_TIMEOUT:-900}

for tool in arm-none-eabi-g++ arm-none-eabi-size arm-none-eabi-nm qemu-system-arm; do
  command -v "$tool" >/dev/null || { echo "run.sh: $tool not found" >&2; exit 1; }
done
host_cxx=${CXX:-}
if [ -z "$host_cxx" ]; then
  for c in clang++ g++ c++; do
    if command -v "$c" >/dev/null; then host_cxx=$c; break; fi
  done
fi
[ -n "$host_cxx" ] || { echo "run.sh: no host C++ compiler" >&2; exit 1; }
eigen=${EIGEN3_INCLUDE_DIR:-/usr/include/eigen3}
[ -f "$eigen/Eigen/Core" ] || { echo "run.sh: Eigen not found in $eigen" >&2; exit 1; }

preset_flags=()
case "${SMCMPC_EMBEDDED_PRESET:-flight}" in
  flight) ;;
  digital) preset_flags=(-DSMCMPC_EMBEDDED_DIGITAL) ;;
  *) echo "run.sh: SMCMPC_EMBEDDED_PRESET must be flight or digital" >&2; exit 2 ;;
esac
arch=(-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb)
cflags=(-std=c++17 "${arch[@]}" -Os -fno-exceptions -fno-rtti -ffunction-sections
        -fdata-sections -Wall -Wextra -Wno-psabi -DNDEBUG "${preset_flags[@]}" -I"$repo/include" -isystem "$eigen")
ldflags=("${arch[@]}" -T "$here/mps2_an500.ld" -nostartfiles --specs=nosys.specs
         --specs=nano.specs -Wl,--gc-sections)
step() { printf '\n--- %s (%ss)\n' "$*" "$SECONDS"; }

step "compile (arm-none-eabi-g++ $(arm-none-eabi-g++ -dumpversion)): bsp, size program, host recorder"
arm-none-eabi-g++ "${cflags[@]}" -c "$here/bsp.cpp" -o "$out/bsp.o"
# The two heavy translation units in parallel (two cores): the target's size program and the
# host recorder.
arm-none-eabi-g++ "${cflags[@]}" -c "$here/size_main.cpp" -o "$out/size_main.o" &
size_pid=$!
"$host_cxx" -std=c++17 -O1 -DNDEBUG "${preset_flags[@]}" -I"$repo/include" -isystem "$eigen" \
  "$here/record.cpp" -o "$out/record"
wait "$size_pid"

step "link size.elf and check the limits"
arm-none-eabi-g++ "${ldflags[@]}" "$out/size_main.o" "$out/bsp.o" \
  -Wl,-Map="$out/size.map" -o "$out/size.elf"
read -r text data bss _ < <(arm-none-eabi-size "$out/size.elf" | tail -1)
flash=$((text + data))
ram=$((data + bss))
echo "size.elf: text $text B, data $data B, bss $bss B"
# What takes the space: every sized symbol by owner, then the largest ones.
arm-none-eabi-nm -S -C --size-sort --radix=d "$out/size.elf" > "$out/size.syms"
awk '{
  size = $2 + 0; type = $3; name = $0; sub(/^[0-9]+ [0-9]+ [A-Za-z] /, "", name)
  if (name ~ /smcmpc::/ && name ~ /check|ConfigIssue|ConfigError|describe|fmt|config_error/) who = "smcmpc, construction checks and messages"
  else if (name ~ /smcmpc::/) who = "smcmpc, the rest (models, solvers, step functions)"
  else if (name ~ /Eigen::/) who = "Eigen kernels"
  else if (name ~ /^(bsp::|g_vectors|Reset_Handler|Default_Handler|_sbrk|getentropy|operator new|operator delete|std::__throw_)/ || name ~ /g_storage/) who = "bsp.cpp and the program"
  else who = "C/C++ runtime and std:: code (newlib, libgcc, libstdc++, std::string/vector instances)"
  if (type ~ /[bBdD]/) ram[who] += size; else flash[who] += size
} END {
  print "size.elf: sized symbols by owner (flash | RAM, bytes):"
  for (w in flash) seen[w] = 1
  for (w in ram) seen[w] = 1
  for (w in seen) printf "  %7d | %6d  %s\n", flash[w], ram[w], w
}' "$out/size.syms"
echo "size.elf: largest symbols (bytes):"
tail -8 "$out/size.syms" | awk '{ s = $2 + 0; n = $0; sub(/^[0-9]+ [0-9]+ [A-Za-z] /, "", n)
  printf "  %7d %s\n", s, substr(n, 1, 110) }'
awk -v f="$flash" -v r="$ram" -v fl=$((FLASH_LIMIT / 1024)) -v rl=$((RAM_LIMIT / 1024)) 'BEGIN {
  printf "size.elf: flash (text + data) %d B = %.1f KiB (limit %d KiB); RAM (data + bss) %d B = %.1f KiB (limit %d KiB)\n", f, f / 1024, fl, r, r / 1024, rl }'
fail=0
if [ "$flash" -gt "$FLASH_LIMIT" ]; then echo "FAIL: flash over the limit"; fail=1; fi
if [ "$ram" -gt "$RAM_LIMIT" ]; then echo "FAIL: RAM over the limit"; fail=1; fi

step "record ${REPLAY_SECONDS} s of Case I on the host"
"$out/record" "$REPLAY_SECONDS" "$out/replay_data.hpp"

step "compile and link replay.elf"
arm-none-eabi-g++ "${cflags[@]}" -I"$out" -c "$here/replay_main.cpp" -o "$out/replay_main.o"
arm-none-eabi-g++ "${ldflags[@]}" -u _printf_float "$out/replay_main.o" "$out/bsp.o" \
  -o "$out/replay.elf"
arm-none-eabi-size "$out/replay.elf"

qemu() {
  timeout "$QEMU_TIMEOUT" qemu-system-arm -M mps2-an500 -cpu cortex-m7 -nographic -monitor none \
    -serial none -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
    -kernel "$1" 2>&1  # QEMU writes the semihosting console to stderr
}
step "QEMU: size.elf"
if ! qemu "$out/size.elf"; then echo "FAIL: size.elf under QEMU"; fail=1; fi
step "QEMU: replay.elf"
if ! qemu "$out/replay.elf" | tee "$out/replay.log"; then echo "FAIL: replay.elf under QEMU"; fail=1; fi
grep -q '^replay: PASS' "$out/replay.log" || { echo "FAIL: no PASS line from replay.elf"; fail=1; }

step "done"
if [ "$fail" -ne 0 ]; then echo "run.sh: FAILED"; exit 1; fi
echo "run.sh: all checks passed"
