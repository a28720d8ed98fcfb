/* The controller tick and loop (DESIGN.md "One tick"). */
#include "ctl.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mit.h"
#include "rt.h"

const char *ctl_state_name(ctl_state s)
{
    switch (s) {
    case CTL_INIT: return "init";
    case CTL_CONFIGURED: return "configured";
    case CTL_ENABLED: return "enabled";
    case CTL_FAULT: return "fault";
    case CTL_ESTOPPED: return "estopped";
    case CTL_STOPPED: return "stopped";
    }
    return "?";
}

static void emit(ctl *c, int code, int32_t a, int32_t b, int32_t cc)
{
    const ctl_event_rec e = { code, atomic_load(&c->tick), bus_now_ns(), a, b, cc };
    if (!spsc_push(&c->events, &e)) c->events_dropped++;
}

static void set_state(ctl *c, ctl_state s)
{
    const int old = atomic_exchange(&c->state, (int)s);
    if (old != (int)s) emit(c, EV_STATE, (int32_t)s, old, 0);
}

int ctl_init(ctl *c, const armctl_config *cfg, bus *b, const char *law, const char *est,
             clock_mode clock, bool auto_enable, char *err, size_t errlen)
{
    memset(c, 0, sizeof *c);
    c->cfg = cfg;
    c->bus = b;
    c->n = cfg->n_joints;
    const char *ln = law ? law : cfg->law, *en = est ? est : cfg->estimator;
    c->law = law_find(ln);
    if (c->law == NULL) {
        char known[256] = "";
        for (const law_ops *l = law_table; l->name; l++) { strncat(known, " ", sizeof known - strlen(known) - 1); strncat(known, l->name, sizeof known - strlen(known) - 1); }
        if (law) snprintf(err, errlen, "--law '%s': unknown law (known:%s)", ln, known);
        else snprintf(err, errlen, "%s:%u: control.law: unknown law '%s' (known:%s)", cfg->path,
                      config_line_of(cfg->path, "control.law"), ln, known);
        return -1;
    }
    c->est = estimator_find(en);
    if (c->est == NULL) {
        char known[256] = "";
        for (const estimator_ops *e = estimator_table; e->name; e++) { strncat(known, " ", sizeof known - strlen(known) - 1); strncat(known, e->name, sizeof known - strlen(known) - 1); }
        if (est) snprintf(err, errlen, "--estimator '%s': unknown estimator (known:%s)", en, known);
        else snprintf(err, errlen, "%s:%u: control.estimator: unknown estimator '%s' (known:%s)", cfg->path,
                      config_line_of(cfg->path, "control.estimator"), en, known);
        return -1;
    }
    if (c->law->check(cfg, err, errlen) != 0) return -1;
    c->estc.nu = cfg->estimator_nu;
    c->period_ns = 1000000000ull / cfg->rate_hz;
    c->dt_s = 1.0 / (double)cfg->rate_hz;
    c->clock = clock;
    c->auto_enable = auto_enable;
    atomic_store(&c->state, CTL_INIT);
    spsc_init(&c->samples, c->sample_buf, CTL_SAMPLE_RING, sizeof(ctl_sample));
    spsc_init(&c->events, c->event_buf, CTL_EVENT_RING, sizeof(ctl_event_rec));
    spsc_init(&c->stats, c->stats_buf, CTL_STATS_RING, sizeof(ctl_stats_rec));
    spsc_init(&c->cmds, c->cmd_buf, CTL_CMD_RING, sizeof(ctl_cmd_rec));
    for (size_t j = 0; j < c->n; j++) c->v_drive_rad_s[j] = NAN, c->tau_meas_Nm[j] = NAN;
    return 0;
}

/* One received frame: decode and file it under its joint, or count and drop it. */
static void take_frame(ctl *c, const bus_frame *f)
{
    if (f->len < 1) {
        if (c->bad_frames++ % 1000 == 0) emit(c, EV_BAD_FRAME, (int32_t)f->id, f->len, 0);
        return;
    }
    const int j = config_joint_by_reply(c->cfg, f->id, f->data[0]);
    if (j < 0) { c->foreign_frames++; return; }
    mit_reply r;
    if (!mit_decode_reply(&c->cfg->joints[j].drive.range, f->data, f->len, &r)) {
        if (c->bad_frames++ % 1000 == 0) emit(c, EV_BAD_FRAME, (int32_t)f->id, f->len, 0);
        return;
    }
    if (!isfinite(r.p_rad) || !isfinite(r.v_rad_s) || !isfinite(r.t_Nm)) { c->bad_frames++; return; }
    c->q_rad[j] = r.p_rad;
    c->v_drive_rad_s[j] = r.v_rad_s;
    c->tau_meas_Nm[j] = r.t_Nm;
    c->fresh[j] = true;
    c->ever[j] = true;
}

