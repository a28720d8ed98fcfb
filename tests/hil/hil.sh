#!/usr/bin/env bash
# make hil: the control loop on real SocketCAN (vcan0), judged on the host.
#
#   HIL_VM=1 (default)  boot Debian's stock kernel in qemu (TCG; KVM only if a quick probe
#                       boots), host / read-only over 9p, one writable 9p share for results,
#                       no network device; tests/hil/run-loop.sh runs inside as root.
#   HIL_VM=0            run tests/hil/run-loop.sh here (this kernel must have vcan).
#
# Then tests/hil/check.py judges the logs and prints the one summary line
#   hil: kernel=<v> bus=socketcan:vcan0 ticks=<n> rms_err_rad=<x> max_err_rad=<y> frames=<n>
#        foreign_frames_dropped=<n> lcm_channels=<n>
# Every failure says which step failed and why, and exits non-zero: a pass is never reported
# for a run that did not happen.
#
# Knobs: ROBOT (robots/two_link_planar), HIL_TICKS (ticks to run), HIL_TIMEOUT_S (VM wall limit),
#        HIL_KVM (auto|0|1), HIL_SMP (1), HIL_MEM_MB (1024), HIL_CPU (TCG model, max), HIL_KEEP_DEBS=1,
#        HIL_KERNEL_META (linux-image-amd64; linux-image-rt-amd64 boots the RT kernel),
#        HIL_SMOKE=1 (boot + vcan only; says so, and is no HIL pass), HIL_CHECK_ONLY=1 (judge
#        the last results again), HIL_NATIVE_IN_VM=1 (self-test: the HIL_VM=0 path, run inside
#        the VM), HIL_OUT (results dir, default build/hil/out).
#   HIL_VM=0 only: HIL_IF=can0 HIL_PLANT=none HIL_INJECT=0 [HIL_CLOCK=realtime] run the same
#        checks against real drives (README.md, "Deploying on a robot PC").
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD

HIL_VM=${HIL_VM:-1}
ROBOT=${ROBOT:-robots/two_link_planar}
HIL_TICKS=${HIL_TICKS:-10000}  # 10 s, as the closed-loop test: 0.5 s hold, 8 s of waypoints, 1.5 s hold
HIL_TIMEOUT_S=${HIL_TIMEOUT_S:-600}
HIL_KVM=${HIL_KVM:-auto}
HIL_SMP=${HIL_SMP:-1}   # one vCPU: the publisher never outruns the logger when the host preempts a vCPU, frame order is causal, and at most one host core is used
HIL_MEM_MB=${HIL_MEM_MB:-1024}
CACHE=$ROOT/build/hil/cache       # downloads and the unpacked kernel (kept between runs)
OUT=${HIL_OUT:-$ROOT/build/hil/out}   # this run's results (the VM's writable share)

t_start=$(date +%s.%N)
step=setup
fail() { echo "hil: FAIL step=$step: $*" >&2; exit 1; }
note() { echo "hil: $*" >&2; }
trap 'echo "hil: FAIL step=$step: command failed (exit $?) at tests/hil/hil.sh:$LINENO: $BASH_COMMAND" >&2' ERR
elapsed() { python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$1" "$(date +%s.%N)"; }

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo -n)

# --- step: the project's binaries --------------------------------------------------------
step=binaries
CFG=$ROBOT/$(basename "$ROBOT").yaml
[ -n "${HIL_SMOKE:-}" ] || [ -f "$CFG" ] || fail "no robot config $CFG"
if [ -z "${HIL_SMOKE:-}" ]; then
    for b in armctl armctl-candecode $([ "${HIL_PLANT:-armsim}" = none ] || echo armsim); do
        [ -x build/bin/$b ] || fail "build/bin/$b missing (make hil builds 'all' first; did it fail?)"
    done
fi
for t in candump cansend cangen lcm-logger; do
    command -v $t >/dev/null || fail "$t not found (Debian packages can-utils, liblcm-bin: make deps)"
