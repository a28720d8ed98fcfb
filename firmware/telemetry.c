#include "telemetry.h"

#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>

#include "armctl_command_t.h"
#include "armctl_event_t.h"
#include "armctl_joint_state_t.h"
#include "armctl_loop_stats_t.h"
#include "armctl_status_t.h"

struct telem {
    ctl *c;
    lcm_t *lcm;
    pthread_t th;
    atomic_bool quit;
    long published;
    char last_event[200];
    int last_state;
    uint64_t last_status_ns;
    double last_q_des[ARMCTL_MAX_JOINTS];   /* from the newest sample drained */
    bool have_q;
    char *names[ARMCTL_MAX_JOINTS];
    char name_buf[ARMCTL_MAX_JOINTS][ARMCTL_NAME_LEN];
};

static telem g_telem;   /* one per process */

static const char *cmd_kind_name(int k)
{
    switch (k) {
    case CMD_ENABLE: return "enable";
    case CMD_DISABLE: return "disable";
    case CMD_ESTOP: return "estop";
    case CMD_GOAL: return "goal";
    }
    return "unknown";
}

static void publish_event(telem *t, int8_t sev, const char *source, int64_t tick, uint64_t t_ns, const char *text)
{
    armctl_event_t e = { .t_mono_ns = (int64_t)t_ns, .tick = tick, .severity = sev,
                         .source = (char *)source, .text = (char *)text };
    if (armctl_event_t_publish(t->lcm, CH_EVENT, &e) == 0) t->published++;
    snprintf(t->last_event, sizeof t->last_event, "%s", text);
}

static void on_command(const lcm_recv_buf_t *rbuf, const char *channel, const armctl_command_t *m, void *user)
{
    (void)rbuf; (void)channel;
    telem *t = user;
    ctl *c = t->c;
    char text[200];
    ctl_cmd_rec r;
    memset(&r, 0, sizeof r);
    r.kind = m->kind;
    r.seq = m->seq;
    const char *why = NULL;
    if (m->kind == ARMCTL_COMMAND_T_KIND_GOAL) {
        if (m->n != (int32_t)c->n) {
            snprintf(text, sizeof text, "command seq=%d goal refused: %d joint values for %zu joints",
                     m->seq, m->n, c->n);
            publish_event(t, ARMCTL_EVENT_T_SEV_WARN, "command", atomic_load(&c->tick), bus_now_ns(), text);
            return;
        }
        for (size_t j = 0; j < c->n; j++) r.q_goal_rad[j] = m->q_goal_rad[j];
        r.duration_s = m->duration_s;
        /* the peak velocity of a rest-to-rest quintic is 1.875 |dq| / T; from the last desired
         * position the RT thread reported, it must stay within the drive's velocity range */
        for (size_t j = 0; j < c->n && !why; j++) {
            const joint_cfg *jc = &c->cfg->joints[j];
            if (t->have_q && isfinite(m->q_goal_rad[j]) && isfinite(m->duration_s) && m->duration_s > 0.0 &&
                1.875 * fabs(m->q_goal_rad[j] - t->last_q_des[j]) / m->duration_s > jc->drive.range.v_max_rad_s)
                why = "goal too fast: peak velocity 1.875 |dq|/T above the drive's v_max_rad_s";
        }
    }
    if (why == NULL) (void)ctl_post_command(c, &r, &why);
    if (why != NULL) {
        snprintf(text, sizeof text, "command seq=%d %s refused: %s", m->seq, cmd_kind_name(m->kind), why);
        publish_event(t, ARMCTL_EVENT_T_SEV_WARN, "command", atomic_load(&c->tick), bus_now_ns(), text);
    }
}

static void publish_sample(telem *t, const ctl_sample *s)
{
    ctl *c = t->c;
    const int n = (int)c->n;
    int8_t sat[ARMCTL_MAX_JOINTS], fresh[ARMCTL_MAX_JOINTS];
    double qd[ARMCTL_MAX_JOINTS], qdd[ARMCTL_MAX_JOINTS], qdes[ARMCTL_MAX_JOINTS], q[ARMCTL_MAX_JOINTS],
        qde[ARMCTL_MAX_JOINTS], tc[ARMCTL_MAX_JOINTS], tl[ARMCTL_MAX_JOINTS], tm[ARMCTL_MAX_JOINTS];
    for (int j = 0; j < n; j++) {
        sat[j] = (int8_t)s->saturated[j];
        fresh[j] = (int8_t)s->fresh[j];
        q[j] = s->q_rad[j]; qde[j] = s->qd_est_rad_s[j]; qdes[j] = s->q_des_rad[j];
        qd[j] = s->qd_des_rad_s[j]; qdd[j] = s->qdd_des_rad_s2[j];
        tc[j] = s->tau_cmd_Nm[j]; tl[j] = s->tau_law_Nm[j]; tm[j] = s->tau_meas_Nm[j];
    }
    armctl_joint_state_t m = {
        .tick = s->tick, .t_mono_ns = (int64_t)s->t_mono_ns, .t_s = s->t_s, .traj_t_s = s->traj_t_s, .ctl_state = s->state, .n = n,
        .name = t->names, .q_rad = q, .qd_est_rad_s = qde, .q_des_rad = qdes, .qd_des_rad_s = qd,
        .qdd_des_rad_s2 = qdd, .tau_cmd_Nm = tc, .tau_law_Nm = tl, .tau_meas_Nm = tm,
        .saturated = sat, .feedback_fresh = fresh,
    };
    if (armctl_joint_state_t_publish(t->lcm, CH_STATE, &m) == 0) t->published++;
}

