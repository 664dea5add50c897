#!/usr/bin/env bash
# Prints the figures docs/robustness.md ("Refinements") quotes as the evidence of a failure
# mechanism, from one DI-ENMPC flight log (FlightLog::write_csv of `heli-sim run`):
#   - the run length, the largest true position error and the largest true tilt;
#   - the share of ticks with the translational DI's phi_d or theta_d at +-LIMIT (the attitude
#     reference limit M_t,2 = M_t,3, default 0.5 rad), and with the applied T_m at or below FLOOR N;
#   - the roll oscillation: the times of the last roll-angle peaks (local maxima of |phi| above
#     0.1 rad) with their values, and the first time the true roll rate exceeds 5 rad/s.
# Usage: scripts/log_evidence.sh LOG.csv [LIMIT] [FLOOR]
set -euo pipefail
log=$1
limit=${2:-0.5}
floor=${3:-4.5}
awk -F, -v limit="$limit" -v floor="$floor" '
NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
{
  n++
  t = $c["t"]
  ex = $c["x"] - $c["ref_x"]; ey = $c["y"] - $c["ref_y"]; ez = $c["z"] - $c["ref_z"]
  e = sqrt(ex * ex + ey * ey + ez * ez); if (e > emax) emax = e
  cp = cos($c["phi"]); ct = cos($c["theta"]); ca = cp * ct
  tilt = atan2(sqrt(1 - ca * ca), ca); if (tilt > tmax) tmax = tilt
  if (("diag_u_phi_d" in c) && (($c["diag_u_phi_d"] >= limit - 1e-6 || $c["diag_u_phi_d"] <= -limit + 1e-6) ||
      ($c["diag_u_theta_d"] >= limit - 1e-6 || $c["diag_u_theta_d"] <= -limit + 1e-6))) at_limit++
  if ($c["app_T_m"] <= floor) at_floor++
  p = $c["phi"]; a = p < 0 ? -p : p
  if (n > 2 && a1 > a2 && a1 >= a && a1 > 0.1) { peaks = peaks sprintf(" %.3f s: %+.3f;", t1, p1) }
  r = $c["dphi"]; if (first_fast == "" && (r > 5 || r < -5)) first_fast = t
  a2 = a1; a1 = a; p1 = p; t1 = t
}
END {
  printf "ticks %d (%.3f s), max position error %.3f m, max tilt %.3f rad\n", n, t, emax, tmax
  printf "phi_d or theta_d at +-%.3g rad: %d ticks (%.1f %%); applied T_m <= %.3g N: %d ticks (%.1f %%)\n",
         limit, at_limit, 100 * at_limit / n, floor, at_floor, 100 * at_floor / n
  m = split(peaks, parts, ";"); s = ""
  for (i = (m > 7 ? m - 6 : 1); i < m; ++i) s = s parts[i] ";"
  printf "last roll peaks:%s\nfirst |roll rate| > 5 rad/s: %s\n", s, first_fast == "" ? "never" : first_fast " s"
}' "$log"