done
[ -n "${HIL_SMOKE:-}" ] || [ -x .venv/bin/python ] || fail ".venv missing (make deps)"

if [ -z "${HIL_CHECK_ONLY:-}" ]; then rm -rf "$OUT"; fi
[ -n "${HIL_CHECK_ONLY:-}" ] && { [ -f "$OUT/candump.log" ] || fail "HIL_CHECK_ONLY: no earlier loop run in $OUT"; }
mkdir -p "$OUT" "$CACHE"

# --- step: debian packages (host side of the VM) -----------------------------------------
need_debs() {
    local missing=() p
    for p in "$@"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    note "installing Debian packages: ${missing[*]}"
    if ! "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
            --no-install-recommends "${missing[@]}" >"$CACHE/apt-install.log" 2>&1; then
        "${sudo_cmd[@]}" apt-get update -qq >>"$CACHE/apt-install.log" 2>&1 || true
        "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
            --no-install-recommends "${missing[@]}" >>"$CACHE/apt-install.log" 2>&1 ||
            fail "apt-get install ${missing[*]} failed (need root or passwordless sudo; see $CACHE/apt-install.log)"
    fi
}

run_native() {
    step=native-run
    note "HIL_VM=0: running on this kernel ($(uname -r))"
    local kver; kver=$(uname -r)
    echo "$kver" >"$OUT/kernel"
    # A private network namespace keeps vcan0 and the LCM traffic off the host's interfaces.
    # (vcan only, and only when the host has no vcan0 of its own to use)
    local wrap=() ifc=${HIL_IF:-vcan0}
    if [[ $ifc == vcan* ]] && ! ip link show "$ifc" >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ] &&
       unshare -n true 2>/dev/null; then
        wrap=(unshare -n env HIL_PRIVATE_NET=1)
    fi
    local rc=0
    "${wrap[@]}" env HIL_NATIVE=1 HIL_SMOKE="${HIL_SMOKE:-}" tests/hil/run-loop.sh "$ROOT" "$OUT" "$CFG" "$HIL_TICKS" \
        >"$OUT/console.log" 2>&1 || rc=$?
    echo $rc >"$OUT/rc"
    cat "$OUT/console.log" >&2
}

# --- VM path ---------------------------------------------------------------------------
kernel_fetch() {
    step=kernel-fetch
    need_debs qemu-system-x86 busybox-static cpio
    command -v qemu-system-x86_64 >/dev/null || fail "qemu-system-x86_64 not found after installing qemu-system-x86"
    [ -x /bin/busybox ] || fail "/bin/busybox (busybox-static) missing"
    local kpkg
    local meta=${HIL_KERNEL_META:-linux-image-amd64}   # or linux-image-rt-amd64: the PREEMPT_RT kernel
    kpkg=$(apt-cache depends "$meta" 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}' || true)
    if [ -z "$kpkg" ]; then
        "${sudo_cmd[@]}" apt-get update -qq >/dev/null 2>&1 || true
        kpkg=$(apt-cache depends "$meta" 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}' || true)
    fi
    [ -n "$kpkg" ] || fail "apt-cache cannot resolve the kernel package that $meta depends on (no such package, or apt-get update failed)"
    KDIR=$CACHE/$kpkg
    if [ ! -f "$KDIR/.unpacked" ]; then
        note "downloading $kpkg (apt-get download; unpacked under build/, not installed)"
        rm -rf "$KDIR" && mkdir -p "$KDIR"
        dl() { ( cd "$CACHE" && rm -f "${kpkg}"_*.deb &&
                 apt-get download -o APT::Sandbox::User=root "$kpkg" >"$CACHE/download.log" 2>&1 ); }
        # a stale package list names a version the archive no longer has: update once, retry
        dl || { "${sudo_cmd[@]}" apt-get update -qq >/dev/null 2>&1; dl; } ||
            fail "apt-get download $kpkg failed: $(grep -E '^(E|W):' "$CACHE/download.log" | tail -n 2 | tr '\n' ' ')"
        dpkg-deb -x "$CACHE/${kpkg}"_*.deb "$KDIR/root" || fail "dpkg-deb -x of $kpkg failed"
        [ -n "${HIL_KEEP_DEBS:-}" ] || rm -f "$CACHE/${kpkg}"_*.deb
        touch "$KDIR/.unpacked"
    fi
    KVER=$(ls "$KDIR/root/lib/modules" | head -n 1)
    VMLINUZ=$KDIR/root/boot/vmlinuz-$KVER
    [ -n "$KVER" ] && [ -f "$VMLINUZ" ] || fail "no vmlinuz/modules in the unpacked $kpkg"
}

