#!/bin/bash
# Hardware-in-loop on vcan: builds an initramfs (static busybox, the CAN modules of the Debian
# kernel, can-utils, the project's binaries and the libraries ldd lists), boots it with
# qemu-system-x86_64 (TCG; -enable-kvm hangs on these machines) and runs tests/hil/scenarios.sh
# inside. The controller is the firmware itself: BUILD/bin/tandem-sim run --config config/vcan.yaml
# (copied to /config/vcan.yaml in the guest, run from /; its arms are the socketcan backend's
# simulated ones, which the production `tandem` does not have), and BUILD/bin/tandem (production)
# with the arms on CAN in the arms_can scenario. Prints one `HIL name PASS|FAIL detail`
# line per scenario and exits 0 when all pass, 1 when any fails, 77 (ctest skip) only when QEMU
# or a bootable kernel is missing, or when the binaries were built for the host CPU.
#
#   tests/hil/run_hil.sh --bin BUILD/bin   (targets tandem, tandem-sim, tandem-drive-sim,
#                                           tandem-candump-check, tandem-can-storm)
#                        [--config config/vcan.yaml] [--work DIR] [--only SCENARIO]
#                        [--scenarios FILE] [--native-arch] [--install-deps]
set -u
here=$(cd "$(dirname "$0")" && pwd)
bin="" work="" only="" install=0 native=0
config=$here/../../config/vcan.yaml scenarios=$here/scenarios.sh
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --scenarios) scenarios=$2; shift 2 ;;
    --native-arch) native=1; shift ;;
    --install-deps) install=1; shift ;;
    *) echo "run_hil.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -n "$bin" ] || { echo "run_hil.sh: --bin BUILD/bin is required" >&2; exit 2; }
work=${work:-$(mktemp -d)}
pkgs="qemu-system-x86 linux-image-amd64 busybox-static can-utils"
if [ $install = 1 ]; then
  apt-get install -y --no-install-recommends $pkgs >/dev/null || { echo "run_hil.sh: apt-get install $pkgs failed" >&2; exit 1; }
