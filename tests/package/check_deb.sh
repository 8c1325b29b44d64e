#!/usr/bin/env bash
# The Debian package of a build tree: built with cpack, inspected, installed into a scratch root
# with dpkg (maintainer scripts run chrootless, see config/debian/postinst), its unit checked by
# `systemd-analyze verify` (clean: no output at all), its config checked by the packaged binary,
# then removed and purged. Usage: check_deb.sh BUILD_DIR ARCH [EMULATOR...]   (ARCH amd64|arm64)
set -uo pipefail
build=$1 arch=$2; shift 2
emulator=("$@")
work=$(mktemp -d /tmp/tandem_deb.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL [package $arch]: $*" >&2; exit 1; }

(cd "$build" && cpack -G DEB -B "$work/out" >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; fail "cpack"; }
deb=$(ls "$work"/out/tandem_*_"$arch".deb 2>/dev/null | head -n 1)
[[ -f $deb ]] || fail "no tandem_*_$arch.deb in $work/out ($(ls "$work/out"))"
[[ $(dpkg-deb -f "$deb" Package) == tandem ]] || fail "package name"
[[ $(dpkg-deb -f "$deb" Architecture) == "$arch" ]] || fail "architecture $(dpkg-deb -f "$deb" Architecture)"
dpkg-deb -c "$deb" >"$work/files"
for f in ./usr/bin/tandem ./lib/systemd/system/tandem.service ./etc/tandem/robot.yaml \
         ./usr/share/tandem/models/default.tdm ./usr/share/doc/tandem/deployment.md \
         ./lib/udev/rules.d/60-tandem-watchdog.rules; do
  grep -q " $f\$" "$work/files" || fail "missing $f"
done
# Nothing from the simulator's tools or the lab: the firmware and its files only.
! grep -qE 'tandem-lab|tandem-drive-sim|tandem-bench' "$work/files" || fail "a tool in the package"
# Listed to a file first: `grep -q` in the pipe quits at the first match, tar then dies of
# SIGPIPE and pipefail would call that a missing conffiles now and then.
dpkg-deb --ctrl-tarfile "$deb" | tar -t >"$work/control_files" || fail "control archive of $deb"
grep -q '^./conffiles$' "$work/control_files" || fail "no conffiles"

root=$work/root
mkdir -p "$root/var/lib/dpkg/info" "$root/var/lib/dpkg/updates"
touch "$root/var/lib/dpkg/status"
force=(--force-script-chrootless --force-depends --force-not-root)
[[ $arch == "$(dpkg --print-architecture)" ]] || force+=(--force-architecture)
dpkg --root="$root" "${force[@]}" -i "$deb" >"$work/install.log" 2>&1 || { cat "$work/install.log"; fail "dpkg -i"; }
grep -q '^Status: install ok installed' <<<"$(dpkg --root="$root" -s tandem)" || fail "not installed"
want_machine=$([[ $arch == arm64 ]] && echo AArch64 || echo X86-64)
grep -q "Machine:.*$want_machine" <<<"$(readelf -h "$root/usr/bin/tandem")" || fail "binary is not $want_machine"

# systemd needs its own targets in the root to resolve the unit's dependencies.
cp -n /lib/systemd/system/*.target /lib/systemd/system/*.slice "$root/lib/systemd/system/" 2>/dev/null
out=$(systemd-analyze verify --root="$root" "$root/lib/systemd/system/tandem.service" 2>&1); rc=$?
[[ $rc == 0 && -z $out ]] || fail "systemd-analyze verify (rc $rc): $out"

# The udev rules parse (udevadm verify exists from systemd 253 on; Debian 12 has 252: checked
# where available).
if udevadm verify --help >/dev/null 2>&1; then
  out=$(udevadm verify "$root/lib/udev/rules.d/60-tandem-watchdog.rules" 2>&1) || fail "udevadm verify: $out"
fi

# The installed config, read by the installed binary, with the installed model path.
cfg_out=$("${emulator[@]}" "$root/usr/bin/tandem" check-config "$root/etc/tandem/robot.yaml" 2>&1) || fail "check-config: $cfg_out"
grep -q '^  path: /usr/share/tandem/models/default.tdm' "$root/etc/tandem/robot.yaml" || fail "model path"

dpkg --root="$root" "${force[@]}" -r tandem >"$work/remove.log" 2>&1 || { cat "$work/remove.log"; fail "dpkg -r"; }
[[ ! -e $root/usr/bin/tandem && -e $root/etc/tandem/robot.yaml ]] || fail "remove: binary left or conffile gone"
dpkg --root="$root" "${force[@]}" -P tandem >"$work/purge.log" 2>&1 || fail "dpkg -P"
[[ ! -e $root/etc/tandem/robot.yaml ]] || fail "purge left the conffile"
echo "ok [package $arch] $(basename "$deb") $(stat -c %s "$deb") bytes"