initramfs_build() {
    step=initramfs
    INITRD=$CACHE/initramfs-$KVER.cpio.gz
    if [ -f "$INITRD" ] && [ "$INITRD" -nt tests/hil/initramfs-init ] && [ "$INITRD" -nt tests/hil/hil.sh ]; then
        return 0
    fi
    local d=$CACHE/initramfs-$KVER.d
    rm -rf "$d" && mkdir -p "$d"/{bin,dev,proc,sys,newroot,lib/modules}
    cp /bin/busybox "$d/bin/busybox"
    cp tests/hil/initramfs-init "$d/init" && chmod 755 "$d/init"
    # The wanted modules, in dependency order (each .ko's own depends= decides).
    local want="virtio_ring virtio virtio_pci_modern_dev virtio_pci_legacy_dev virtio_pci 9pnet 9pnet_virtio netfs fscache 9p can can-raw can-dev vcan"
    local order
    order=$(python3 - "$KDIR/root/lib/modules/$KVER" $want <<'EOF'
import os, re, sys
mdir, want = sys.argv[1], sys.argv[2:]
path = {}
for dp, _, fs in os.walk(mdir):
    for f in fs:
        m = re.match(r'(.+)\.ko(\.xz|\.zst|\.gz)?$', f)
        if m: path.setdefault(m.group(1).replace('-', '_'), os.path.join(dp, f))
def deps(name):
    p = path[name]
    if not p.endswith('.ko'): sys.exit(f"compressed module {p}: unsupported")
    data = open(p, 'rb').read()
    m = re.search(rb'\x00depends=([^\x00]*)\x00', data)
    return [d.replace('-', '_') for d in m.group(1).decode().split(',') if d] if m else []
done, out = set(), []
def visit(n, stack=()):
    if n in done: return
    if n not in path: sys.exit(f"module {n} not in {mdir}")
    for d in deps(n):
        if d in stack: sys.exit(f"dependency cycle at {d}")
        visit(d, stack + (n,))
    done.add(n); out.append(path[n])
for w in want: visit(w.replace('-', '_'))
print('\n'.join(out))
EOF
) || fail "cannot order the kernel modules: $order"
    local i=0 f
    : >"$d/lib/modules/order"
    for f in $order; do
        i=$((i + 1))
        cp "$f" "$d/lib/modules/"
        echo "$(basename "$f")" >>"$d/lib/modules/order"
    done
    ( cd "$d" && find . | LC_ALL=C sort | cpio -o -H newc --quiet | gzip -1 >"$INITRD.tmp" ) ||
        fail "cpio/gzip of the initramfs failed"
    mv "$INITRD.tmp" "$INITRD"
    note "initramfs: busybox + $i modules ($(du -k "$INITRD" | cut -f1) KiB)"
}

qemu_base() {
    # no network device, serial console, poweroff ends qemu, a panic ends qemu
    QEMU=(qemu-system-x86_64 -nodefaults -no-user-config -nic none -display none -vga none
          -serial stdio -monitor none -no-reboot -m "$HIL_MEM_MB" -smp "$HIL_SMP"
          -kernel "$VMLINUZ" -initrd "$INITRD")
}