static bool all_fresh(const ctl *c)
{
    for (size_t j = 0; j < c->n; j++) if (!c->fresh[j]) return false;
    return true;
}

static void collect(ctl *c, uint64_t deadline_ns)
{
    bus_frame f;
    while (!all_fresh(c)) {
        const int r = bus_recv(c->bus, &f, deadline_ns);
        if (r < 0) { c->recv_errno = errno ? errno : EIO; break; }
        if (r == 0) break;
        take_frame(c, &f);
    }
    /* frames already queued (late duplicates, foreign IDs) are drained without waiting */
    while (bus_recv(c->bus, &f, 0) == 1) take_frame(c, &f);
}

static void send_cmd(ctl *c, size_t j, const mit_cmd *m)
{
    bus_frame f;
    memset(&f, 0, sizeof f);
    f.id = c->cfg->joints[j].drive.can_id;
    f.len = MIT_CMD_LEN;
    mit_encode_cmd(&c->cfg->joints[j].drive.range, m, f.data);
    (void)bus_send(c->bus, &f);
}

static void send_special(ctl *c, size_t j, mit_special s)
{
    bus_frame f;
    memset(&f, 0, sizeof f);
    f.id = c->cfg->joints[j].drive.can_id;
    f.len = MIT_CMD_LEN;
    mit_encode_special(s, f.data);
    (void)bus_send(c->bus, &f);
}

int ctl_connect(ctl *c, uint32_t timeout_ms, char *err, size_t errlen)
{
    /* ENTER up to 3 times, 1/3 of the timeout each: a drive answers ENTER with its state */
    for (int attempt = 0; attempt < 3 && !all_fresh(c); attempt++) {
        for (size_t j = 0; j < c->n; j++) if (!c->fresh[j]) send_special(c, j, MIT_SPECIAL_ENTER);
        collect(c, bus_now_ns() + (uint64_t)timeout_ms * 1000000ull / 3);
    }
    if (!all_fresh(c)) {
        size_t len = (size_t)snprintf(err, errlen, "bus '%s': no answer to motor-mode ENTER within %u ms from:",
                                      bus_url(c->bus), timeout_ms);
        for (size_t j = 0; j < c->n && len < errlen; j++) {
            if (!c->fresh[j])
                len += (size_t)snprintf(err + len, errlen - len, " %s (CAN ID 0x%03x, reply 0x%03x)",
                                        c->cfg->joints[j].name, c->cfg->joints[j].drive.can_id,
                                        c->cfg->joints[j].drive.reply_id);
        }
        return -1;
    }
    for (size_t j = 0; j < c->n; j++) estimator_reset(&c->est_st[j], c->q_rad[j]);
    set_state(c, CTL_CONFIGURED);
    return 0;
}

static double now_s(const ctl *c) { return (double)atomic_load(&c->tick) * c->dt_s; }

/* Enable: bumpless. The law's memories are cleared and the trajectory starts from where the
 * arm is: the config's waypoints the first time (reached from the measured pose in
 * start_delay_s), a hold of the measured pose on every later enable. */
