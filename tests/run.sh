#!/usr/bin/env bash
# The test runner: `make test` calls it with no argument (unit, then closed-loop).
#   tests/run.sh unit         every build/test/bin/test_* (CMocka, ASan/UBSan)
#   tests/run.sh closed-loop  armsim + armctl in lockstep on the udp bus
# Everything runs inside a private network namespace when root (tools/netns-run.sh).
# Ends with one line "tests: N passed, M failed" and exits non-zero on any failure.
set -uo pipefail
cd "$(dirname "$0")/.."
what="${1:-all}"
if [ "${ARMCTL_IN_NETNS:-0}" != 1 ]; then exec tools/netns-run.sh "$0" "$@"; fi

passed=0; failed=0; failures=()
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

run_one() {   # name, command...
    local name="$1"; shift
    local log="build/test/logs/$name.log"
    mkdir -p build/test/logs
    local t0=$SECONDS
    if "$@" >"$log" 2>&1; then
        passed=$((passed + 1)); printf 'PASS %-28s (%ds)\n' "$name" $((SECONDS - t0))
    else
        failed=$((failed + 1)); failures+=("$name"); printf 'FAIL %-28s (%ds), log: %s\n' "$name" $((SECONDS - t0)) "$log"
        sed -e 's/^/    | /' "$log" | tail -n 40
    fi
}

if [ "$what" = all ] || [ "$what" = unit ]; then
    shopt -s nullglob
    bins=(build/test/bin/test_*)
    if [ ${#bins[@]} -eq 0 ]; then echo "tests: no unit test binaries in build/test/bin (run make test)"; exit 1; fi
    for b in "${bins[@]}"; do run_one "$(basename "$b")" "$b"; done
    # CMocka's own per-test counts, for the record
    grep -h -E '^\[  (PASSED|FAILED)  \]' build/test/logs/test_*.log | awk '{s[$2]+=$4} END {for (k in s) printf "cmocka: %d tests %s\n", s[k], tolower(k)}'
fi
if [ "$what" = all ] || [ "$what" = closed-loop ]; then
    for t in tests/loop/test_*.sh; do run_one "$(basename "$t" .sh)" "$t"; done
fi

echo "tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
