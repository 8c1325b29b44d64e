#!/usr/bin/env bash
# The closed-loop comparison over trained models: several tools/compare_modes.sh output
# directories, the same tasks, seeds and leaders, each run with a different model (--config
# naming it). Per task, intent's change of RMS interaction force against follow (the change of
# the means over the task's motion seeds) per model, and its mean +- sample sd over the models;
# then the same for all motion-model tasks and all recorded leaders (docs/results.md B4).
#
# usage: tools/compare_spread.sh OUT_DIR...   (markdown on stdout)
set -euo pipefail
[[ $# -ge 1 ]] || { echo "usage: tools/compare_spread.sh OUT_DIR..." >&2; exit 2; }
for d in "$@"; do
  [[ -f $d/runs.csv ]] || { echo "compare_spread.sh: '$d': no runs.csv (run tools/compare_modes.sh --out $d first)" >&2; exit 2; }
done
python3 - "$@" <<'PY'
import collections, csv, re, statistics as st, sys
dirs = sys.argv[1:]
def load(d):
    by = collections.defaultdict(lambda: collections.defaultdict(dict))  # task -> seed -> mode -> force
    faults = collections.Counter()
    for r in csv.DictReader(open(f"{d}/runs.csv")):
        m = re.match(r"(.*)_s(\d+)$", r["name"])
        task, seed = (m.group(1), int(m.group(2))) if m else (r["name"], 0)
        by[task][seed][r["mode"]] = float(r["rms_force_n"])
        faults[r["mode"]] += int(r["faults"]) > 0
    return by, faults
runs = [load(d) for d in dirs]
tasks = sorted(runs[0][0])
for d, (by, _) in zip(dirs, runs):
    if sorted(by) != tasks or any(sorted(by[t]) != sorted(runs[0][0][t]) for t in tasks):
        sys.exit(f"compare_spread.sh: {d}: other tasks or seeds than {dirs[0]}")
def change(by, names):
    f = [by[t][s]["follow"] for t in names for s in by[t]]
    i = [by[t][s]["intent"] for t in names for s in by[t]]
    return 100 * (st.mean(i) / st.mean(f) - 1)
def ms(v):
    return f"{st.mean(v):+.1f} +- {st.stdev(v):.1f} %" if len(v) > 1 else f"{v[0]:+.1f} %"
print(f"| task | intent vs follow, per model ({len(dirs)}) | mean +- sd over models |")
print("|---|---|---|")
groups = [("**all motion model tasks**", [t for t in tasks if not t.startswith("trial_")]),
          ("**all recorded leaders**", [t for t in tasks if t.startswith("trial_")])]
for name, names in [(t, [t]) for t in tasks] + groups:
    if not names:
        continue
    v = [change(by, names) for by, _ in runs]
    print(f"| {name} | " + " / ".join(f"{x:+.1f}" for x in v) + f" | {ms(v)} |")
print()
print("runs faulted (follow / intent) per model: " +
      ", ".join(f"{f['follow']} / {f['intent']}" for _, f in runs))
PY