static void do_enable(ctl *c)
{
    c->law->reset(c->cfg, &c->law_st);
    const armctl_config *cfg = c->cfg;
    if (!c->waypoints_done && cfg->n_waypoints > 0) {
        double times[ARMCTL_MAX_WAYPOINTS];
        double q[ARMCTL_MAX_WAYPOINTS][ARMCTL_MAX_JOINTS];
        for (size_t w = 0; w < cfg->n_waypoints; w++) {
            times[w] = cfg->waypoints[w].t_s;
            memcpy(q[w], cfg->waypoints[w].q_rad, sizeof q[w]);
        }
        /* the lead-in from wherever the arm is: at least start_delay_s, longer when a joint is
         * far away, so its peak 1.875 |dq| / T stays within half the drive's velocity range */
        double lead = cfg->traj_start_delay_s;
        for (size_t j = 0; j < c->n; j++) {
            const double need = 1.875 * fabs(q[0][j] - c->q_rad[j]) / (0.5 * cfg->joints[j].drive.range.v_max_rad_s);
            if (need > lead) lead = need;
        }
        traj_plan_waypoints(&c->tr, c->n, c->q_rad, lead, cfg->n_waypoints, times,
                            (const double (*)[ARMCTL_MAX_JOINTS])q);
        c->traj_t0_s = now_s(c) + lead;
        c->waypoints_done = true;
    } else {
        traj_hold(&c->tr, c->n, c->q_rad);
        c->traj_t0_s = now_s(c);
    }
    set_state(c, CTL_ENABLED);
}

static void handle_commands(ctl *c)
{
    ctl_cmd_rec m;
    while (spsc_pop(&c->cmds, &m)) {
        const ctl_state s = (ctl_state)atomic_load(&c->state);
        switch (m.kind) {
        case CMD_ENABLE:
            if (s != CTL_ENABLED) do_enable(c);
            emit(c, EV_CMD_ACCEPTED, m.kind, m.seq, 0);
            break;
        case CMD_DISABLE:
            if (s == CTL_ENABLED) set_state(c, CTL_CONFIGURED);
            emit(c, EV_CMD_ACCEPTED, m.kind, m.seq, 0);
            break;
        case CMD_ESTOP:
            set_state(c, CTL_ESTOPPED);
            emit(c, EV_CMD_ACCEPTED, m.kind, m.seq, 0);
            break;
        case CMD_GOAL: {
            if (s != CTL_ENABLED) { emit(c, EV_CMD_REFUSED, m.kind, m.seq, s == CTL_ESTOPPED ? CMDR_ESTOPPED : CMDR_NOT_ENABLED); break; }
            bool ok = isfinite(m.duration_s) && m.duration_s > 0.0;
            for (size_t j = 0; j < c->n; j++) {
                const joint_cfg *jc = &c->cfg->joints[j];
                ok = ok && isfinite(m.q_goal_rad[j]) && m.q_goal_rad[j] >= jc->q_min_rad && m.q_goal_rad[j] <= jc->q_max_rad;
            }
            if (!ok) { emit(c, EV_CMD_REFUSED, m.kind, m.seq, CMDR_BAD_GOAL); break; }
            traj_point p;
            const double t_now = now_s(c) - c->traj_t0_s;
            traj_eval(&c->tr, t_now, &p);
            /* from the state the arm is in now (it may be moving): the whole move within the
             * drive's velocity range, or the goal is refused and the current motion goes on */
            bool fast = false;
            for (size_t j = 0; j < c->n; j++)
                fast = fast || traj_quintic_peak_speed(p.q_rad[j], p.qd_rad_s[j], p.qdd_rad_s2[j], m.q_goal_rad[j],
                                                       m.duration_s) > c->cfg->joints[j].drive.range.v_max_rad_s;
            if (fast) { emit(c, EV_CMD_REFUSED, m.kind, m.seq, CMDR_TOO_FAST); break; }
            traj_plan_goal(&c->tr, c->n, t_now, &p, m.q_goal_rad, m.duration_s);
            atomic_store(&c->goal_seq, m.seq);
            emit(c, EV_CMD_ACCEPTED, m.kind, m.seq, 0);
            break;
        }
        default: break;
        }
    }
}

int ctl_post_command(ctl *c, const ctl_cmd_rec *cmd, const char **why)
{
    if (cmd->kind < CMD_ENABLE || cmd->kind > CMD_GOAL) { *why = "unknown command kind"; return -1; }
    if (cmd->kind == CMD_GOAL) {
        if (!(isfinite(cmd->duration_s) && cmd->duration_s > 0.0 && cmd->duration_s <= 600.0)) {
            *why = "goal duration_s must be in (0, 600]"; return -1;
        }
        for (size_t j = 0; j < c->n; j++) {
            const joint_cfg *jc = &c->cfg->joints[j];
            if (!isfinite(cmd->q_goal_rad[j]) || cmd->q_goal_rad[j] < jc->q_min_rad || cmd->q_goal_rad[j] > jc->q_max_rad) {
                *why = "goal outside the joint's q_min_rad..q_max_rad"; return -1;
            }
        }
    }
    if (cmd->kind == CMD_ESTOP) {             /* never queued behind anything: a flag */
        atomic_store(&c->estop_req, true);
        (void)spsc_push(&c->cmds, cmd);       /* for the accepted event, when there is room */
        return 0;
    }
    if (!spsc_push(&c->cmds, cmd)) { *why = "command mailbox full"; return -1; }
    return 0;
}

