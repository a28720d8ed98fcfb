#!/bin/bash
# The HIL run itself, as root on a kernel with vcan: inside the VM (PID 1 calls it from
# guest-init.sh) or natively (hil.sh HIL_VM=0, usually in a private network namespace).
#
#   run-loop.sh <repo root> <results dir> <robot.yaml> <ticks>
#
# Brings up lo with a multicast route and vcan0, then runs on socketcan:vcan0:
#   candump -L (every frame) and lcm-logger (every LCM message) into logs,
#   armsim --lockstep (the plant, emulating the drives), armctl --clock free for <ticks>,
#   and, while the loop runs, cansend/cangen frames on IDs that no drive uses.
# Writes into the results dir: candump.log, hil.lcmlog, info.txt (key=value facts for the
# checker), the processes' logs, and kernel views of the bus. Judging is check.py's job
# (on the host): this script fails only when it could not run the thing.
set -u
ROOT=$1 OUT=$2 CFG=$3 TICKS=$4
cd "$ROOT" || exit 1
BIN=$ROOT/build/bin
IF=${HIL_IF:-vcan0}                # HIL_IF=can0: a real bus, used as it is
PLANT=${HIL_PLANT:-armsim}         # HIL_PLANT=none: real drives answer, no plant
INJECT=${HIL_INJECT:-1}            # HIL_INJECT=0: send no foreign frames (shared real bus)
if [ "$PLANT" = none ]; then CLOCK=${HIL_CLOCK:-realtime}; else CLOCK=${HIL_CLOCK:-free}; fi
LCM_URL=${HIL_LCM_URL:-udpm://239.255.76.67:7667?ttl=0}
RUN_TIMEOUT_S=${HIL_RUN_TIMEOUT_S:-400}
WORK=$(mktemp -d /tmp/hil.XXXXXX)   # logs go to tmpfs first (9p writes are slow), then $OUT
INFO=$OUT/info.txt
pids=()

say() { echo "run-loop: $*"; }
info() { echo "$1=$2" >>"$INFO"; }
collect() {
    cp -f "$WORK"/* "$OUT"/ 2>/dev/null
    sync
}
fail() { echo "run-loop: FAIL $*"; stop_all; collect; exit 1; }
stop_all() {
    local p
    for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done
    sleep 0.5
    for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
    pids=()
}
now() { date +%s.%N; }
: >"$INFO"
info kernel "$(uname -r)"
info cpus "$(nproc)"
info iface "$IF"
info plant "$PLANT"
info clock "$CLOCK"

# --- network: lo with a multicast route (LCM, ttl=0), vcan0 -------------------------------
# (only in a network namespace of our own, the VM's or unshare's: a workstation's or robot PC's
# routes are not ours to change)
if [ -n "${HIL_PRIVATE_NET:-}" ]; then
    ip link set lo up multicast on || fail "ip link set lo up multicast on"
    ip route replace 224.0.0.0/4 dev lo || fail "ip route add 224.0.0.0/4 dev lo"
fi
info private_net "${HIL_PRIVATE_NET:-0}"
if [ -z "${HIL_NATIVE:-}" ]; then
    # the VM is ours: big socket buffers, so no logger drops a frame or a message under TCG
    sysctl -qw net.core.rmem_max=67108864 net.core.rmem_default=33554432 \
        net.core.netdev_max_backlog=100000 || fail "sysctl rmem/backlog"
fi
case $IF in
    vcan*)
        if ! ip link show "$IF" >/dev/null 2>&1; then
            modprobe vcan 2>/dev/null
            ip link add dev "$IF" type vcan || fail "ip link add dev $IF type vcan (no vcan in this kernel, or not allowed)"
        fi
        ip link set up "$IF" || fail "ip link set up $IF" ;;
    *)  # a real interface: bitrate and restart-ms are the deployer's (README.md, "Deploying on a robot PC")
        ip link show "$IF" 2>/dev/null | grep -q '[<,]UP[,>]' || fail "$IF is not up (see README.md, Deploying on a robot PC: bring up can0)" ;;
esac
info netdevs "$(ls /sys/class/net | tr '\n' ' ')"

# --- smoke: the kernel's vcan carries a frame from cansend to candump ----------------------
if [[ $IF == vcan* ]]; then
candump -L "$IF" >"$WORK/smoke.log" 2>&1 & smoke_pid=$!
sleep 0.3
cansend "$IF" 123#DEADBEEF || fail "cansend $IF"
sleep 0.3
kill "$smoke_pid"; wait "$smoke_pid" 2>/dev/null
grep -q " $IF 123#DEADBEEF" "$WORK/smoke.log" || fail "candump did not see the frame cansend put on $IF"
rm -f "$WORK/smoke.log"
say "smoke ok: $IF carries frames (kernel $(uname -r))"
fi
if [ -n "${HIL_SMOKE:-}" ]; then collect; exit 0; fi

# --- the configured IDs and a set of foreign ones -------------------------------------------
"$BIN/armctl-candecode" --config "$CFG" --info >"$WORK/ids.tsv" || fail "armctl-candecode --info"
mapfile -t CMD_IDS < <(cut -f3 "$WORK/ids.tsv")
mapfile -t REPLY_IDS < <(cut -f4 "$WORK/ids.tsv")
NJ=${#CMD_IDS[@]}
[ "$NJ" -gt 0 ] || fail "no joints in $CFG"
configured=" ${CMD_IDS[*]} ${REPLY_IDS[*]} "
FOREIGN=()
add_foreign() {   # $1: hex id; skipped when configured or already chosen
    local id; id=$(printf '%x' "$((16#$1))")
    case "$configured ${FOREIGN[*]} " in *" $id "*) return ;; esac
    FOREIGN+=("$id")
}
for r in "${REPLY_IDS[@]}"; do      # next to each reply ID: the filter must be exact
    [ $((16#$r)) -gt 0 ] && add_foreign "$(printf '%x' $((16#$r - 1)))"
    [ $((16#$r)) -lt 2047 ] && add_foreign "$(printf '%x' $((16#$r + 1)))"
done
add_foreign 7ff
add_foreign 0
info foreign_ids "${FOREIGN[*]}"
# the same 11 bits as a reply ID, but a 29-bit frame: an SFF filter must not take it
EFF_ID=$(printf '%08x' $((0x10000000 | 16#${REPLY_IDS[0]})))
info foreign_eff_id "$EFF_ID"

# --- loggers -----------------------------------------------------------------------------
# (lcm-logger 1.3's -l is broken: only --lcm-url= works.) The logger runs SCHED_FIFO (where
# allowed) below armctl's loop: LCM queues only 30 messages per subscriber (lcm-logger does not
# raise it), so a logger stalled for 20 ms (TCG, a busy host) drops telemetry that was sent.
LOGGER_PRIO=()
chrt -f 50 true 2>/dev/null && LOGGER_PRIO=(chrt -f 50)
"${LOGGER_PRIO[@]}" lcm-logger -q -f --lcm-url="$LCM_URL" "$WORK/hil.lcmlog" >"$WORK/lcm-logger.out" 2>&1 & pids+=($!)
LOGGER_PID=$!
candump -L -r 8388608 "$IF" >"$WORK/candump.log" 2>"$WORK/candump.err" & pids+=($!)
CANDUMP_PID=$!
sleep 0.3
kill -0 $LOGGER_PID 2>/dev/null || fail "lcm-logger exited at start: $(head -n 2 "$WORK/lcm-logger.out" | tr '\n' ' ')"
kill -0 $CANDUMP_PID 2>/dev/null || fail "candump exited at start: $(head -n 2 "$WORK/candump.err" | tr '\n' ' ')"

# waits until /proc/net/can lists a receiver on $IF for each id in "$@" (exact-ID filters
# land in rcvlist_sff / rcvlist_eff, masked ones in rcvlist_fil)
wait_rcv() {
    local deadline=$(( $(date +%s) + 60 )) id ok
    while [ "$(date +%s)" -lt "$deadline" ]; do
        ok=1
        for id in "$@"; do
            grep -hiqE "^ *$IF +0*$id +" /proc/net/can/rcvlist_sff /proc/net/can/rcvlist_fil \
                /proc/net/can/rcvlist_eff 2>/dev/null || { ok=0; break; }
        done
        [ $ok = 1 ] && return 0
        sleep 0.1
    done
    return 1
}

# --- plant, then controller --------------------------------------------------------------
export LCM_DEFAULT_URL=$LCM_URL
SIM_PID=
if [ "$PLANT" = armsim ]; then
    "$BIN/armsim" --config "$CFG" --bus "socketcan:$IF" --lockstep --lcm "$LCM_URL" >"$WORK/armsim.log" 2>&1 & pids+=($!)
    SIM_PID=$!
    wait_rcv "${CMD_IDS[@]}" || { sleep 3; say "no exact receiver for ${CMD_IDS[*]} seen in /proc/net/can; going on"; }
    kill -0 $SIM_PID 2>/dev/null || fail "armsim exited at start: $(tail -n 3 "$WORK/armsim.log" | tr '\n' ' ')"
fi

t0=$(now)
timeout -k 5 "$RUN_TIMEOUT_S" "$BIN/armctl" --config "$CFG" --bus "socketcan:$IF" --clock "$CLOCK" \
    --duration-ticks "$TICKS" --lcm "$LCM_URL" >"$WORK/armctl.log" 2>&1 &
CTL_PID=$!

# the controller's kernel filter, as the kernel lists it
wait_rcv "${REPLY_IDS[@]}" && cat /proc/net/can/rcvlist_sff /proc/net/can/rcvlist_eff \
    /proc/net/can/rcvlist_fil >"$WORK/rcvlist.txt" 2>/dev/null

# --- foreign frames while the loop runs ----------------------------------------------------
cmd_frames() { grep -ciE " $IF 0*${CMD_IDS[0]}#" "$WORK/candump.log"; }
deadline=$(( $(date +%s) + 120 ))
while [ "$(cmd_frames)" -lt 50 ] && kill -0 $CTL_PID 2>/dev/null && [ "$(date +%s)" -lt "$deadline" ]; do
    sleep 0.05
done
n_inj=0
if [ "$INJECT" = 0 ]; then
    say "HIL_INJECT=0: no foreign frames"
elif kill -0 $CTL_PID 2>/dev/null; then
    t_inj0=$(now)
    for id in "${FOREIGN[@]}"; do
        cansend "$IF" "$(printf '%03x' $((16#$id)))#DEADBEEF0102" && n_inj=$((n_inj + 1))
    done
    # a reply-shaped frame (6 bytes, first byte a drive id) on each foreign ID
    for id in "${FOREIGN[@]}"; do
        cansend "$IF" "$(printf '%03x' $((16#$id)))#017FFF7FF7FF" && n_inj=$((n_inj + 1))
    done
    cansend "$IF" "$EFF_ID#017FFF7FF7FF" && n_inj=$((n_inj + 1))
    # a burst: 200 random 6-byte frames on the first foreign ID, 1 ms apart
    CANGEN_N=${HIL_CANGEN_N:-200}
    cangen "$IF" -I "$(printf '%03x' $((16#${FOREIGN[0]})))" -L 6 -D r -g 1 -n "$CANGEN_N" &&
        n_inj=$((n_inj + CANGEN_N))
    info inject_s "$(python3 -c "import sys; print(f'{float(sys.argv[2])-float(sys.argv[1]):.3f}')" "$t_inj0" "$(now)")"
    kill -0 $CTL_PID 2>/dev/null && info inject_done_while_running 1 || info inject_done_while_running 0
else
    say "the controller was not running when foreign frames were due"
fi
info inject "$INJECT"
info injected "$n_inj"

wait $CTL_PID
ctl_rc=$?
t1=$(now)
info armctl_rc "$ctl_rc"
info run_wall_s "$(python3 -c "import sys; print(f'{float(sys.argv[2])-float(sys.argv[1]):.3f}')" "$t0" "$t1")"
if [ -n "$SIM_PID" ]; then
    kill -0 $SIM_PID 2>/dev/null && info armsim_alive_at_end 1 || info armsim_alive_at_end 0
fi
sleep 0.5   # let the loggers drain
ip -s -d link show "$IF" >"$WORK/vcan0-link.txt" 2>&1
cat /proc/net/can/stats >"$WORK/can-stats.txt" 2>/dev/null
cat /proc/net/snmp >"$WORK/snmp.txt" 2>/dev/null
# loopback (LCM) packets queue in the per-CPU backlog; its drops are column 2 (hex)
bl=0; while read -r _ d _; do bl=$((bl + 16#$d)); done </proc/net/softnet_stat; info backlog_drops "$bl"
info udp_rcvbuf_errors "$(awk '/^Udp:/ {n++; if (n == 1) for (i = 1; i <= NF; i++) col[$i] = i; else print $col["RcvbufErrors"]}' /proc/net/snmp)"
stop_all
info lcmlog_bytes "$(stat -c %s "$WORK/hil.lcmlog" 2>/dev/null || echo 0)"
info candump_lines "$(wc -l <"$WORK/candump.log")"
collect
[ "$ctl_rc" = 0 ] || { say "armctl exited $ctl_rc: $(tail -n 5 "$WORK/armctl.log" | tr '\n' ' ')"; }
say "done: armctl rc=$ctl_rc, $(wc -l <"$WORK/candump.log") frames logged, $n_inj foreign frames sent"
exit 0
