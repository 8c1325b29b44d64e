#!/bin/bash
# An independent CANopen peer (issue 12 item 4): the firmware's master against a CANopen stack
# we did not write, and our drive emulator against a master we did not write. The stack is the
# `canopen` npm package over the `socketcan` package (versions pinned by package-lock.json here);
# it runs inside the QEMU guest of the HIL tests, because the host kernel has no CAN.
#
#   run_npm_peer.sh check
#       node --check of every script here (host, no packages).
#   run_npm_peer.sh install --npm-dir DIR
#       npm ci (the pinned packages, native addons built against /usr/include/node) into DIR.
#   run_npm_peer.sh fw_master|js_master --bin BUILD/bin --npm-dir DIR --work DIR
#                   [--js-args "ARGS"] [--node-flags "FLAGS"]
#       fw_master: tandem-sim run --config fw_master.yaml (the wheel master with simulated arms:
#                  the peer plays the four wheel drives) against four js_drives.js drives;
#       js_master: js_master.js against tandem-drive-sim (nodes 1 and 2).
#       --js-args: extra arguments for js_drives.js / js_master.js (e.g. --require-mapping);
#       --node-flags: for node itself (e.g. --jitless, measured slower here).
#
# The guest boots the Debian kernel with the host's / shared read-only over 9p (virtfs) and a
# writable share for the logs (WORK/out), loads the CAN and 9p modules, creates vcan0 and runs
# guest.sh chrooted into the host tree, so node, its packages and the firmware's binaries run
# unchanged from their host paths. The verdict is taken here, on the host, from the logs.
# Exit: 0 pass, 1 fail (with the reason and the logs), 77 (ctest skip) only where run_hil.sh
# skips: no QEMU or no kernel with CAN modules. npm failing is a failure, never a skip.
set -u
here=$(cd "$(dirname "$0")" && pwd)
mode=${1:-}; shift || true
bin="" npm_dir="" work="" js_args="" node_flags=""
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --npm-dir) npm_dir=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --js-args) js_args=$2; shift 2 ;;
    --node-flags) node_flags=$2; shift 2 ;;
    *) echo "run_npm_peer.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
