#!/usr/bin/env bash
# Firmware check (issue 6, docs/performance.md): cross-compiles tests/firmware/float_controllers.cpp
# (the float DI-ENMPC, ENMPC+DOB, DOB-CSMC and cascaded PID with their step functions) for a Cortex-M7 with a
# double-precision FPU, then inspects the object:
#   1. no soft-double helper (__aeabi_d*) anywhere in the object;
#   2. the step functions (everything reachable by calls from hc_fw_*_step) use no
#      double-precision instruction (*.f64) and call nothing but the allowed step functions below;
#   3. the whole object calls nothing outside the step list plus the construction list below;
#   4. code size (bytes) and static instruction count of each step, with its callees.
# Fails (exit 1) when 1-3 do not hold. Writes the report to docs/performance/firmware.txt (or $2).
# Installs Debian's gcc-arm-none-eabi, newlib and its libstdc++ when missing.
# Usage: scripts/firmware_check.sh [build-dir] [report-file]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-fw}
report=${2:-docs/performance/firmware.txt}
start=$SECONDS
# The commit measured (HELICONTROL_COMMIT names it for a tree exported without .git).
commit=${HELICONTROL_COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
if git rev-parse --git-dir >/dev/null 2>&1 && ! git diff --quiet HEAD -- include; then commit="$commit (include/ modified)"; fi

bash scripts/install_deps.sh gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi \
  libstdc++-arm-none-eabi-dev libstdc++-arm-none-eabi-newlib

# Calls a control step may make: single-precision libm (sqrtf only on its errno path: GCC emits
# vsqrt.f32 and calls sqrtf for a negative argument) and the block moves GCC emits for copies.
step_allowed="sinf cosf sincosf sqrtf floorf atan2f asinf expf memcpy memset memmove"
# Additionally allowed outside the steps (construction, validation messages, vtables):
#   snprintf           ConfigError messages (fixed buffers)
#   sqrt               double-precision construction checks (time scales, observer poles)
#   _ZdlPvj            operator delete, referenced by the deleting destructors in the vtables
#   acosf              the thrust-margin tilt limit of DI-ENMPC, computed once at construction
#                      (control/di_enmpc_refinements.hpp)
# (malloc, free and __cxa_guard_*, once needed by Eigen's blocked LU in the gain computation, are no
# longer referenced since the library solves its small systems itself, core/small_lu.hpp: an image
# without a heap links.)
init_allowed="snprintf sqrt _ZdlPvj acosf"

cpu_flags=(-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard)
# EIGEN_DONT_VECTORIZE: the M7 has no SIMD unit Eigen could use; stating it keeps Eigen from
#   guessing, and Eigen then drops its 16-byte over-alignment of fixed-size objects (a layout
#   change: a whole firmware image must use the same setting).
# EIGEN_NO_MALLOC: any Eigen heap allocation asserts (a debug firmware build stops there).
# NDEBUG: a release firmware build (no __assert_func, no file-name strings).
# -ffunction-sections: one section per function, so each step's size can be read off.
flags=(-std=c++17 "${cpu_flags[@]}" -O2 -fno-exceptions -fno-rtti -ffunction-sections -fdata-sections
       -DNDEBUG -DEIGEN_NO_MALLOC -DEIGEN_DONT_VECTORIZE
       -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Wconversion -Werror
       -Iinclude -isystem /usr/include/eigen3)
mkdir -p "$build" "$(dirname "$report")"
obj=$build/float_controllers_m7.o
compile_start=$SECONDS
arm-none-eabi-g++ "${flags[@]}" -c tests/firmware/float_controllers.cpp -o "$obj"
compile_s=$((SECONDS - compile_start))

arm-none-eabi-objdump -dr --no-show-raw-insn "$obj" >"$build/float_controllers_m7.dis"
arm-none-eabi-nm -S -t d "$obj" >"$build/float_controllers_m7.nm"
undefined=$(arm-none-eabi-nm -u "$obj" | awk '{print $NF}' | sort -u | tr '\n' ' ')

# Call graph from the disassembly: function -> callee (direct calls and tail calls), per-function
# instruction counts, double-precision instructions and indirect calls.
awk -v entries="hc_fw_di_enmpc_step hc_fw_enmpc_step hc_fw_dob_csmc_step hc_fw_cascaded_pid_step" \
    -v step_allowed="$step_allowed" -v nmfile="$build/float_controllers_m7.nm" '
  BEGIN {
    while ((getline line < nmfile) > 0) {
      n = split(line, f, " ")
      if (n == 4 && (f[3] == "T" || f[3] == "t" || f[3] == "W" || f[3] == "w")) size[f[4]] = f[2] + 0
    }
    split(step_allowed, a, " "); for (i in a) allowed[a[i]] = 1
  }
  # A constructor or destructor may be emitted once under two names (C1/C2 aliases): the section
  # carries one name, the label the other; both name the same code.
  /^Disassembly of section \.text\./ { sec = substr($4, 7, length($4) - 7); next }
  /^[0-9a-f]+ <.*>:$/ { fn = substr($2, 2, length($2) - 3); defined[fn] = 1; if (sec != "") alias[sec] = fn; next }
  fn != "" && /^ +[0-9a-f]+:\t/ {
    insn[fn]++
    if ($0 ~ /\.f64/) f64[fn]++
    if ($0 ~ /\tblx?\tr[0-9]/ || $0 ~ /\tblx\t(r|ip|lr)/) indirect[fn]++
  }
  fn != "" && /R_ARM_THM_(CALL|JUMP24|JUMP19)/ { callee = $NF; sub(/[+-]0x[0-9a-f]+$/, "", callee); edge[fn, callee] = 1; callees[fn] = callees[fn] " " callee }
  END {
    bad = 0
    n_entries = split(entries, e, " ")
    for (k = 1; k <= n_entries; k++) {
      delete seen; delete ext
      queue[1] = e[k]; qn = 1; seen[e[k]] = 1
      for (q = 1; q <= qn; q++) {
        m = split(callees[queue[q]], c, " ")
        for (j = 1; j <= m; j++) {
          callee = c[j]
          if (!(callee in defined) && (callee in alias)) callee = alias[callee]
          if (callee in seen) continue
          seen[callee] = 1
          if (callee in defined) queue[++qn] = callee; else ext[callee] = 1
        }
      }
      bytes = 0; ninsn = 0; nf64 = 0; nind = 0; nfun = 0
      for (s in seen) if (s in defined) { nfun++; bytes += size[s]; ninsn += insn[s]; nf64 += f64[s]; nind += indirect[s] }
      calls = ""; for (x in ext) calls = calls " " x
      printf "step %s: %d functions, %d bytes of code, %d instructions (static), %d double-precision instructions, %d indirect calls; entry function alone %d bytes\n", e[k], nfun, bytes, ninsn, nf64, nind, size[e[k]]
      printf "  library calls:%s\n", calls
      for (x in ext) if (!(x in allowed)) { printf "  FAIL: %s calls %s (not an allowed step call)\n", e[k], x; bad = 1 }
      if (nf64 > 0) { printf "  FAIL: %s executes double-precision instructions\n", e[k]; bad = 1 }
      if (nind > 0) printf "  note: %s makes indirect calls\n", e[k]
    }
    exit bad
  }' "$build/float_controllers_m7.dis" >"$build/steps.txt" && steps_ok=1 || steps_ok=0

status=0
{
  echo "# Cortex-M7 cross-compile of tests/firmware/float_controllers.cpp (scripts/firmware_check.sh)"
  echo "commit: $commit"
  echo "compiler: $(arm-none-eabi-g++ --version | head -1)"
  echo "flags: ${flags[*]}"
  echo "compile time: ${compile_s} s"
  echo
  echo "## object size (arm-none-eabi-size)"
  arm-none-eabi-size "$obj" | sed "s#$build/##"
  echo
  echo "## step functions (closure of direct calls from each entry point)"
  cat "$build/steps.txt"
  echo
  echo "## undefined symbols of the object"
  echo "$undefined"
  soft=$(tr ' ' '\n' <<<"$undefined" | grep '^__aeabi_d' || true)
  if [ -n "$soft" ]; then
    echo "FAIL: soft-double helpers: $(tr '\n' ' ' <<<"$soft")"
    status=1
  else
    echo "no soft-double helper (__aeabi_d*)"
  fi
  unexpected=""
  for s in $undefined; do
    case " $step_allowed $init_allowed " in *" $s "*) ;; *) unexpected="$unexpected $s" ;; esac
  done
  if [ -n "$unexpected" ]; then
    echo "FAIL: unexpected library calls:$unexpected"
    status=1
  else
    echo "every library call is in the allowed lists (step: $step_allowed; construction: $init_allowed)"
  fi
  if [ "$steps_ok" -ne 1 ]; then status=1; fi
  echo
  echo "result: $([ $status -eq 0 ] && echo PASS || echo FAIL)"
} >"$report"
cat "$report"
echo "firmware_check: wrote $report in $((SECONDS - start)) s"
exit $status