kvm_probe() {
    step=kvm-probe
    # (-cpu max: the host's numpy and friends need more than qemu64's baseline)
    ACCEL=(-accel tcg,thread=multi -cpu "${HIL_CPU:-max}")
    case $HIL_KVM in
        0) return 0 ;;
        auto|1) ;;
        *) fail "HIL_KVM must be auto, 0 or 1" ;;
    esac
    if [ ! -w /dev/kvm ]; then
        [ "$HIL_KVM" = 1 ] && fail "HIL_KVM=1 but /dev/kvm is not usable"
        return 0
    fi
    # the answer is kept per host kernel and qemu: a hanging KVM costs the 8 s once
    local key; key="$(uname -r) $(qemu-system-x86_64 --version | head -n 1)"
    if [ -f "$CACHE/kvm-probe.result" ] && [ "$(head -n 1 "$CACHE/kvm-probe.result")" = "$key" ]; then
        if [ "$(sed -n 2p "$CACHE/kvm-probe.result")" = kvm ]; then
            ACCEL=(-accel kvm -cpu host); note "KVM (probe cached in $CACHE/kvm-probe.result)"
        else
            [ "$HIL_KVM" = 1 ] && fail "HIL_KVM=1 but the cached KVM probe failed (rm $CACHE/kvm-probe.result to retry)"
            note "TCG (KVM probe failed before; cached in $CACHE/kvm-probe.result)"
        fi
        return 0
    fi
    qemu_base
    local t0; t0=$(date +%s.%N)
    if timeout -k 2 8 "${QEMU[@]}" -accel kvm -cpu host \
            -append "console=ttyS0 quiet panic=-1 hil_probe=1" </dev/null >"$CACHE/kvm-probe.log" 2>&1 &&
       grep -q 'hil-probe-ok' "$CACHE/kvm-probe.log"; then
        ACCEL=(-accel kvm -cpu host)
        note "kvm probe booted in $(elapsed "$t0") s: using KVM"
        printf '%s\nkvm\n' "$key" >"$CACHE/kvm-probe.result"
    else
        printf '%s\ntcg\n' "$key" >"$CACHE/kvm-probe.result"
        [ "$HIL_KVM" = 1 ] && fail "HIL_KVM=1 but the KVM probe did not boot (see $CACHE/kvm-probe.log)"
        note "kvm probe did not boot within 8 s: using TCG"
    fi
}

run_vm() {
    kernel_fetch
    initramfs_build
    kvm_probe
    step=vm-boot
    qemu_base
    echo "$KVER" >"$OUT/kernel"
    touch "$OUT/vm"
    # hostroot: the host's / read-only; hilout: build/hil/out, writable, mounted at the same path.
    local cmdline="console=ttyS0 ${HIL_KCMD:-quiet loglevel=3} panic=-1 hil_out=$OUT hil_root=$ROOT hil_cfg=$CFG hil_ticks=$HIL_TICKS${HIL_SMOKE:+ hil_smoke=1}${HIL_NATIVE_IN_VM:+ hil_native_in_vm=1}"
    note "booting $KVER (${ACCEL[*]}), timeout ${HIL_TIMEOUT_S} s"
    local t0 rc=0; t0=$(date +%s.%N)
    timeout -k 5 "$HIL_TIMEOUT_S" "${QEMU[@]}" "${ACCEL[@]}" \
        -fsdev local,id=hostroot,path=/,security_model=none,readonly=on,multidevs=remap \
        -device virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot \
        -fsdev local,id=hilout,path="$OUT",security_model=none,multidevs=remap \
        -device virtio-9p-pci,fsdev=hilout,mount_tag=hilout \
        -append "$cmdline" </dev/null >"$OUT/console.log" 2>&1 || rc=$?
    echo "$(elapsed "$t0")" >"$OUT/vm_wall_s"
    sed 's/^/vm| /' "$OUT/console.log" | tail -n 60 >&2
    local why; why=$(grep -m1 -E 'hil-initramfs: FAIL|guest-init: FAIL|Kernel panic' "$OUT/console.log" || true)
    [ -z "$why" ] || fail "in the VM: $why (see $OUT/console.log)"
    [ $rc -eq 124 ] || [ $rc -eq 137 ] && fail "the VM did not power off within ${HIL_TIMEOUT_S} s (HIL_TIMEOUT_S)"
    [ $rc -eq 0 ] || fail "qemu exited with status $rc (see $OUT/console.log)"
    grep -q 'hil-initramfs: .*switch_root' "$OUT/console.log" ||
        fail "the VM did not reach switch_root: $(grep -m1 'hil-initramfs: FAIL' "$OUT/console.log" || echo 'no message (kernel did not boot?)')"
    [ -f "$OUT/rc" ] || fail "the VM wrote no result (guest init failed; see $OUT/console.log)"
    note "VM ran in $(cat "$OUT/vm_wall_s") s"
}

