#!/usr/bin/env bash
# The main job: a closed-loop simulated run of one task with the shipped model, its summary and
# a plot. Installs what is missing, builds (release preset) and runs.
# Usage: tools/demo.sh [--task NAME] [--mode follow|intent|preview] [--duration S] [--seed N]
set -euo pipefail
cd "$(dirname "$0")/.."
task=hallway_left mode=intent duration=20 seed=1
while (( $# )); do
  case $1 in
    --task) task=$2; shift 2 ;;
    --mode) mode=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    *) echo "demo.sh: unknown argument '$1' (--task, --mode, --duration, --seed)" >&2; exit 2 ;;
  esac
done
tools/deps.sh base plot
cmake --preset release >/dev/null
cmake --build --preset release --target tandem-sim
out=out/demo; mkdir -p "$out"
build/release/bin/tandem-sim run --config config/sim.yaml --task "$task" --mode "$mode" \
  --duration "$duration" --seed "$seed" --log "$out/log.csv" --summary-json "$out/summary.json"
echo "== summary ($out/summary.json)"; cat "$out/summary.json"; echo
tools/plot_run.sh "$out/log.csv" "$out/run.png"
echo "== plot: $out/run.png"
