#!/bin/bash
# PID 1 in the HIL VM after switch_root (root = the host's / read-only over 9p).
# Runs tests/hil/run-loop.sh, writes its exit status to <out>/rc, and powers off.
# It must never exit (PID 1 exiting panics the kernel): every path ends in poweroff.
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
export HOME=/tmp LANG=C.UTF-8
arg() { tr ' ' '\n' </proc/cmdline | sed -n "s/^$1=//p" | tail -n 1; }
OUT=$(arg hil_out)
ROOT=$(arg hil_root)
CFG=$(arg hil_cfg)
TICKS=$(arg hil_ticks)
export HIL_SMOKE=$(arg hil_smoke)
export HIL_PRIVATE_NET=1   # the VM's network is its own (and has no device but lo and vcan0)

# The host's modprobe knows nothing of this kernel's modules: everything is loaded already.
echo /bin/true >/proc/sys/kernel/modprobe 2>/dev/null
cd "$ROOT" || echo "guest-init: FAIL cd $ROOT"
echo "guest-init: [$(cut -d" " -f1 /proc/uptime) s] kernel $(uname -r), $(nproc) cpu(s), root $ROOT, results $OUT"
if [ -n "$(arg hil_native_in_vm)" ]; then
    # self-test of `make hil HIL_VM=0`: this kernel has vcan, so run the whole script natively
    HIL_PRIVATE_NET= HIL_VM=0 HIL_OUT="$OUT/native" HIL_TICKS="$TICKS" ROBOT="$(dirname "$CFG")" \
        "$ROOT/tests/hil/hil.sh" >"$OUT/guest.log" 2>&1 </dev/null
else
    "$ROOT/tests/hil/run-loop.sh" "$ROOT" "$OUT" "$CFG" "$TICKS" >"$OUT/guest.log" 2>&1 </dev/null
fi
rc=$?
cat "$OUT/guest.log"
echo "$rc" >"$OUT/rc"
sync
echo "guest-init: [$(cut -d" " -f1 /proc/uptime) s] run-loop exited $rc; power off"
echo o >/proc/sysrq-trigger
sleep 10
echo b >/proc/sysrq-trigger
sleep infinity