if [ -n "${HIL_CHECK_ONLY:-}" ]; then
    note "HIL_CHECK_ONLY: judging the last run's results in build/hil/out again"
elif [ "$HIL_VM" = 0 ]; then
    run_native
else
    run_vm
fi

# --- step: checks on the host ------------------------------------------------------------
step=loop-run
grc=$(cat "$OUT/rc")
[ "$grc" = 0 ] || fail "the loop run exited $grc: $(grep -m1 'run-loop: FAIL' "$OUT/console.log" || tail -n 3 "$OUT/console.log" | tr '\n' ' ')"
if [ -n "${HIL_SMOKE:-}" ]; then
    grep -q 'run-loop: smoke ok' "$OUT/console.log" || fail "smoke: vcan0 did not carry a frame"
    note "HIL_SMOKE: boot + modules + vcan0 + cansend/candump only, no loop run (not a HIL pass); total $(elapsed "$t_start") s"
    exit 0
fi
if [ -n "${HIL_NATIVE_IN_VM:-}" ]; then
    # self-test of the HIL_VM=0 path: the VM's kernel has vcan, so hil.sh ran natively in there
    step=native-in-vm
    line=$(grep -E '^hil: (kernel=|FAILED )' "$OUT/native/console.log" "$OUT/guest.log" 2>/dev/null | tail -n 1 | cut -d: -f2-)
    grep -q '^hil: kernel=' "$OUT/guest.log" || fail "HIL_VM=0 inside the VM did not pass: ${line:-no summary line}"
    note "HIL_NATIVE_IN_VM: the HIL_VM=0 path passed inside the VM, which printed:"; echo "$line" | sed "s/^ *//" >&2
    exit 0
fi
step=checks
# The tracking bound is the host closed-loop test's (tests/loop/test_closed_loop.sh): 0.5x to
# 1.5x the rms error, and 1.5x the max, that tests/loop/closed_loop_bound.py predicts from the
# gains along the run's own trajectory. HIL_MAX_RMS (and HIL_MAX_ERR) set a fixed bound instead.
if [ -n "${HIL_MAX_RMS:-}" ]; then
    bound=(--max-rms "$HIL_MAX_RMS" ${HIL_MAX_ERR:+--max-err "$HIL_MAX_ERR"})
    note "tracking bound: rms <= $HIL_MAX_RMS rad${HIL_MAX_ERR:+, max <= $HIL_MAX_ERR rad} (HIL_MAX_RMS)"
elif [ -f tests/loop/closed_loop_bound.py ]; then
    bound=(--model-bound)
else
    fail "no tracking bound: tests/loop/closed_loop_bound.py is missing and HIL_MAX_RMS is not set"
fi
.venv/bin/python tests/hil/check.py --root "$ROOT" --out "$OUT" --config "$CFG" --ticks "$HIL_TICKS" \
    "${bound[@]}" ||
    fail "checks failed (details above; logs in ${OUT#"$ROOT"/})"
# (timing is not judged: under TCG it says nothing about the robot PC)
note "loop: $HIL_TICKS ticks in $(sed -n 's/^run_wall_s=//p' "$OUT/info.txt") s wall; total $(elapsed "$t_start") s"
