# Sourced by tests/loop/test_*.sh: start and stop the logger and the plant of one loop run.
#   plant_start LOG CFG BUS [armsim args...]  lcm-logger (every channel) into LOG, then armsim;
#                                             sets LOGGER_PID and PLANT_PID, armsim's stderr
#                                             goes to LOG.armsim
#   plant_stop                                lets the logger drain (1 s), stops both
# The logger runs SCHED_FIFO 50 where allowed: on a loaded machine it otherwise drops messages.
LCM_URL='udpm://239.255.76.67:7667?ttl=0'

plant_start() {
    local log="$1" cfg="$2" bus="$3"; shift 3
    local rt=(); [ "$(id -u)" -eq 0 ] && command -v chrt >/dev/null && rt=(chrt -f 50)
    rm -f "$log"
    "${rt[@]}" lcm-logger --quiet --force --lcm-url="$LCM_URL&recv_buf_size=4194304" "$log" & LOGGER_PID=$!
    build/bin/armsim --config "$cfg" --bus "$bus" "$@" 2>"$log.armsim" & PLANT_PID=$!
    sleep 0.5                                # armsim on the bus before armctl asks for the drives
}

plant_stop() {
    sleep 1
    kill -INT "$PLANT_PID" 2>/dev/null; wait "$PLANT_PID" 2>/dev/null || true
    kill -INT "$LOGGER_PID" 2>/dev/null; wait "$LOGGER_PID" 2>/dev/null || true
}
