#!/usr/bin/env bash
# Plots one `tandem run --log` CSV: measured vs predicted table velocity, interaction force,
# base command. Columns are found by name, so the log may gain columns without breaking this.
# Usage: tools/plot_run.sh LOG.csv OUT.png
set -euo pipefail
[[ $# == 2 ]] || { echo "usage: tools/plot_run.sh LOG.csv OUT.png" >&2; exit 2; }
log=$1 out=$2
[[ -s $log ]] || { echo "plot_run.sh: '$log' is missing or empty" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "plot_run.sh: gnuplot not installed (tools/deps.sh plot); no plot" >&2; exit 1; }
gnuplot <<GP
set datafile separator ","
set terminal pngcairo size 1200,900 noenhanced
set output "$out"
set multiplot layout 3,1 title "tandem closed-loop run: $log"
set grid
set key outside right
set ylabel "velocity [m/s]"
plot "$log" using "time_s":"vx_mps" with lines lw 2 title "vx measured", \
     "" using "time_s":"pred_vx_mps" with lines dt 2 title "vx predicted", \
     "" using "time_s":"vy_mps" with lines lw 2 title "vy measured", \
     "" using "time_s":"pred_vy_mps" with lines dt 2 title "vy predicted", \
     "" using "time_s":"vz_mps" with lines lw 2 title "vz measured", \
     "" using "time_s":"pred_vz_mps" with lines dt 2 title "vz predicted"
set ylabel "interaction force [N]"
plot "$log" using "time_s":"force_left_n" with lines title "left gripper", \
     "" using "time_s":"force_right_n" with lines title "right gripper"
set ylabel "base command"
set xlabel "time [s]"
plot "$log" using "time_s":"cmd_vx_mps" with lines title "vx [m/s]", \
     "" using "time_s":"cmd_vy_mps" with lines title "vy [m/s]", \
     "" using "time_s":"cmd_wz_radps" with lines title "wz [rad/s]"
unset multiplot
GP
echo "plot_run.sh: wrote $out"
