#!/usr/bin/env bash
# Leave-one-recording-out over training seeds: per recording, the runtime guard's and the
# network's ratio to constant velocity (mean h1-50, clean set `all` and the 1 mm noise set) as
# mean +- sample sd over the runs, the runtime's against the true (zero-phase) target and fixed
# point's gap to float, and per run the worst recording and the geometric mean
# (docs/results.md B1b). Each RUN_DIR is tools/loro.sh's OUT_DIR/<variant>: rec<N>/eval/results.json.
#
# usage: tools/loro_spread.sh REAL_ALL_DIR RUN_DIR...   (markdown on stdout)
set -euo pipefail
[[ $# -ge 2 ]] || { echo "usage: tools/loro_spread.sh REAL_ALL_DIR RUN_DIR..." >&2; exit 2; }
[[ -f $1/manifest.csv ]] || { echo "loro_spread.sh: REAL_ALL_DIR '$1': no manifest.csv" >&2; exit 2; }
manifest=$1/manifest.csv
shift
for d in "$@"; do
  [[ -d $d ]] || { echo "loro_spread.sh: RUN_DIR '$d': not a directory" >&2; exit 2; }
done
python3 - "$manifest" "$@" <<'PY'
import csv, json, math, os, sys, statistics as st
manifest, dirs = sys.argv[1], sys.argv[2:]
names = {}
for r in csv.DictReader(open(manifest)):
    names.setdefault(int(r["dyad"]), os.path.splitext(os.path.basename(r["file"]))[0])
def ratio(res, s, p, key="mse"):
    return sum(res[s][p][key][:50]) / sum(res[s]["const_vel"][key][:50])
rows = []
per_seed = [[] for _ in dirs]
for d in sorted(names):
    vals = {k: [] for k in ("rt", "net", "rtn", "rtt", "fixed")}
    for i, base in enumerate(dirs):
        p = f"{base}/rec{d}/eval/results.json"
        if not os.path.exists(p):
            sys.exit(f"loro_spread.sh: {p}: missing (run tools/loro.sh for that seed first)")
        res = json.load(open(p))
        vals["rt"].append(ratio(res, "all", "runtime"))
        vals["net"].append(ratio(res, "all", "mlp_float"))
        vals["rtn"].append(ratio(res, "all_noise", "runtime"))
        vals["rtt"].append(ratio(res, "all", "runtime", "mse_true"))
        vals["fixed"].append(ratio(res, "all", "mlp_fixed") / ratio(res, "all", "mlp_float") - 1)
        per_seed[i].append(vals["rt"][-1])
    rows.append((names[d], vals))
def ms(v, scale=1, fmt=".3f", sd=".3f"):
    v = [scale * x for x in v]
    return f"{st.mean(v):{fmt}} +- {st.stdev(v):{sd}}" if len(v) > 1 else f"{v[0]:{fmt}}"
print(f"| recording | runtime, mean +- sd over {len(dirs)} seeds | runtime max | network (mlp_float) | runtime, 1 mm noise | runtime, true target | mlp_fixed vs float, % | fixed vs float, largest |")
print("|---|---|---|---|---|---|---|---|")
for n, v in rows:
    worst_fixed = max(v["fixed"], key=abs)
    print(f"| {n} | **{ms(v['rt'])}** | {max(v['rt']):.3f} | {ms(v['net'])} | {ms(v['rtn'])} | {ms(v['rtt'])} | {ms(v['fixed'], 100, '+.2f', '.2f')} | {100*worst_fixed:+.2f} % |")
for i, s in enumerate(per_seed):
    gm = math.exp(sum(math.log(x) for x in s) / len(s))
    print(f"run {i+1} ({dirs[i]}): worst runtime {max(s):.3f}, geometric mean {gm:.3f}, recordings > 1.000: {sum(1 for x in s if x > 1.0005)}")
PY
