#!/usr/bin/env bash
# One set of several `tandem-lab eval` runs (for example the same data scored by models of
# different training seeds): per predictor the mean MSE over h1-50 against the filtered and the
# true target, and its ratio to constant velocity's, as mean +- sample sd over the runs
# (docs/results.md B6).
#
# usage: tools/eval_spread.sh SET EVAL_DIR...   (markdown on stdout; SET e.g. all, test, test_noise)
set -euo pipefail
[[ $# -ge 2 ]] || { echo "usage: tools/eval_spread.sh SET EVAL_DIR..." >&2; exit 2; }
set_name=$1
shift
for d in "$@"; do
  [[ -f $d/results.json ]] || { echo "eval_spread.sh: '$d': no results.json (tandem-lab eval --out $d)" >&2; exit 2; }
done
python3 - "$set_name" "$@" <<'PY'
import json, statistics as st, sys
name, dirs = sys.argv[1], sys.argv[2:]
runs = []
for d in dirs:
    res = json.load(open(f"{d}/results.json"))
    if name not in res:
        sys.exit(f"eval_spread.sh: {d}/results.json: no set '{name}' (has: {', '.join(k for k in res if isinstance(res[k], dict) and 'const_vel' in res[k])})")
    runs.append(res[name])
def mean50(r, p, key):
    return sum(r[p][key][:50]) / 50
def ms(v, f):
    f = f if abs(st.mean(v)) < 100 else ".3g"
    return f"{st.mean(v):{f}} +- {st.stdev(v):.2g}" if len(v) > 1 else f"{v[0]:{f}}"
have_true = all("mse_true" in r["const_vel"] for r in runs)
keys = ["mse", "mse_true"] if have_true else ["mse"]
head = " | ".join(f"{'filtered' if k == 'mse' else 'true'} target, (m/s)^2 | x const vel" for k in keys)
print(f"| {name}, mean h1-50 over {len(runs)} runs | {head} |")
print("|---" * (1 + 2 * len(keys)) + "|")
for p in runs[0]:
    if not all(p in r for r in runs):
        continue
    cells = []
    for k in keys:
        v = [mean50(r, p, k) for r in runs]
        x = [mean50(r, p, k) / mean50(r, "const_vel", k) for r in runs]
        cells += [ms(v, ".3g"), ms(x, ".3f")]
    print(f"| {p} | " + " | ".join(cells) + " |")
PY
