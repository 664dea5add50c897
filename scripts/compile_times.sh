#!/usr/bin/env bash
# Compile time and peak memory of a user's program and of every public header (docs/performance.md,
# "Compile time"), one compile at a time, with the flags a user's release build would have:
#   1. examples/fly_all_controllers.cpp, the one-file program that includes the three controllers,
#      their tuned presets, the simulator and the scenario presets, and flies each controller once,
#      at -O2, five times, with their median (the target: <= 15 s and <= 1 GB on the 2-core
#      development machine), and at -O0;
#   2. each header of include/helicontrol alone, with every class template it defines explicitly
#      instantiated for double (all their non-template member functions compiled), plus the free
#      function templates listed below, at -O2.
# Writes docs/performance/compile_times.txt (or $1). Seconds are wall time (GNU time %e) and the
# compiler's CPU time in user mode (%U), memory is its peak resident set (%M). Takes about four minutes; run it on an idle machine.
# Usage: scripts/compile_times.sh [report-file]
set -euo pipefail
cd "$(dirname "$0")/.."
report=${1:-docs/performance/compile_times.txt}
bash scripts/install_deps.sh time
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
commit=${HELICONTROL_COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
if git rev-parse --git-dir >/dev/null 2>&1 && ! git diff --quiet HEAD -- include examples; then
  commit="$commit (include/ or examples/ modified)"
fi
cxx=${CXX:-g++}
flags=(-std=c++17 -Wall -Wextra -Wpedantic -Wshadow -Iinclude -isystem /usr/include/eigen3)

# measure <label> <opt> <source>: one compile, appended to the table.
measure() {
  local label=$1 opt=$2 src=$3
  /usr/bin/time -f "%e %U %M" -o "$work/time" "$cxx" "${flags[@]}" "$opt" -c "$src" -o "$work/out.o"
  read -r secs user kb <"$work/time"
  printf '%-58s %-4s %7.2f s %7.2f s %7.0f MB\n' "$label" "$opt" "$secs" "$user" "$((kb / 1024))" | tee -a "$work/table"
}

# Free function templates instantiated besides the class templates (header -> declarations).
declare -A extra=(
  [control/enmpc_gains.hpp]='template Expected<Vec2<double>> enmpc_gains<2, 0, double>(double, const char*);
template Expected<Vec4<double>> enmpc_gains<4, 1, double>(double, const char*);
template ConfigError validate_sampled_error_dynamics<4, double>(const Vec4<double>&, double, const char*, double);
template Expected<EnmpcLyapunovWeights<double>> enmpc_lyapunov_weights<double>(double, const char*);'
  [control/time_scale.hpp]='template Expected<TimeScaleReport<double>> check_time_scales<double>(const TimeScaleParams<double>&);
template Expected<DiTimeConstants<double>> di_time_constants<double>(const Vec3<double>&, const Mat3<double>&);'
  [model/control_model.hpp]='template ModelStatus translational_dynamics<double>(const HelicopterParameters<double>&, double, const Vec3<double>&, Vec3<double>*, Mat3<double>*);
template HoverTrim<double> hover_trim<double>(const HelicopterParameters<double>&);'
  [model/kinematics.hpp]='template ModelStatus measured_euler_rates<double>(const HelicopterParameters<double>&, const Vec3<double>&, const Vec3<double>&, Vec3<double>*);'
  [core/small_lu.hpp]='template struct SmallLu<double, 3>; template struct SmallLu<double, 4>; template struct SmallLu<double, 6>;'
  [core/polynomial.hpp]='template bool schur_stable<4>(const std::array<double, 5>&);
template std::array<std::complex<double>, 4> polynomial_roots<4>(const std::array<double, 5>&);'
  [core/trig.hpp]='template SinCos<double> sincos<double>(double);'
)

{
  echo "# Compile times (scripts/compile_times.sh)"
  echo "commit: $commit"
  echo "compiler: $($cxx --version | head -1)"
  echo "flags: ${flags[*]} -O2|-O0 -c"
  echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo); load before: $(cut -d' ' -f1-3 /proc/loadavg)"
} >"$work/head"
printf '\n%-58s %-4s %9s %9s %10s\n' "translation unit" "opt" "wall" "CPU" "peak RSS" >"$work/columns"
: >"$work/table"

# The user program five times at -O2 (the target's case): the table keeps every run and the summary
# their median, because the same compile varies by up to half on this VM from one minute to the
# next, in CPU time as much as in wall time (the host, not the other core). Then once at -O0.
for run in 1 2 3 4 5; do
  measure "examples/fly_all_controllers.cpp (user program, run $run)" -O2 examples/fly_all_controllers.cpp
done
median=$(grep '(user program, run' "$work/table" | awk '{print $(NF-5)}' | sort -n | sed -n 3p)
peak=$(grep '(user program, run' "$work/table" | awk '{print $(NF-1)}' | sort -n | tail -1)
echo "user program at -O2: median of 5 runs ${median} s wall, peak ${peak} MB (target <= 15 s, <= 1 GB)" >"$work/summary"
measure "examples/fly_all_controllers.cpp (user program)" -O0 examples/fly_all_controllers.cpp

for header in $(cd include/helicontrol && ls */*.hpp | sort); do
  tu="$work/tu.cpp"
  {
    echo "#include \"helicontrol/$header\""
    # template <typename S> class|struct Name (one scalar parameter), in whatever namespace it is
    # declared: instantiate ns::Name<double> at global scope.
    awk '/^namespace [a-z_]+ \{/ { ns[++depth] = $2 } /^\}  \/\/ namespace/ { depth-- }
         match($0, /^template <typename S> (class|struct) [A-Za-z0-9_]+( final)? [:{]/) {
           split($0, w, /[ <>]+/); kind = w[4]; name = w[5]; q = ""
           for (i = 1; i <= depth; i++) q = q ns[i] "::"
           printf "template %s %s%s<double>;\n", kind, q, name }' "include/helicontrol/$header"
    if [ -n "${extra[$header]:-}" ]; then
      echo "namespace helicontrol {"
      echo "${extra[$header]}"
      echo "}  // namespace helicontrol"
    fi
  } >"$tu"
  measure "$header" -O2 "$tu"
done

mkdir -p "$(dirname "$report")"
cat "$work/head" "$work/summary" "$work/columns" "$work/table" >"$report"
echo "compile_times: wrote $report"