static void publish_stats(telem *t, const ctl_stats_rec *w)
{
    ctl *c = t->c;
    int64_t hist[CTL_HIST_BINS];
    memcpy(hist, w->hist, sizeof hist);
    const double nt = w->window_ticks > 0 ? (double)w->window_ticks : 1.0;
    armctl_loop_stats_t m = {
        .t_mono_ns = (int64_t)w->t_mono_ns, .ticks = w->ticks, .window_ticks = w->window_ticks,
        .period_ns = (int32_t)c->period_ns,
        .clock = (char *)(c->clock == CLOCK_MODE_FREE ? "free" : "realtime"),
        .period_mean_us = w->period_n ? w->period_sum_us / (double)w->period_n : 0.0,
        .period_max_us = w->period_max_us,
        .wake_latency_mean_us = w->lat_sum_us / nt, .wake_latency_max_us = w->lat_max_us,
        .compute_mean_us = w->comp_sum_us / nt, .compute_max_us = w->comp_max_us,
        .feedback_wait_mean_us = w->wait_sum_us / nt, .feedback_wait_max_us = w->wait_max_us,
        .error_frames = w->error_frames, .tx_errors = w->tx_errors,
        .overruns = w->overruns, .missed_feedback = w->missed_feedback,
        .frames_rx = w->frames_rx, .frames_tx = w->frames_tx, .frames_filtered = w->frames_filtered,
        .frames_malformed = w->frames_malformed, .kernel_drops = w->kernel_drops,
        .n_bins = CTL_HIST_BINS, .latency_hist = hist, .bin_us = CTL_HIST_BIN_US,
        .telemetry_dropped = w->samples_dropped,
    };
    if (armctl_loop_stats_t_publish(t->lcm, CH_STATS, &m) == 0) t->published++;
}

static void format_event(const telem *t, const ctl_event_rec *e, char *text, size_t n, int8_t *sev)
{
    const ctl *c = t->c;
    *sev = ARMCTL_EVENT_T_SEV_INFO;
    switch (e->code) {
    case EV_STATE:
        snprintf(text, n, "state %s -> %s", ctl_state_name((ctl_state)e->b), ctl_state_name((ctl_state)e->a));
        if (e->a == CTL_FAULT || e->a == CTL_ESTOPPED) *sev = ARMCTL_EVENT_T_SEV_WARN;
        break;
    case EV_CMD_ACCEPTED: snprintf(text, n, "command seq=%d %s accepted", e->b, cmd_kind_name(e->a)); break;
    case EV_CMD_REFUSED:
        *sev = ARMCTL_EVENT_T_SEV_WARN;
        snprintf(text, n, "command seq=%d %s refused: %s", e->b, cmd_kind_name(e->a),
                 e->c == CMDR_ESTOPPED ? "e-stopped: enable first" : e->c == CMDR_NOT_ENABLED ? "not enabled"
                 : e->c == CMDR_TOO_FAST ? "too fast: from the current motion it would exceed a drive's v_max_rad_s"
                 : "bad goal");
        break;
    case EV_FEEDBACK_MISSED:
        *sev = ARMCTL_EVENT_T_SEV_WARN;
        snprintf(text, n, "joint %s: no reply this tick (CAN reply ID 0x%03x)",
                 (size_t)e->a < c->n ? c->cfg->joints[e->a].name : "?",
                 (size_t)e->a < c->n ? c->cfg->joints[e->a].drive.reply_id : 0);
        break;
    case EV_FEEDBACK_BACK:
        snprintf(text, n, "joint %s: replies back after %d missed ticks",
                 (size_t)e->a < c->n ? c->cfg->joints[e->a].name : "?", e->b);
        break;
    case EV_BAD_FRAME:
        *sev = ARMCTL_EVENT_T_SEV_WARN;
        snprintf(text, n, "dropped a frame on CAN ID 0x%03x with %d bytes (expected a %d-byte MIT reply)", e->a, e->b, MIT_REPLY_LEN);
        break;
    case EV_NONFINITE_TORQUE:
        *sev = ARMCTL_EVENT_T_SEV_ERROR;
        snprintf(text, n, "joint %s: the law produced a non-finite torque; torque off (fault)",
                 (size_t)e->a < c->n ? c->cfg->joints[e->a].name : "?");
        break;
    case EV_FEEDBACK_LOST:
        *sev = ARMCTL_EVENT_T_SEV_ERROR;
        snprintf(text, n, "joint %s: no reply for %d ticks (bus.max_missed_ticks %u): torque off (fault); "
                 "check the drive and the bus, then armctl-cmd enable",
                 (size_t)e->a < c->n ? c->cfg->joints[e->a].name : "?", e->b, c->cfg->max_missed_ticks);
        break;
    case EV_BUS_ERROR:
        *sev = ARMCTL_EVENT_T_SEV_ERROR;
        snprintf(text, n, "bus '%s': receive failed (%s): torque off (fault)", bus_url(c->bus), strerror(e->a));
        break;
    case EV_OVERRUN:
        *sev = ARMCTL_EVENT_T_SEV_WARN;
        snprintf(text, n, "overrun: the tick ended %d us into the next period", e->a);
        break;
    default: snprintf(text, n, "event %d", e->code); break;
    }
}