void ctl_tick(ctl *c, uint64_t t_sched_ns, uint64_t t_wake_ns)
{
    (void)t_sched_ns;
    const armctl_config *cfg = c->cfg;
    const int64_t tick = atomic_load(&c->tick);

    /* 1. this cycle's feedback, by a deadline */
    const uint64_t t0 = bus_now_ns();
    c->recv_errno = 0;
    const uint64_t deadline = c->clock == CLOCK_MODE_FREE
        ? t0 + (uint64_t)cfg->free_feedback_timeout_ms * 1000000ull
        : t_wake_ns + (uint64_t)cfg->feedback_timeout_us * 1000ull;
    collect(c, deadline);
    const uint64_t t_fb = bus_now_ns();
    c->last_wait_ns = t_fb - t0;
    c->win.wait_sum_us += (double)c->last_wait_ns * 1e-3;
    if ((double)c->last_wait_ns * 1e-3 > c->win.wait_max_us) c->win.wait_max_us = (double)c->last_wait_ns * 1e-3;

    for (size_t j = 0; j < c->n; j++) {
        if (c->fresh[j]) {
            if (c->miss_run[j] > 0) emit(c, EV_FEEDBACK_BACK, (int32_t)j, (int32_t)c->miss_run[j], 0);
            c->miss_run[j] = 0;
        } else {
            c->missed_feedback++;
            if (c->miss_run[j]++ == 0) emit(c, EV_FEEDBACK_MISSED, (int32_t)j, 1, 0);
        }
    }

    /* 2. velocity estimate. A missed reply holds the estimate; the next fresh position is
     * differenced over the ticks it took (no spike of 2 dq / T after a miss) */
    for (size_t j = 0; j < c->n; j++) {
        if (c->fresh[j])
            c->qd_est_rad_s[j] = c->est->step(&c->estc, &c->est_st[j], c->q_rad[j], c->v_drive_rad_s[j],
                                              c->dt_s * (double)(1 + c->held_ticks[j]));
        c->held_ticks[j] = c->fresh[j] ? 0 : c->held_ticks[j] + 1;
    }

    /* 3. checks: lost feedback and a failing bus turn the torque off; then commands */
    if (atomic_load(&c->state) == CTL_ENABLED) {
        for (size_t j = 0; j < c->n; j++) {
            if (c->miss_run[j] > (int64_t)cfg->max_missed_ticks) {
                emit(c, EV_FEEDBACK_LOST, (int32_t)j, (int32_t)c->miss_run[j], 0);
                set_state(c, CTL_FAULT);
                break;
            }
        }
        if (c->recv_errno != 0) {
            emit(c, EV_BUS_ERROR, c->recv_errno, 0, 0);
            set_state(c, CTL_FAULT);
        }
    }
    if (tick == 0 && c->auto_enable && atomic_load(&c->state) == CTL_CONFIGURED) do_enable(c);
    handle_commands(c);
    /* an e-stop wins over whatever else arrived this tick, even when the mailbox was full */
    if (atomic_exchange(&c->estop_req, false)) set_state(c, CTL_ESTOPPED);

    /* 4. trajectory and law */
    ctl_sample s;
    const double t_s = (double)tick * c->dt_s;
    const double traj_t = t_s - c->traj_t0_s;
    traj_point p;
    traj_eval(&c->tr, traj_t, &p);
    const law_in in = { c->n, c->dt_s, c->q_rad, c->qd_est_rad_s, p.q_rad, p.qd_rad_s, p.qdd_rad_s2 };
    double tau_law[ARMCTL_MAX_JOINTS] = { 0 };
    double tau[ARMCTL_MAX_JOINTS] = { 0 };
    bool enabled = atomic_load(&c->state) == CTL_ENABLED;
    if (enabled) {
        c->law->step(cfg, &c->law_st, &in, tau_law);
        for (size_t j = 0; j < c->n; j++) {
            if (!isfinite(tau_law[j])) {            /* never send what we cannot trust */
                emit(c, EV_NONFINITE_TORQUE, (int32_t)j, 0, 0);
                set_state(c, CTL_FAULT);
                enabled = false;
                break;
            }
        }
    }
    /* 5. saturation, fed back to the law's anti-windup */
    for (size_t j = 0; j < c->n; j++) {
        const double lim = cfg->joints[j].tau_max_Nm;
        tau[j] = !enabled ? 0.0 : (tau_law[j] > lim ? lim : (tau_law[j] < -lim ? -lim : tau_law[j]));
        s.saturated[j] = enabled && tau[j] != tau_law[j];
    }
    if (enabled) c->law->commit(cfg, &c->law_st, &in, tau_law, tau);

    /* 6. encode and send: pure torque commands, the drive's own PD off */
    for (size_t j = 0; j < c->n; j++) {
        const mit_cmd m = { .p_des_rad = 0.0, .v_des_rad_s = 0.0, .kp_Nm_rad = 0.0, .kd_Nm_s_rad = 0.0, .t_ff_Nm = tau[j] };
        send_cmd(c, j, &m);
        c->tau_cmd_Nm[j] = tau[j];
    }

    /* 7. one telemetry sample */
    s.tick = tick;
    s.t_mono_ns = t_wake_ns;
    s.t_s = t_s;
    s.traj_t_s = traj_t;
    s.state = (int8_t)atomic_load(&c->state);
    for (size_t j = 0; j < c->n; j++) {
        s.q_rad[j] = c->q_rad[j];
        s.qd_est_rad_s[j] = c->qd_est_rad_s[j];
        s.q_des_rad[j] = p.q_rad[j];
        s.qd_des_rad_s[j] = p.qd_rad_s[j];
        s.qdd_des_rad_s2[j] = p.qdd_rad_s2[j];
        s.tau_cmd_Nm[j] = tau[j];
        s.tau_law_Nm[j] = tau_law[j];
        s.tau_meas_Nm[j] = c->tau_meas_Nm[j];
        s.fresh[j] = c->fresh[j];
        c->fresh[j] = false;
    }
    if (!spsc_push(&c->samples, &s)) c->samples_dropped++;
    atomic_store(&c->tick, tick + 1);
}

