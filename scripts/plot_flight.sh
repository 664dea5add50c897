#!/usr/bin/env bash
# Plots a flight log CSV (FlightLog::write_csv) to a PNG: position against reference, attitude,
# and the applied inputs. Needs gnuplot (Debian: gnuplot-nox).
# Usage: scripts/plot_flight.sh LOG.csv OUT.png [title]
set -euo pipefail
log=$1
png=$2
title=${3:-$(basename "$log" .csv)}
gnuplot <<GP
set datafile separator ","
set terminal pngcairo size 1400,1000 font "sans,10" noenhanced
set output "$png"
set key autotitle columnhead
set multiplot layout 3,2 title "$title"
set grid
set xlabel "t [s]"
set ylabel "x, y [m]"
plot "$log" using "t":"x" with lines title "x", "" using "t":"ref_x" with lines dt 2 title "x_r", \
     "" using "t":"y" with lines title "y", "" using "t":"ref_y" with lines dt 2 title "y_r"
set ylabel "z [m] (NED, up is negative)"
plot "$log" using "t":"z" with lines title "z", "" using "t":"ref_z" with lines dt 2 title "z_r"
set ylabel "roll, pitch [rad]"
plot "$log" using "t":"phi" with lines title "phi", "" using "t":"theta" with lines title "theta"
set ylabel "yaw [rad]"
plot "$log" using "t":"psi" with lines title "psi", "" using "t":"ref_psi" with lines dt 2 title "psi_r"
set ylabel "thrust [N]"
plot "$log" using "t":"app_T_m" with lines title "T_m", "" using "t":"app_T_t" with lines title "T_t"
set ylabel "flapping [rad]"
plot "$log" using "t":"app_a1s" with lines title "a1s", "" using "t":"app_b1s" with lines title "b1s"
unset multiplot
GP
echo "plot_flight: wrote $png"