fail() { echo "NPM-PEER FAIL: $*"; exit 1; }
if [ "$mode" = check ]; then  # host-side, no packages needed: every script parses
  command -v node >/dev/null || fail "node not installed (tools/deps.sh npm)"
  for f in "$here"/*.js; do node --check "$f" || fail "node --check $f"; done
  bash -n "$here/guest.sh" && bash -n "$here/judge.sh" || fail "bash -n guest.sh / judge.sh"
  echo "NPM-PEER check PASS $(ls "$here"/*.js | wc -l) scripts"
  exit 0
fi
[ -n "$npm_dir" ] || { echo "run_npm_peer.sh: --npm-dir DIR is required" >&2; exit 2; }
if [ "$mode" = install ]; then
  command -v node >/dev/null && command -v npm >/dev/null ||
    fail "node/npm not installed (tools/deps.sh npm: apt-get install nodejs npm)"
  [ -f /usr/include/node/node.h ] ||
    fail "/usr/include/node/node.h missing: the socketcan addon is built against the Debian headers (apt-get install libnode-dev)"
  mkdir -p "$npm_dir"; npm_dir=$(cd "$npm_dir" && pwd)
  start=$(date +%s)
  # Installed before from the same lock file, and it loads: nothing to do.
  if cmp -s "$here/package-lock.json" "$npm_dir/installed-lock.json" &&
     NODE_PATH=$npm_dir/node_modules node -e "require('canopen'); require('socketcan')" 2>/dev/null; then
    echo "NPM-PEER install PASS (installed already from this package-lock.json: $npm_dir)"
    exit 0
  fi
  rm -f "$npm_dir/installed-lock.json"
  cp "$here/package.json" "$here/package-lock.json" "$npm_dir/"
  # --nodedir: node-gyp uses the installed headers instead of downloading them.
  if ! (cd "$npm_dir" && npm ci --nodedir=/usr --no-audit --no-fund) > "$npm_dir/npm.log" 2>&1; then
    tail -n 30 "$npm_dir/npm.log"
    fail "npm ci of canopen 6.2.1 + socketcan 4.3.1 into $npm_dir failed (log above, $npm_dir/npm.log)"
  fi
  NODE_PATH=$npm_dir/node_modules node -e "require('canopen'); require('socketcan')" 2>&1 ||
    fail "the installed packages do not load (NODE_PATH=$npm_dir/node_modules)"
  cp "$here/package-lock.json" "$npm_dir/installed-lock.json"
  echo "NPM-PEER install PASS canopen@$(node -p "require('$npm_dir/node_modules/canopen/package.json').version") socketcan@$(node -p "require('$npm_dir/node_modules/socketcan/package.json').version") $(( $(date +%s) - start ))s"
  exit 0
fi

case "$mode" in fw_master|js_master) ;; *) echo "run_npm_peer.sh: first argument: install, fw_master or js_master" >&2; exit 2 ;; esac
[ -n "$bin" ] && [ -n "$work" ] || { echo "run_npm_peer.sh: --bin and --work are required" >&2; exit 2; }
skip() { echo "NPM-PEER SKIP: $*"; exit 77; }
command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 not installed (tools/deps.sh hil)"
kver=""
for k in $(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V -r); do
  v=${k#/boot/vmlinuz-}
  [ -f /lib/modules/$v/kernel/drivers/net/can/vcan.ko ] && { kver=$v; break; }
done
[ -n "$kver" ] || skip "no /boot/vmlinuz-* with CAN modules under /lib/modules (apt-get install linux-image-amd64)"
[ -r /boot/vmlinuz-$kver ] || skip "/boot/vmlinuz-$kver not readable"
[ -x /bin/busybox ] && file -L /bin/busybox | grep -q static || fail "/bin/busybox is not static (apt-get install busybox-static)"
for b in tandem-sim tandem-drive-sim; do
  [ -x "$bin/$b" ] || fail "$bin/$b not built (cmake --build ... --target $b)"
done
[ -f "$npm_dir/node_modules/canopen/package.json" ] && [ -f "$npm_dir/node_modules/socketcan/package.json" ] ||
  fail "the npm packages are not installed in $npm_dir (run_npm_peer.sh install --npm-dir $npm_dir; ctest runs it as the fixture npm_peer_install)"
bin=$(cd "$bin" && pwd); npm_dir=$(cd "$npm_dir" && pwd)
mkdir -p "$work"; work=$(cd "$work" && pwd)
# The guest mounts a tmpfs over the shared /tmp (its own scratch space): nothing it runs may live there.
for d in "$here" "$bin" "$npm_dir" "$work"; do
  case "$d/" in /tmp/*) fail "$d is under /tmp, which the guest does not see (its /tmp is a tmpfs)" ;; esac
done
out=$work/out
rm -rf "$out" "$work/initramfs"; mkdir -p "$out" "$work/initramfs"/{bin,proc,sys,dev,host,lib/mod}
root=$work/initramfs
cp /bin/busybox "$root/bin/busybox"
m=/lib/modules/$kver/kernel
# Order matters: each after what it depends on (machine-facts.md).
mods="net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko
  drivers/virtio/virtio_ring.ko drivers/virtio/virtio.ko drivers/virtio/virtio_pci_legacy_dev.ko
  drivers/virtio/virtio_pci_modern_dev.ko drivers/virtio/virtio_pci.ko fs/netfs/netfs.ko
  fs/fscache/fscache.ko net/9p/9pnet.ko net/9p/9pnet_virtio.ko fs/9p/9p.ko"
list=""
for ko in $mods; do
  [ -f "$m/$ko" ] || fail "$m/$ko missing (the kernel's modules)"
  cp "$m/$ko" "$root/lib/mod/"; list="$list $(basename "$ko")"
done
cat > "$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
for k in $list; do insmod /lib/mod/\$k || echo "NPM-PEER-ERROR insmod \$k"; done
ip link add dev vcan0 type vcan && ip link set up vcan0 || echo "NPM-PEER-ERROR vcan0"
ifconfig vcan0 txqueuelen 1000
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144,ro host /host || echo "NPM-PEER-ERROR 9p host"
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 out /host$out || echo "NPM-PEER-ERROR 9p out"
mount -o bind /proc /host/proc; mount -o bind /sys /host/sys; mount -o bind /dev /host/dev
mount -t tmpfs tmp /host/tmp
echo "NPM-PEER-BOOTED \$(uname -r)"
chroot /host /bin/bash $here/guest.sh $mode $bin $npm_dir $out "$js_args" "$node_flags"
echo "NPM-PEER-GUEST-RC \$?"
poweroff -f
INIT
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$work/init.cpio.gz"

console=$work/console.log
start=$(date +%s)
# Two vCPUs with the TSC trusted as clocksource, as run_hil.sh (its comment has the measurements).
# With one, the JavaScript drives and the firmware shared it: on a slow CI host the loop overran
# 400 ticks in a row (loop_overrun); here the firmware's tick p99 fell from 229 ms to 9.5 ms and
# the skipped periods from 2520 to 548 of ~2960 ticks. NPM_PEER_SMP=1 brings back the old guest.
smp=${NPM_PEER_SMP:-2}
timeout 300 qemu-system-x86_64 -accel tcg,thread=multi -cpu max -smp $smp -m 1024 -nographic -no-reboot -net none \
  -kernel /boot/vmlinuz-$kver -initrd "$work/init.cpio.gz" \
  -virtfs local,path=/,mount_tag=host,security_model=none,readonly=on \
  -virtfs local,path="$out",mount_tag=out,security_model=none \
  -append "console=ttyS0 quiet panic=-1 tsc=reliable clocksource=tsc" > "$console" 2>&1
qrc=$?
elapsed=$(( $(date +%s) - start ))
tr -d '\r' < "$console" > "$console.txt"
show_logs() { for f in "$out"/*; do [ -f "$f" ] && { echo "---- $f"; grep -v '^js-drive-rate' "$f" | tail -n 40; }; done; }
grep -q 'NPM-PEER-BOOTED ' "$console.txt" || { tail -n 30 "$console.txt"; fail "the guest did not boot (qemu rc=$qrc); console in $console.txt"; }
if grep -q 'NPM-PEER-ERROR' "$console.txt"; then
  grep 'NPM-PEER-ERROR' "$console.txt"; fail "guest set-up failed (console in $console.txt)"
fi
grep -q '^NPM-PEER-GUEST-RC ' "$console.txt" || { show_logs; fail "the guest did not finish (qemu rc=$qrc, ${elapsed}s; timeout 300 s?)"; }
# The verdict, from the logs the guest wrote into WORK/out.
source "$here/judge.sh"
if judge_$mode "$out"; then
  echo "NPM-PEER $mode PASS $JUDGE_DETAIL elapsed_s=$elapsed kernel=$kver"
  exit 0
fi
show_logs
echo "NPM-PEER $mode FAIL:$JUDGE_WHY ($JUDGE_DETAIL) elapsed_s=$elapsed"
exit 1