static void close_window(ctl *c, uint64_t now_ns)
{
    const bus_stats *bs = bus_get_stats(c->bus);
    c->win.t_mono_ns = now_ns;
    c->win.ticks = atomic_load(&c->tick);
    c->win.overruns = c->overruns;
    c->win.missed_feedback = c->missed_feedback;
    c->win.frames_rx = (int64_t)bs->rx_frames;
    c->win.frames_tx = (int64_t)bs->tx_frames;
    c->win.frames_filtered = (int64_t)bs->rx_filtered + c->foreign_frames;
    c->win.frames_malformed = (int64_t)bs->rx_malformed + c->bad_frames;
    c->win.kernel_drops = (int64_t)bs->kernel_drops;
    c->win.error_frames = (int64_t)bs->rx_error_frames;
    c->win.tx_errors = (int64_t)bs->tx_errors;
    c->win.samples_dropped = c->samples_dropped;
    (void)spsc_push(&c->stats, &c->win);
    memset(&c->win, 0, sizeof c->win);
    c->win_start_ns = now_ns;
}

int64_t ctl_run(ctl *c, int64_t max_ticks)
{
    atomic_store(&c->running, true);
    const uint64_t stats_ns = (uint64_t)c->cfg->stats_period_ms * 1000000ull;
    uint64_t t_sched = bus_now_ns() + c->period_ns;
    c->win_start_ns = bus_now_ns();
    int64_t n = 0;
    while (!atomic_load(&c->stop) && (max_ticks <= 0 || n < max_ticks)) {
        uint64_t t_wake;
        if (c->clock == CLOCK_MODE_REALTIME) {
            rt_sleep_until(t_sched);
            t_wake = bus_now_ns();
        } else {
            /* free clock (tests, lockstep): never outrun telemetry. Waiting here is fine: free
             * mode has no deadline; a realtime tick never waits for the ring. */
            while (atomic_load_explicit(&c->samples.head, memory_order_relaxed) -
                       atomic_load_explicit(&c->samples.tail, memory_order_acquire) > CTL_SAMPLE_RING / 2 &&
                   !atomic_load(&c->stop))
                rt_sleep_until(bus_now_ns() + 200000ull);
            if (c->free_min_period_ns && c->last_wake_ns) rt_sleep_until(c->last_wake_ns + c->free_min_period_ns);
            t_wake = t_sched = bus_now_ns();
        }
        ctl_tick(c, t_sched, t_wake);
        const uint64_t t_done = bus_now_ns();
        n++;

        /* timing of this tick */
        const double lat_us = (double)(t_wake - t_sched) * 1e-3;
        /* compute: the tick's own work, without the wait for this cycle's replies */
        const double comp_us = (double)(t_done - t_wake - c->last_wait_ns) * 1e-3;
        ctl_stats_rec *w = &c->win;
        w->window_ticks++;
        w->lat_sum_us += lat_us;
        if (lat_us > w->lat_max_us) w->lat_max_us = lat_us;
        w->comp_sum_us += comp_us;
        if (comp_us > w->comp_max_us) w->comp_max_us = comp_us;
        if (c->last_wake_ns) {
            const double per_us = (double)(t_wake - c->last_wake_ns) * 1e-3;
            w->period_sum_us += per_us;
            w->period_n++;
            if (per_us > w->period_max_us) w->period_max_us = per_us;
        }
        c->last_wake_ns = t_wake;
        int bin = (int)(lat_us / CTL_HIST_BIN_US);
        w->hist[bin < 0 ? 0 : (bin >= CTL_HIST_BINS ? CTL_HIST_BINS - 1 : bin)]++;

        if (c->clock == CLOCK_MODE_REALTIME) {
            t_sched += c->period_ns;
            if (t_done > t_sched) {         /* ran into the next period: skip, never catch up in a burst */
                const uint64_t late = t_done - t_sched;
                if (c->overruns++ % 1000 == 0) emit(c, EV_OVERRUN, (int32_t)(late / 1000), 0, 0);
                t_sched += (late / c->period_ns + 1) * c->period_ns;
            }
        }
        if (t_done - c->win_start_ns >= stats_ns) close_window(c, t_done);
    }
    close_window(c, bus_now_ns());
    atomic_store(&c->running, false);
    return n;
}

