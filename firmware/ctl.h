/* The controller: one tick of DESIGN.md (feedback -> estimate -> checks -> trajectory -> law ->
 * saturation -> send -> telemetry sample -> timing) and the loop that runs it. All storage is in
 * struct ctl, allocated by the caller before start; after ctl_connect nothing here allocates,
 * locks, prints or touches LCM (tests/firmware/test_rt_path.c proves it). */
#ifndef ARMCTL_CTL_H
#define ARMCTL_CTL_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "bus.h"
#include "config.h"
#include "estimator.h"
#include "law.h"
#include "spsc.h"
#include "traj.h"

typedef enum {            /* same numbers as armctl_status_t STATE_* */
    CTL_INIT = 0, CTL_CONFIGURED = 1, CTL_ENABLED = 2, CTL_FAULT = 3, CTL_ESTOPPED = 4, CTL_STOPPED = 5
} ctl_state;

const char *ctl_state_name(ctl_state s);

typedef struct {                        /* one tick, RT -> telemetry */
    int64_t  tick;
    uint64_t t_mono_ns;
    double   t_s, traj_t_s;
    int8_t   state;
    double   q_rad[ARMCTL_MAX_JOINTS];
    double   qd_est_rad_s[ARMCTL_MAX_JOINTS];
    double   q_des_rad[ARMCTL_MAX_JOINTS];
    double   qd_des_rad_s[ARMCTL_MAX_JOINTS];
    double   qdd_des_rad_s2[ARMCTL_MAX_JOINTS];
    double   tau_cmd_Nm[ARMCTL_MAX_JOINTS];
    double   tau_law_Nm[ARMCTL_MAX_JOINTS];
    double   tau_meas_Nm[ARMCTL_MAX_JOINTS];
    uint8_t  saturated[ARMCTL_MAX_JOINTS];
    uint8_t  fresh[ARMCTL_MAX_JOINTS];
} ctl_sample;

#define CTL_HIST_BINS 64
#define CTL_HIST_BIN_US 10.0

typedef struct {                        /* one statistics window, RT -> telemetry */
    uint64_t t_mono_ns;
    int64_t  ticks, window_ticks;
    double   period_sum_us, period_max_us;
    int64_t  period_n;
    double   lat_sum_us, lat_max_us;
    double   comp_sum_us, comp_max_us;
    double   wait_sum_us, wait_max_us;
    int64_t  overruns, missed_feedback;
    int64_t  frames_rx, frames_tx, frames_filtered, frames_malformed, kernel_drops;
    int64_t  error_frames, tx_errors;
    int64_t  hist[CTL_HIST_BINS];
    int64_t  samples_dropped;
} ctl_stats_rec;

typedef enum {
    EV_STATE = 1,          /* a: new state, b: old state */
    EV_CMD_ACCEPTED,       /* a: kind, b: seq */
    EV_CMD_REFUSED,        /* a: kind, b: seq, c: reason (CMDR_*) */
    EV_FEEDBACK_MISSED,    /* a: joint (first miss of a run), b: consecutive ticks */
    EV_FEEDBACK_BACK,      /* a: joint, b: ticks it was missing */
    EV_BAD_FRAME,          /* a: CAN ID, b: length (first one, then every 1000th) */
    EV_NONFINITE_TORQUE,   /* a: joint: the law produced NaN/inf; torque off */
    EV_OVERRUN,            /* a: late by [us] (first, then every 1000th) */
    EV_FEEDBACK_LOST,      /* a: joint, b: ticks without a reply: torque off (fault) */
    EV_BUS_ERROR,          /* a: errno of a failed receive: torque off (fault) */
} ctl_event_code;

typedef enum { CMDR_NOT_ENABLED = 1, CMDR_BAD_GOAL, CMDR_ESTOPPED, CMDR_TOO_FAST } ctl_cmd_refusal;

typedef struct {
    int32_t  code;
    int64_t  tick;
    uint64_t t_mono_ns;
    int32_t  a, b, c;
} ctl_event_rec;

typedef enum { CMD_ENABLE = 1, CMD_DISABLE = 2, CMD_ESTOP = 3, CMD_GOAL = 4 } ctl_cmd_kind;

