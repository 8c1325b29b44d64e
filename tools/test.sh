#!/usr/bin/env bash
# The one test command: installs what is missing, then builds and tests every preset.
# Usage: tools/test.sh [PRESET ...]   (default: release fuzz asan aarch64)
# fuzz: the libFuzzer targets only (clang), FUZZ_SECONDS (default 15) each from tests/fuzz's seeds;
# a crash or sanitizer report fails the run (reproducer under build/fuzz/fuzz/work/<target>/).
set -euo pipefail
cd "$(dirname "$0")/.."
presets=("$@")
(( ${#presets[@]} )) || presets=(release fuzz asan aarch64)
fuzz_targets=(canopen config model_file)
for p in "${presets[@]}"; do
  case $p in
    release) tools/deps.sh base torch hil timing plot npm ;;
    asan|debug) tools/deps.sh base ;;
    aarch64) tools/deps.sh base cross ;;
    fuzz) tools/deps.sh base fuzz ;;
    *) echo "test.sh: unknown preset '$p' (release, debug, asan, aarch64, fuzz)" >&2; exit 2 ;;
  esac
  echo "== test.sh: preset $p"
  cmake --preset "$p" >/dev/null
  if [[ $p == fuzz ]]; then
    # An extra clang build: only the fuzzers and the seed generator, not the whole tree.
    cmake --build --preset fuzz --target tandem-fuzz-seeds "${fuzz_targets[@]/#/fuzz_}"
    for t in "${fuzz_targets[@]}"; do
      tests/fuzz/run_fuzz.sh --bin build/fuzz/fuzz/bin --target "$t" \
        --seconds "${FUZZ_SECONDS:-15}" --work build/fuzz/fuzz/work
    done
    continue
  fi
  cmake --build --preset "$p"
  ctest --preset "$p"
  if [[ $p == release ]]; then
    # Timing is measured and reported, never asserted: the machines are shared and noisy.
    echo "== test.sh: timing jitter (loop vs cyclictest, idle and under load)"
    tests/timing/jitter.sh --seconds 10 --load --tandem build/release/bin/tandem-sim \
      || echo "== test.sh: WARNING: jitter.sh failed (rc=$?); timing was not measured"
  fi
done
echo "== test.sh: all presets passed: ${presets[*]}"
