#!/usr/bin/env bash
# Imports every shared real recording (../shared/data/real-motion, README there) with
# `tandem-lab import` into dataset dirs of the trial format (tools/data/FORMAT.md):
#   OUT_DIR/kth-handover/  OUT_DIR/panda-comanip/  OUT_DIR/cmu-mocap-131/   one dir per set
#   OUT_DIR/all/                                                            all 11 recordings
#   OUT_DIR/rec_<set>_<name>/                                               one recording each
# Trial files are trials/<set>_<name>.csv; every recording is its own dyad (0..10 in the order
# below, the same id in every dir), task = set name, rep 1, follower "real", so
# leave-one-dyad-out on OUT_DIR/all is leave-one-recording-out.
# usage: tools/import_real.sh OUT_DIR [REAL_MOTION_DIR]
#   REAL_MOTION_DIR default: $TANDEM_REAL_MOTION_DIR, else ../shared/data/real-motion from the
#   repository root, else /work/shared/data/real-motion
#   tandem-lab: $TANDEM_LAB, else build/release/bin/tandem-lab in the repository root
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [[ $# -lt 1 || $# -gt 2 || $1 == -h || $1 == --help ]]; then
  sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'
  [[ $# -ge 1 && ( $1 == -h || $1 == --help ) ]] && exit 0
  exit 2
fi
out=$1
real=${2:-${TANDEM_REAL_MOTION_DIR:-}}
if [[ -z $real ]]; then
  for c in "$root/../shared/data/real-motion" /work/shared/data/real-motion; do
    if [[ -d $c ]]; then real=$c; break; fi
  done
fi
if [[ -z $real || ! -d $real ]]; then
  echo "import_real.sh: no real-motion directory (give REAL_MOTION_DIR or set TANDEM_REAL_MOTION_DIR)" >&2
  exit 2
fi
lab=${TANDEM_LAB:-$root/build/release/bin/tandem-lab}
if [[ ! -x $lab ]]; then
  echo "import_real.sh: $lab is not an executable tandem-lab (build it or set TANDEM_LAB)" >&2
  exit 2
fi

# set|name|file (relative to the real-motion dir)|import options
recordings=(
  "kth-handover|sample_a|kth-handover/sample_a/baton_pose_saved.csv|--rate-hz 120 --position x,y,z --units m --up z"
  "kth-handover|sample_b|kth-handover/sample_b/baton_pose_saved.csv|--rate-hz 120 --position x,y,z --units m --up z"
)
for i in 1 2 3 4 5 6; do
  recordings+=("panda-comanip|r$i|panda-comanip/symbol17_r$i.csv|--time-column t_s --position x_m,y_m,z_m --units m --up z")
done
for i in 1 2 3; do
  recordings+=("cmu-mocap-131|131_0$i|cmu-mocap-131/131_0$i.bvh|--units m --up y")
done

targets=("$out/all" "$out/kth-handover" "$out/panda-comanip" "$out/cmu-mocap-131")
for r in "${recordings[@]}"; do
  IFS='|' read -r set name _ _ <<<"$r"
  targets+=("$out/rec_${set}_${name}")
done
for t in "${targets[@]}"; do
  if [[ -e $t/manifest.csv ]]; then
    echo "import_real.sh: $t/manifest.csv exists; remove $out or choose another OUT_DIR" >&2
    exit 1
  fi
done

dyad=0
for r in "${recordings[@]}"; do
  IFS='|' read -r set name file opts <<<"$r"
  read -r -a opt <<<"$opts"
  for dir in "$out/all" "$out/$set" "$out/rec_${set}_${name}"; do
    args=(import --out "$dir" --append --dyad "$dyad" --task "$set" --rep 1 --follower real
          --name "${set}_${name}" "${opt[@]}" "$real/$file")
    if [[ $dir == "$out/all" ]]; then
      "$lab" "${args[@]}"
    else
      "$lab" "${args[@]}" >/dev/null
    fi
  done
  dyad=$((dyad + 1))
done
echo "import_real.sh: ${#recordings[@]} recordings -> $out/{all,kth-handover,panda-comanip,cmu-mocap-131,rec_*}"