int ctl_shutdown(ctl *c, char *err, size_t errlen)
{
    /* zero torque first, then motor mode off, until every drive has answered its EXIT (a drive
     * answers every frame): up to 3 rounds of 30 ms */
    const mit_cmd zero = { 0 };
    bus_frame f;
    for (size_t j = 0; j < c->n; j++) c->fresh[j] = false;
    for (size_t j = 0; j < c->n; j++) send_cmd(c, j, &zero);
    uint64_t until = bus_now_ns() + 30000000ull;           /* the replies to the zero torque */
    while (!all_fresh(c) && bus_recv(c->bus, &f, until) == 1) take_frame(c, &f);
    for (size_t j = 0; j < c->n; j++) c->fresh[j] = false;
    for (int round = 0; round < 3 && !all_fresh(c); round++) {
        for (size_t j = 0; j < c->n; j++) if (!c->fresh[j]) send_special(c, j, MIT_SPECIAL_EXIT);
        until = bus_now_ns() + 30000000ull;
        while (!all_fresh(c) && bus_recv(c->bus, &f, until) == 1) take_frame(c, &f);
    }
    /* stragglers (answers to a repeated EXIT), so the frame counters match the bus */
    until = bus_now_ns() + 5000000ull;
    while (bus_recv(c->bus, &f, until) == 1) take_frame(c, &f);
    set_state(c, CTL_STOPPED);
    if (all_fresh(c)) return 0;
    size_t len = (size_t)snprintf(err, errlen, "motor mode EXIT not confirmed by:");
    for (size_t j = 0; j < c->n && len < errlen; j++)
        if (!c->fresh[j]) len += (size_t)snprintf(err + len, errlen - len, " %s (CAN ID 0x%03x)", c->cfg->joints[j].name,
                                                  c->cfg->joints[j].drive.can_id);
    return -1;
}