static void publish_status(telem *t)
{
    ctl *c = t->c;
    const int st = atomic_load(&c->state);
    armctl_status_t m = {
        .t_mono_ns = (int64_t)bus_now_ns(), .robot = (char *)c->cfg->robot_name, .law = (char *)c->law->name,
        .estimator = (char *)c->est->name, .bus = (char *)bus_url(c->bus), .state = (int8_t)st,
        .state_name = (char *)ctl_state_name((ctl_state)st), .tick = atomic_load(&c->tick),
        .goal_seq = atomic_load(&c->goal_seq), .last_event = t->last_event,
    };
    if (armctl_status_t_publish(t->lcm, CH_STATUS, &m) == 0) t->published++;
    t->last_state = st;
    t->last_status_ns = bus_now_ns();
}

static void drain(telem *t)
{
    ctl *c = t->c;
    ctl_sample s;
    while (spsc_pop(&c->samples, &s)) {
        memcpy(t->last_q_des, s.q_des_rad, sizeof t->last_q_des);
        t->have_q = true;
        if (s.tick % (int64_t)c->cfg->state_decimation == 0) publish_sample(t, &s);
    }
    ctl_event_rec e;
    while (spsc_pop(&c->events, &e)) {
        char text[200];
        int8_t sev;
        format_event(t, &e, text, sizeof text, &sev);
        const char *src = e.code == EV_STATE || e.code == EV_OVERRUN || e.code == EV_NONFINITE_TORQUE ? "loop"
                        : e.code == EV_CMD_ACCEPTED || e.code == EV_CMD_REFUSED ? "command" : "bus";
        publish_event(t, sev, src, e.tick, e.t_mono_ns, text);
    }
    ctl_stats_rec w;
    while (spsc_pop(&c->stats, &w)) publish_stats(t, &w);
    if (atomic_load(&c->state) != t->last_state || bus_now_ns() - t->last_status_ns > 100000000ull) publish_status(t);
}

static void *telem_main(void *arg)
{
    telem *t = arg;
    const int fd = lcm_get_fileno(t->lcm);
    while (!atomic_load(&t->quit)) {
        struct pollfd p = { .fd = fd, .events = POLLIN };
        /* 2 ms: commands reach the RT mailbox within 2 ticks at 1 kHz, and the sample ring
         * (4096) is drained long before it fills */
        if (poll(&p, 1, 2) > 0) lcm_handle(t->lcm);
        drain(t);
    }
    drain(t);
    publish_status(t);
    return NULL;
}

telem *telem_start(ctl *c, const char *lcm_url, char *err, size_t errlen)
{
    telem *t = &g_telem;
    memset(t, 0, sizeof *t);
    t->c = c;
    t->last_state = -1;
    const char *url = lcm_url ? lcm_url : c->cfg->lcm_url;
    t->lcm = lcm_create(url);
    if (t->lcm == NULL) {
        snprintf(err, errlen, "LCM '%s' did not start (is loopback up with multicast and a route for "
                 "224.0.0.0/4? ip link set lo up multicast on; ip route add 224.0.0.0/4 dev lo)", url);
        return NULL;
    }
    for (size_t j = 0; j < c->n; j++) {
        snprintf(t->name_buf[j], sizeof t->name_buf[j], "%s", c->cfg->joints[j].name);
        t->names[j] = t->name_buf[j];
    }
    armctl_command_t_subscribe(t->lcm, CH_COMMAND, on_command, t);
    if (pthread_create(&t->th, NULL, telem_main, t) != 0) {
        snprintf(err, errlen, "telemetry thread did not start");
        lcm_destroy(t->lcm);
        return NULL;
    }
    return t;
}

void telem_stop(telem *t)
{
    if (t == NULL) return;
    atomic_store(&t->quit, true);
    pthread_join(t->th, NULL);
    lcm_destroy(t->lcm);
}

long telem_published(const telem *t) { return t ? t->published : 0; }
