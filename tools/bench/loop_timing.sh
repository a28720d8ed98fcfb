#!/usr/bin/env bash
# Loop timing bench: armctl's 1 kHz tick against cyclictest (rt-tests), the kernel's own
# reference for what a SCHED_FIFO thread waking on an absolute clock can get, measured in the
# same run on the same machine. Absolute numbers on a shared VM are noisy; the ratios are the
# point. armctl runs its real loop (realtime clock, SCHED_FIFO 80, mlockall) against armsim on
# the udp bus; its wake latency histogram comes from ARMCTL_STATS in an LCM log.
#   BENCH_SECONDS (default 10)
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "${ARMCTL_IN_NETNS:-0}" != 1 ]; then exec tools/netns-run.sh "$0" "$@"; fi
S="${BENCH_SECONDS:-10}"
N=$((S * 1000))
OUT=build/bench; mkdir -p "$OUT"
URL='udpm://239.255.76.67:7667?ttl=0'
CFG=robots/two_link_planar/two_link_planar.yaml

cyclictest -m -p 80 -i 1000 -l "$N" -q -h 2000 >"$OUT/cyclictest.txt" 2>&1 || { echo "bench: cyclictest failed:"; cat "$OUT/cyclictest.txt"; exit 1; }

rm -f "$OUT/loop.lcm"
lcm-logger --quiet --force --lcm-url="$URL&recv_buf_size=4194304" "$OUT/loop.lcm" & L=$!
chrt -f 70 build/bin/armsim --config "$CFG" 2>"$OUT/armsim.log" & P=$!
sleep 0.5
build/bin/armctl --config "$CFG" --duration "$S" 2>"$OUT/armctl.log"
sleep 0.5; kill -INT $P $L; wait $P $L 2>/dev/null || true

PYTHONPATH=build/gen/python .venv/bin/python - "$OUT/cyclictest.txt" "$OUT/loop.lcm" <<'PYEOF'
import sys
import lcm
from armctl import loop_stats_t

def hist_stats(h, bin_us):
    """median, p99 and max of a latency histogram (bin i covers [i, i+1) * bin_us)."""
    n = sum(h)
    def q(p):
        c = 0
        for i, x in enumerate(h):
            c += x
            if c >= p * n:
                return (i + 0.5) * bin_us
        return len(h) * bin_us
    return n, q(0.5), q(0.99)

# cyclictest -h: "000012 000345" lines (us, count), then "# Max Latencies: 00123"
h, cmax, cavg = [0] * 2000, None, None
for line in open(sys.argv[1]):
    p = line.split()
    if len(p) == 2 and p[0].isdigit():
        h[int(p[0])] += int(p[1])
    elif line.startswith("# Max Latencies:"):
        cmax = float(p[3])
    elif line.startswith("# Avg Latencies:"):
        cavg = float(p[3])
cn, cmed, c99 = hist_stats(h, 1.0)

ah, amax, asum, an, comp, compmax, over, missed, bin_us = None, 0.0, 0.0, 0, 0.0, 0.0, 0, 0, 10.0
for ev in lcm.EventLog(sys.argv[2], "r"):
    if ev.channel != "ARMCTL_STATS":
        continue
    s = loop_stats_t.decode(ev.data)
    ah = list(s.latency_hist) if ah is None else [a + b for a, b in zip(ah, s.latency_hist)]
    bin_us = s.bin_us
    amax = max(amax, s.wake_latency_max_us)
    asum += s.wake_latency_mean_us * s.window_ticks
    an += s.window_ticks
    comp += s.compute_mean_us * s.window_ticks
    compmax = max(compmax, s.compute_max_us)
    over, missed = s.overruns, s.missed_feedback
if not ah or an == 0:
    print("bench: no ARMCTL_STATS in the log"); sys.exit(1)
n2, amed, a99 = hist_stats(ah, bin_us)
print()
print(f"loop timing, 1 kHz, {an} ticks (armctl) / {cn} loops (cyclictest), same run")
print(f"| wake latency [us]  | cyclictest | armctl  | armctl / cyclictest |")
print(f"|--------------------|-----------:|--------:|--------------------:|")
print(f"| median             | {cmed:10.1f} | {amed:7.1f} | {amed / max(cmed, 0.5):19.2f} |")
print(f"| mean               | {cavg:10.1f} | {asum / an:7.1f} | {asum / an / max(cavg, 0.5):19.2f} |")
print(f"| 99th percentile    | {c99:10.1f} | {a99:7.1f} | {a99 / max(c99, 0.5):19.2f} |")
print(f"| max                | {cmax:10.1f} | {amax:7.1f} | {amax / max(cmax, 0.5):19.2f} |")
print(f"armctl: compute mean {comp / an:.1f} us, max {compmax:.1f} us; overruns {over}; missed feedback {missed}")
print(f"(armctl's histogram has {bin_us:.0f} us bins: its median and p99 are bin centres)")
PYEOF
