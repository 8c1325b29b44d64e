#!/usr/bin/env bash
# Installs what tandem needs from Debian 12 packages, only what is missing.
# Usage: tools/deps.sh [base] [torch] [cross] [hil] [timing] [fuzz] [plot] [npm]
set -euo pipefail
declare -A groups=(
  [base]="build-essential cmake libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp-dev systemd"
  [torch]="libtorch-dev libopenblas0-pthread"
  [cross]="g++-aarch64-linux-gnu qemu-user-static"
  [hil]="qemu-system-x86 linux-image-amd64 busybox-static can-utils cpio kmod"
  [timing]="rt-tests stress-ng"
  [fuzz]="clang libclang-rt-14-dev"
  [plot]="gnuplot-nox"
  # tests/hil/npm_peer: node, npm, and node's headers (the socketcan addon is built against them)
  [npm]="nodejs npm libnode-dev"
)
want=()
for g in "${@:-base}"; do
  [[ -n "${groups[$g]+x}" ]] || { echo "deps.sh: unknown group '$g' (known: ${!groups[*]})" >&2; exit 2; }
  # A node of another origin (e.g. nodesource's nodejs, which has npm and the headers but
  # conflicts with Debian's npm package) is as good: only a missing one is installed.
  if [[ $g == npm ]] && command -v node >/dev/null && command -v npm >/dev/null &&
     [[ -f /usr/include/node/node.h ]]; then continue; fi
  for p in ${groups[$g]}; do want+=("$p"); done
done
cross_arm64=0
for g in "$@"; do [[ $g == cross ]] && cross_arm64=1; done
missing=()
for p in "${want[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
arm_missing=()
if [[ $cross_arm64 == 1 ]]; then
  # libyaml-cpp-dev is not multi-arch co-installable: the target gets the runtime library only.
  for p in libgtest-dev:arm64 libyaml-cpp0.7:arm64; do dpkg -s "$p" >/dev/null 2>&1 || arm_missing+=("$p"); done
fi
if (( ${#missing[@]} + ${#arm_missing[@]} == 0 )); then exit 0; fi
SUDO=""; [[ $(id -u) == 0 ]] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
if (( ${#arm_missing[@]} )); then
  dpkg --print-foreign-architectures | grep -qx arm64 || $SUDO dpkg --add-architecture arm64
fi
echo "deps.sh: installing ${missing[*]} ${arm_missing[*]}"
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" "${arm_missing[@]}"