typedef struct {                        /* telemetry -> RT, already validated */
    int32_t kind, seq;
    double  q_goal_rad[ARMCTL_MAX_JOINTS];
    double  duration_s;
} ctl_cmd_rec;

#define CTL_SAMPLE_RING 4096            /* 4 s at 1 kHz */
#define CTL_EVENT_RING  256
#define CTL_STATS_RING  64
#define CTL_CMD_RING    16

typedef struct ctl {
    const armctl_config *cfg;
    bus *bus;
    const law_ops *law;
    const estimator_ops *est;
    est_cfg estc;
    est_state est_st[ARMCTL_MAX_JOINTS];
    law_state law_st;
    traj tr;
    double traj_t0_s;                   /* controller time of trajectory time 0 */
    bool   waypoints_done;              /* the config's waypoints have been planned once */
    size_t n;
    uint64_t period_ns;
    double dt_s;
    clock_mode clock;
    bool auto_enable;
    uint64_t free_min_period_ns;        /* free clock: at most one tick per this (0: no limit) */

    _Atomic int state;                  /* ctl_state; read by telemetry */
    _Atomic int64_t tick;
    _Atomic int32_t goal_seq;
    atomic_bool stop;                   /* set by main: finish the tick, shut down */
    atomic_bool running;
    atomic_bool estop_req;              /* set by ctl_post_command: honoured before the next law step */

    /* feedback of this tick */
    double q_rad[ARMCTL_MAX_JOINTS], v_drive_rad_s[ARMCTL_MAX_JOINTS], tau_meas_Nm[ARMCTL_MAX_JOINTS];
    bool   fresh[ARMCTL_MAX_JOINTS];
    bool   ever[ARMCTL_MAX_JOINTS];     /* any reply at all since connect */
    int64_t miss_run[ARMCTL_MAX_JOINTS];  /* consecutive ticks without a reply */
    int recv_errno;                     /* last hard receive error of this tick, 0 if none */
    double qd_est_rad_s[ARMCTL_MAX_JOINTS];
    int64_t held_ticks[ARMCTL_MAX_JOINTS];  /* ticks since the joint's last fresh reply */
    double tau_cmd_Nm[ARMCTL_MAX_JOINTS];

    /* totals */
    int64_t overruns, missed_feedback, bad_frames, foreign_frames, samples_dropped, events_dropped;

    /* current stats window */
    ctl_stats_rec win;
    uint64_t win_start_ns, last_wake_ns;
    uint64_t last_wait_ns;              /* this tick's wait for feedback */

    spsc samples, events, stats, cmds;
    ctl_sample    sample_buf[CTL_SAMPLE_RING];
    ctl_event_rec event_buf[CTL_EVENT_RING];
    ctl_stats_rec stats_buf[CTL_STATS_RING];
    ctl_cmd_rec   cmd_buf[CTL_CMD_RING];
} ctl;

/* Start-up: checks law and estimator names, sets up rings. law/est NULL: the config's. */
int  ctl_init(ctl *c, const armctl_config *cfg, bus *b, const char *law, const char *est,
              clock_mode clock, bool auto_enable, char *err, size_t errlen);
/* Puts every drive in motor mode and waits (timeout_ms) until each has answered once. */
int  ctl_connect(ctl *c, uint32_t timeout_ms, char *err, size_t errlen);
/* One tick. t_sched_ns: when it should have started; t_wake_ns: when it did. */
void ctl_tick(ctl *c, uint64_t t_sched_ns, uint64_t t_wake_ns);
/* The loop: sleeps (realtime clock) or not (free), ticks, measures; until stop or max_ticks
 * (0: no limit). Returns the number of ticks run. */
int64_t ctl_run(ctl *c, int64_t max_ticks);
/* Zero torque to every drive, then motor mode off until each drive has confirmed it.
 * 0, or -1 with err naming the drives that did not answer. */
int  ctl_shutdown(ctl *c, char *err, size_t errlen);

/* Telemetry side: commands go in through here (validated first). 0, or -1 with why. */
int  ctl_post_command(ctl *c, const ctl_cmd_rec *cmd, const char **why);

#endif
