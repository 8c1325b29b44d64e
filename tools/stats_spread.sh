#!/usr/bin/env bash
# The motion statistics of docs/results.md B5 as mean +- sample sd over several `tandem-lab
# stats --out` directories (for example the synthetic study generated with three seeds), set
# `all`, filtered velocity (what predictors see).
#
# usage: tools/stats_spread.sh STATS_DIR...   (markdown on stdout)
set -euo pipefail
[[ $# -ge 1 ]] || { echo "usage: tools/stats_spread.sh STATS_DIR..." >&2; exit 2; }
for d in "$@"; do
  [[ -f $d/stats.json ]] || { echo "stats_spread.sh: '$d': no stats.json (tandem-lab stats --out $d)" >&2; exit 2; }
done
python3 - "$@" <<'PY'
import json, os, statistics as st, sys
dirs = sys.argv[1:]
sets = [json.load(open(f"{d}/stats.json"))["all"]["filtered"] for d in dirs]
def band(name, i):
    return lambda f: f[name]["fraction"][i]
def cv_norm(h):
    return lambda f: f["cv_mse"][h - 1] / (2 * f["velocity_variance"])
rows = [("duration [s]", lambda f: f["duration_s"])]
rows += [(f"speed h {k}", (lambda k: lambda f: f["speed_horizontal"][k])(k))
         for k in ("mean", "p10", "p50", "p90", "p99", "rest_fraction")]
rows += [("speed v mean", lambda f: f["speed_vertical"]["mean"]),
         ("speed v p90", lambda f: f["speed_vertical"]["p90"]),
         ("acc rms h [m/s^2]", lambda f: f["accel_rms_horizontal_mps2"]),
         ("acc rms v [m/s^2]", lambda f: f["accel_rms_vertical_mps2"])]
edges = sets[0]["bands_horizontal"]["edges_hz"]
for axis, key in (("h", "bands_horizontal"), ("v", "bands_vertical")):
    rows += [(f"band {axis} {edges[i]:g}-{edges[i + 1]:g} Hz", band(key, i)) for i in range(5)]
    rows.append((f"centroid {axis} [Hz]", (lambda key: lambda f: f[key]["centroid_hz"])(key)))
rows += [(f"cv mse h={h} [(m/s)^2]", (lambda h: lambda f: f["cv_mse"][h - 1])(h)) for h in (1, 10, 20, 50, 100)]
rows += [(f"cv_norm h={h}", cv_norm(h)) for h in (10, 20, 50, 100)]
print(f"| statistic (filtered velocity) | mean +- sd over {len(dirs)} | " + " | ".join(os.path.basename(os.path.normpath(d)) for d in dirs) + " |")
print("|---" * (len(dirs) + 2) + "|")
for name, get in rows:
    v = [get(f) for f in sets]
    spread = f"{st.mean(v):.3g} +- {st.stdev(v):.2g}" if len(v) > 1 else f"{v[0]:.3g}"
    print(f"| {name} | {spread} | " + " | ".join(f"{x:.3g}" for x in v) + " |")
PY