fi
skip() { echo "HIL SKIP: $*"; exit 77; }
# -march=native code (AVX-512 on some CI hosts) is not guaranteed to run under QEMU's TCG.
[ $native = 0 ] || skip "built with TANDEM_NATIVE_ARCH=ON (host-specific instructions); the HIL needs the portable build (cmake --preset release)"
[ -f "$config" ] || { echo "run_hil.sh: --config $config: no such file" >&2; exit 2; }
command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 not installed (apt-get install $pkgs, or run with --install-deps)"
# A kernel whose modules are installed (the running kernel may be a different one).
kver=""
for k in $(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V -r); do
  v=${k#/boot/vmlinuz-}
  [ -f /lib/modules/$v/kernel/drivers/net/can/vcan.ko ] && { kver=$v; break; }
done
[ -n "$kver" ] || skip "no /boot/vmlinuz-* with CAN modules under /lib/modules (apt-get install linux-image-amd64)"
[ -r /boot/vmlinuz-$kver ] || skip "/boot/vmlinuz-$kver not readable"
for t in candump cansend cangen; do
  command -v $t >/dev/null || { echo "run_hil.sh: $t missing (apt-get install can-utils)" >&2; exit 1; }
done
[ -x /bin/busybox ] && file -L /bin/busybox | grep -q static || { echo "run_hil.sh: /bin/busybox is not static (apt-get install busybox-static)" >&2; exit 1; }
for b in tandem tandem-sim tandem-drive-sim tandem-candump-check tandem-can-storm; do
  [ -x "$bin/$b" ] || { echo "run_hil.sh: $bin/$b not built (cmake --build ... --target $b)" >&2; exit 1; }
done

root=$work/initramfs
rm -rf "$root"; mkdir -p "$root"/{bin,sbin,usr/bin,proc,sys,dev,tmp,lib/can,config}
cp /bin/busybox "$root/bin/busybox"
copy_with_libs() {  # FILE -> /usr/bin, and its libraries at their own paths
  cp "$1" "$root/usr/bin/"
  ldd "$1" | awk '/=>/ {print $3} /^\s*\/lib/ {print $1}' | while read -r lib; do
    [ -f "$lib" ] || continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
}
for t in candump cansend cangen; do copy_with_libs "$(command -v $t)"; done
for b in tandem tandem-sim tandem-drive-sim tandem-candump-check tandem-can-storm; do copy_with_libs "$bin/$b"; done
cp "$config" "$root/config/vcan.yaml"
# The guest runs config/vcan.yaml with its timing tolerances widened and the MLP swapped for the
# constant-velocity predictor: TCG on a shared 2-core host delays the loop by up to ~150 ms (one
# vCPU; up to 2.5 s with two), which the firmware's limits (tens of ms) rightly call a fault, and
# runs the 50-step MLP rollout in ~5.5 ms (median, in-guest), longer than the 5 ms period. Every other key is the file's own;
# the MLP's timing is measured on the host (tests/timing/jitter.sh, docs/timing.md).
widen_in() {  # FILE KEY FROM TO: exactly one line `KEY: FROM` must exist in FILE
  n=$(grep -cE "^ +$2: +$3( |\$)" "$1")
  [ "$n" = 1 ] || { echo "run_hil.sh: $(basename "$1"): expected one line '$2: $3' to change for the guest, found $n" >&2; exit 2; }
  sed -i -E "s|^( +$2: +)$3( \|\$)|\1$4\2|" "$1"
}
widen_tcg() {  # FILE
  widen_in "$1" missed_heartbeats 10 200
  widen_in "$1" missed_periods 3 400
  widen_in "$1" stop_retry_us 1000 5000
  widen_in "$1" max_joint_age_ms 20 1000
  widen_in "$1" max_base_age_ms 20 1000
  widen_in "$1" max_tpdo_age_ms 20 1000
  widen_in "$1" max_consecutive_overruns 3 400
  widen_in "$1" sdo_timeout_ms 50 500   # 18 drives served by TCG processes: an SDO answer may take longer
  widen_in "$1" predictor float constant_velocity
  # The base's acceleration over 200 ms instead of 50 ms (the limit stays 3 m/s^2): under a
  # loaded host the simulated robot fell 60-110 ms behind, its wheel readings froze and then
  # caught up in one go, and over 50 ms that catch-up read as 4-6 m/s^2 (base_accel_limit in
  # the robot tasks, 18 Dec 2026). A real drive does not fall behind its SYNCs.
  widen_in "$1" accel_window_ticks 10 40
}
widen() { widen_in "$root/config/vcan-tcg.yaml" "$@"; }
cp "$config" "$root/config/vcan-tcg.yaml"
widen_tcg "$root/config/vcan-tcg.yaml"
# config/robot.yaml itself, for the scenarios with every drive on CAN (arms_can, the joint
# faults, the tasks): only what the guest cannot have is changed, each line checked to exist
# once: its three interfaces are the guest's vcan0-2 (robot: can0-2), the control socket is in
# /tmp without a group (the guest has no `tandem` group), the model is the tree's (the package
# installs it under /usr/share), and the TCG widenings above. Everything else runs as on the
# robot: realtime required at SCHED_FIFO 80 on CPU 1 with memory locked, the watchdog device
# (softdog in the guest), the drives' reaction to a lost master, the grip span check.
robot_cfg=$root/config/robot-tcg.yaml
cp "$here/../../config/robot.yaml" "$robot_cfg"
widen_in "$robot_cfg" interface can0 vcan0
widen_in "$robot_cfg" interface can1 vcan1
widen_in "$robot_cfg" interface can2 vcan2
widen_in "$robot_cfg" socket_path /run/tandem/ctl.sock /tmp/tandem-robot.sock
widen_in "$robot_cfg" socket_group tandem '""'
widen_in "$robot_cfg" path /usr/share/tandem/models/default.tdm config/models/default.tdm
widen_tcg "$robot_cfg"
mkdir -p "$root/config/models"
cp "$here/../../config/models/default.tdm" "$root/config/models/"
# The nominal scenario's stand-in for the human on the table: nothing else moves the socketcan
# backend's simulated arms, so without it follow mode commands zero wheel speed and the
# follow check compares zeros. 2.5 N forward and 2.5 N down on each gripper displaces it
# ~32 mm forward and ~0 vertically (the nominal pose's Cartesian compliance under the hold
# stiffness), so follow mode asks up to (32 - 2) mm * 6/s = ~0.18 m/s (~2.0 rad/s per wheel measured), from
# 3 s to 9 s after start-up (ramped over 0.5 s; the run lasts at least 10 s), well after the
# drives are enabled and before the end-of-run stop ramp. Only the nominal scenario runs it: the
# fault scenarios judge their reactions from rest, as before.
# The panel scenario's config: the operator's panel as CANopen node 10 next to the socket, its
# timeout widened for TCG like the heartbeat consumer.
grep -q '^  socket_group: ' "$root/config/vcan-tcg.yaml" || { echo "run_hil.sh: $config: no operator.socket_group line to add the panel after" >&2; exit 2; }
sed -e 's/^  socket_group: .*/&\n  panel_node_id: 10\n  panel_timeout_ms: 2000/' \
  "$root/config/vcan-tcg.yaml" > "$root/config/vcan-tcg-panel.yaml"
grep -q '^hil_push:' "$root/config/vcan-tcg.yaml" && { echo "run_hil.sh: $config: has a hil_push block already (the harness adds its own)" >&2; exit 2; }
cp "$root/config/vcan-tcg.yaml" "$root/config/vcan-tcg-push.yaml"
cat >> "$root/config/vcan-tcg-push.yaml" <<'PUSH'

hil_push:                    # added by tests/hil/run_hil.sh for the nominal scenario
  force_n: [2.5, 0.0, -2.5]  # on each gripper, URDF base frame
  start_s: 3.0
  stop_s: 9.0
  ramp_s: 0.5
PUSH
# The arms_can scenario's config: the robot's layout, every joint a CiA 402 drive on its arm's
# bus (vcan1 left, vcan2 right: config/robot.yaml's node ids), served by tandem-drive-sim.
# Its loop runs at SCHED_FIFO 80 as on the robot (config/robot.yaml): there the drives are
# separate hardware; in the guest's one vCPU three drive processes and candump share the CPU
# with it, and at equal priority they took its tick compute from ~1 ms to ~7 ms (median).
grep -q '^  source: simulated$' "$root/config/vcan-tcg.yaml" || { echo "run_hil.sh: $config: no arms.source: simulated line to put the arms on CAN" >&2; exit 2; }
grep -qE '^  sched_fifo_priority: 0( |$)' "$root/config/vcan-tcg.yaml" || { echo "run_hil.sh: $config: no loop.sched_fifo_priority: 0 line to raise for arms_can" >&2; exit 2; }
# The grip span check on (vcan.yaml has none: no table there): the drive side has no table
# either, but both arms get the same push, so their distance holds while the drives keep up;
# the joint_frozen scenario is judged by it.
grep -qE '^  max_grip_span_change_m: 0( |$)' "$root/config/vcan-tcg.yaml" || { echo "run_hil.sh: $config: no safety.max_grip_span_change_m: 0 line to turn on for arms_can" >&2; exit 2; }
sed -e 's/^  source: simulated$/  source: can\n  left:\n    interface: vcan1\n  right:\n    interface: vcan2/' \
    -E -e 's/^(  sched_fifo_priority: )0( |$)/\180\2/' \
    -E -e 's/^(  max_grip_span_change_m: )0( |$)/\10.01\2/' \
  "$root/config/vcan-tcg.yaml" > "$root/config/vcan-tcg-arms.yaml"
# The sigstop scenario's config: the nominal push plus the Linux watchdog device (softdog in the
# guest, loaded with soft_noboot=1 so it logs instead of rebooting the guest), 3 s: after the
# drives' heartbeat consumer (2 s here), so the capture shows both layers in order.
grep -q '^  shutdown_timeout_ms: ' "$root/config/vcan-tcg.yaml" || { echo "run_hil.sh: $config: no watchdog.shutdown_timeout_ms line to add the device after" >&2; exit 2; }
sed -e 's/^  shutdown_timeout_ms: .*/&\n  device: \/dev\/watchdog\n  device_timeout_s: 3/' \
  "$root/config/vcan-tcg-push.yaml" > "$root/config/vcan-tcg-sigstop.yaml"
[ -e "$root/lib64/ld-linux-x86-64.so.2" ] || { mkdir -p "$root/lib64"; cp -L /lib64/ld-linux-x86-64.so.2 "$root/lib64/"; }
m=/lib/modules/$kver/kernel
for ko in drivers/net/can/dev/can-dev.ko net/can/can.ko net/can/can-raw.ko drivers/net/can/vcan.ko \
          drivers/watchdog/watchdog.ko drivers/watchdog/softdog.ko; do
  [ -f "$m/$ko" ] || { echo "run_hil.sh: $m/$ko missing (the kernel's modules)" >&2; exit 1; }
  cp "$m/$ko" "$root/lib/can/"
done
cp "$scenarios" "$root/bin/scenarios.sh"
cp "$(dirname "$scenarios")/scenarios_robot.sh" "$root/bin/scenarios_robot.sh"
cat > "$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
for m in can-dev can can-raw vcan watchdog; do insmod /lib/can/\$m.ko || echo "HIL-ERROR insmod \$m"; done
insmod /lib/can/softdog.ko soft_noboot=1 || echo "HIL-ERROR insmod softdog"
for i in vcan0 vcan1 vcan2; do  # the wheel bus and one bus per arm
  ip link add dev \$i type vcan && ip link set up \$i || echo "HIL-ERROR \$i"
  ifconfig \$i txqueuelen 1000
done
echo; echo "HIL-BOOTED \$(uname -r)"
cd / && sh /bin/scenarios.sh "$only"
poweroff -f
INIT
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$work/init.cpio.gz"

console=$work/console.log
start=$(date +%s)
# Two vCPUs (multi-threaded TCG: one host thread each), with the TSC trusted as clocksource
# (tsc=reliable): without it the guest kernel finds the TCG TSCs unsynchronised and falls back
# to the emulated HPET, and the firmware then saw wake-up delays of up to 2.5 s on a loaded host
# (load average 7). Measured 17 Dec 2026, 17 scenarios: one vCPU left the guest 13-30 % idle
# on a quiet host and 1-6 % on a slower one, where the arms-on-CAN scenarios failed; two vCPUs
# with tsc=reliable left it 54-62 % idle (quiet host) and 32-41 % with a busy loop beside QEMU
# on the host's two cores, the arms' drive lag p99 2-4 ms and 9-14 ms, every scenario passing.
# HIL_SMP=1 brings back the old guest (for comparison).
smp=${HIL_SMP:-2}
timeout 900 qemu-system-x86_64 -accel tcg,thread=multi -cpu max -smp $smp -m 512 -nographic -no-reboot -net none \
  -kernel /boot/vmlinuz-$kver -initrd "$work/init.cpio.gz" \
  -append "console=ttyS0 quiet panic=-1 tsc=reliable clocksource=tsc" > "$console" 2>&1
qrc=$?
elapsed=$(( $(date +%s) - start ))
tr -d '\r' < "$console" > "$console.txt"
sed -n '/HIL-BOOTED /,$p' "$console.txt" | grep -v '^drive t=' | head -n 600 >&2
if ! grep -q 'HIL-BOOTED ' "$console.txt"; then
  echo "HIL FAIL: the guest did not boot (qemu rc=$qrc); console in $console.txt"
  exit 1
fi
fail=0 n=0
while read -r _ name verdict detail; do
  n=$((n + 1))
  echo "HIL $name $verdict $detail"
  [ "$verdict" = PASS ] || fail=1
done < <(grep '^HIL-RESULT ' "$console.txt")
grep -q '^HIL-DONE' "$console.txt" || { echo "HIL FAIL: scenarios did not finish (qemu rc=$qrc, ${elapsed}s; timeout?)"; fail=1; }
[ $n -gt 0 ] || fail=1
echo "HIL scenarios=$n elapsed_s=$elapsed kernel=$kver result=$([ $fail = 0 ] && echo PASS || echo FAIL)"
exit $fail
