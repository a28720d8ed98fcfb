/* armctl: the controller process. Start-up (config, bus, drives, LCM, memory locking) happens
 * here; then one SCHED_FIFO thread runs the loop (ctl_run) and one thread does telemetry. */
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bus.h"
#include "config.h"
#include "ctl.h"
#include "robot_model.h"
#include "rt.h"
#include "telemetry.h"

static ctl g_ctl;             /* all controller storage: static, locked by mlockall */
static armctl_config g_cfg;

typedef struct {
    const char *config, *bus, *law, *est, *clock, *lcm;
    double duration_s, free_max_rate_hz;
    long long duration_ticks;
    bool wait_enable, no_rt;
    unsigned connect_timeout_ms;
} options;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: armctl --config robots/<name>/<name>.yaml [options]\n"
        "  --bus URL            socketcan:<if> or udp:<group>:<port> (default: the config's bus.url)\n"
        "  --law NAME           control law (default: control.law); --list shows them\n"
        "  --estimator NAME     velocity estimator (default: control.estimator)\n"
        "  --clock realtime|free  free: ticks back to back, each waits only for its feedback\n"
        "  --lcm URL            LCM URL (default: telemetry.lcm_url; must keep ttl=0)\n"
        "  --duration S         stop after S seconds of controller time\n"
        "  --duration-ticks N   stop after N ticks\n"
        "  --free-max-rate-hz N with --clock free: at most N ticks per second of wall time (lets\n"
        "                       an LCM logger keep up; lcm-logger drops above ~10k messages/s here)\n"
        "  --wait-enable        start disabled; wait for an enable command (armctl-cmd enable)\n"
        "  --no-rt              do not ask for SCHED_FIFO / mlockall\n"
        "  --connect-timeout-ms N  wait this long for the drives to answer (default 3000)\n"
        "  --list               list laws and estimators\n");
}

static int parse(int argc, char **argv, options *o)
{
    memset(o, 0, sizeof *o);
    o->connect_timeout_ms = 3000;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define ARG(name, dst) if (strcmp(a, name) == 0) { if (!v) { fprintf(stderr, "armctl: %s needs a value\n", name); return -1; } dst = v; i++; continue; }
        ARG("--config", o->config)
        ARG("--bus", o->bus)
        ARG("--law", o->law)
        ARG("--estimator", o->est)
        ARG("--clock", o->clock)
        ARG("--lcm", o->lcm)
#undef ARG
        if ((strcmp(a, "--duration") == 0 || strcmp(a, "--duration-ticks") == 0 ||
             strcmp(a, "--connect-timeout-ms") == 0 || strcmp(a, "--free-max-rate-hz") == 0)) {
            if (!v) { fprintf(stderr, "armctl: %s needs a value\n", a); return -1; }
            char *end;
            errno = 0;
            const double x = strtod(v, &end);
            if (*end != '\0' || errno || !(x > 0.0)) { fprintf(stderr, "armctl: %s '%s' is not a positive number\n", a, v); return -1; }
            if (strcmp(a, "--duration") == 0) o->duration_s = x;
            else if (strcmp(a, "--duration-ticks") == 0) {
                if (x != (double)(long long)x) { fprintf(stderr, "armctl: --duration-ticks '%s' is not a whole number\n", v); return -1; }
                o->duration_ticks = (long long)x;
            }
            else if (strcmp(a, "--free-max-rate-hz") == 0) o->free_max_rate_hz = x;
            else {
                if (x > 600000.0) { fprintf(stderr, "armctl: --connect-timeout-ms %s: at most 600000\n", v); return -1; }
                o->connect_timeout_ms = (unsigned)x;
            }
            i++;
            continue;
        }
        if (strcmp(a, "--wait-enable") == 0) { o->wait_enable = true; continue; }
        if (strcmp(a, "--no-rt") == 0) { o->no_rt = true; continue; }
        if (strcmp(a, "--list") == 0) {
            printf("laws:\n");
            for (const law_ops *l = law_table; l->name; l++) printf("  %-20s %s\n", l->name, l->what);
            printf("estimators:\n");
            for (const estimator_ops *e = estimator_table; e->name; e++) printf("  %-20s %s\n", e->name, e->what);
            exit(0);
        }
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) { usage(stdout); exit(0); }
        fprintf(stderr, "armctl: unknown argument '%s'\n", a);
        usage(stderr);
        return -1;
    }
    if (!o->config) { fprintf(stderr, "armctl: --config is required\n"); usage(stderr); return -1; }
    return 0;
}

typedef struct { ctl *c; int64_t max_ticks; int64_t ran; } rt_args;

static void *rt_main(void *arg)
{
    rt_args *a = arg;
    /* a tick needs well under 16 KiB of stack (its largest locals: the waypoint arrays of
     * do_enable, 3 KiB, and one ctl_sample, 1 KiB); 64 KiB prefaulted leaves room for libc */
    rt_prefault_stack(64 * 1024);
    a->ran = ctl_run(a->c, a->max_ticks);
    return NULL;
}

int main(int argc, char **argv)
{
    options o;
    if (parse(argc, argv, &o) != 0) return 2;
    char err[768];
    if (config_load(o.config, &g_cfg, err, sizeof err) != 0) { fprintf(stderr, "armctl: %s\n", err); return 2; }
    clock_mode clock = g_cfg.clock;
    if (o.clock) {
        if (strcmp(o.clock, "free") == 0) clock = CLOCK_MODE_FREE;
        else if (strcmp(o.clock, "realtime") == 0) clock = CLOCK_MODE_REALTIME;
        else { fprintf(stderr, "armctl: --clock '%s': expected realtime or free\n", o.clock); return 2; }
    }
    if (o.lcm && !lcm_url_is_local(o.lcm)) {
        fprintf(stderr, "armctl: --lcm '%s': must set ttl=0 so telemetry stays on this host\n", o.lcm);
        return 2;
    }
    /* the model of the robot: checks that the URDF has the config's joints, in a chain that
     * makes sense, before a drive is touched (the model-based laws will evaluate it) */
    model *mdl = robot_model_build(&g_cfg, err, sizeof err);
    if (!mdl) { fprintf(stderr, "armctl: %s\n", err); return 2; }
    const char *bus_url_s = o.bus ? o.bus : g_cfg.bus_url;

    /* the filter: exactly the drives' reply IDs */
    bus_filter flt = { .n_ids = 0 };
    for (size_t j = 0; j < g_cfg.n_joints; j++) {
        bool dup = false;
        for (size_t k = 0; k < flt.n_ids; k++) dup = dup || flt.ids[k] == g_cfg.joints[j].drive.reply_id;
        if (!dup) flt.ids[flt.n_ids++] = g_cfg.joints[j].drive.reply_id;
    }
    bus *b = bus_open(bus_url_s, &flt, err, sizeof err);
    if (!b) { fprintf(stderr, "armctl: %s\n", err); return 2; }
    if (ctl_init(&g_ctl, &g_cfg, b, o.law, o.est, clock, !o.wait_enable, err, sizeof err) != 0) {
        fprintf(stderr, "armctl: %s\n", err);
        return 2;
    }
    if (o.free_max_rate_hz > 0) g_ctl.free_min_period_ns = (uint64_t)(1e9 / o.free_max_rate_hz);
    /* signals go to the main thread only, by sigtimedwait below */
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGINT);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGHUP);     /* a closed terminal or ssh session: stop cleanly too */
    sigaddset(&sigs, SIGQUIT);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL);

    if (ctl_connect(&g_ctl, o.connect_timeout_ms, err, sizeof err) != 0) {
        fprintf(stderr, "armctl: %s\n", err);
        char e2[256];
        (void)ctl_shutdown(&g_ctl, e2, sizeof e2);   /* drives that did answer leave motor mode */
        return 3;
    }
    telem *t = telem_start(&g_ctl, o.lcm, err, sizeof err);
    if (!t) { fprintf(stderr, "armctl: %s\n", err); (void)ctl_shutdown(&g_ctl, err, sizeof err); return 3; }

    if (!o.no_rt) {
        const int r = rt_lock_memory();
        if (r != 0) fprintf(stderr, "armctl: warning: mlockall failed (%s): page faults may add latency; "
                            "grant CAP_IPC_LOCK or raise RLIMIT_MEMLOCK (README: Deploying)\n", strerror(-r));
    }
    rt_args ra = { &g_ctl, 0, 0 };
    if (o.duration_ticks > 0) ra.max_ticks = o.duration_ticks;
    else if (o.duration_s > 0) {                 /* at least one tick: 0 would mean "no limit" */
        ra.max_ticks = (int64_t)(o.duration_s * (double)g_cfg.rate_hz + 0.5);
        if (ra.max_ticks < 1) ra.max_ticks = 1;
    }

    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, 512 * 1024);
    if (g_cfg.cpu >= 0) {            /* pinned from its first instruction; refused now, not later */
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(g_cfg.cpu, &set);
        pthread_attr_setaffinity_np(&attr, sizeof set, &set);
    }
    /* the free clock is for tests: ticks back to back at SCHED_FIFO would starve the plant and
     * the logger sharing the CPUs, so it runs at normal priority */
    if (!o.no_rt && g_cfg.rt_priority > 0 && clock == CLOCK_MODE_REALTIME) {
        struct sched_param sp = { .sched_priority = g_cfg.rt_priority };
        pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
        pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
        pthread_attr_setschedparam(&attr, &sp);
    }
    pthread_t th;
    int pr = pthread_create(&th, &attr, rt_main, &ra);
    if (pr == EPERM) {
        fprintf(stderr, "armctl: warning: SCHED_FIFO priority %d refused (%s): running without real-time "
                "priority; grant CAP_SYS_NICE (README: Deploying)\n", g_cfg.rt_priority, strerror(pr));
        pthread_attr_setinheritsched(&attr, PTHREAD_INHERIT_SCHED);
        pr = pthread_create(&th, &attr, rt_main, &ra);
    }
    pthread_attr_destroy(&attr);
    if (pr != 0) {
        fprintf(stderr, "armctl: RT thread did not start: %s%s\n", strerror(pr),
                g_cfg.cpu >= 0 ? " (is loop.cpu a CPU of this machine?)" : "");
        (void)ctl_shutdown(&g_ctl, err, sizeof err);
        telem_stop(t);
        return 3;
    }

    int sig = 0;
    const struct timespec poll_ts = { 0, 50000000 };
    for (;;) {
        const int s = sigtimedwait(&sigs, NULL, &poll_ts);
        if (s > 0) { sig = s; break; }
        if (ra.max_ticks > 0 && atomic_load(&g_ctl.tick) >= ra.max_ticks) break;
        if (!atomic_load(&g_ctl.running) && atomic_load(&g_ctl.tick) > 0) break;
    }
    atomic_store(&g_ctl.stop, true);
    pthread_join(th, NULL);
    int rc = 0;
    if (ctl_shutdown(&g_ctl, err, sizeof err) != 0) {
        fprintf(stderr, "armctl: warning: %s: check those drives are torque-free\n", err);
        rc = 4;
    }
    telem_stop(t);
    const bus_stats *bs = bus_get_stats(b);
    fprintf(stderr, "armctl: robot=%s law=%s bus=%s clock=%s ticks=%lld overruns=%lld missed_feedback=%lld "
            "frames_rx=%llu frames_tx=%llu frames_filtered=%llu frames_malformed=%llu stop=%s\n",
            g_cfg.robot_name, g_ctl.law->name, bus_url(b), clock == CLOCK_MODE_FREE ? "free" : "realtime",
            (long long)atomic_load(&g_ctl.tick), (long long)g_ctl.overruns, (long long)g_ctl.missed_feedback,
            (unsigned long long)bs->rx_frames, (unsigned long long)bs->tx_frames,
            (unsigned long long)(bs->rx_filtered + (uint64_t)g_ctl.foreign_frames),
            (unsigned long long)(bs->rx_malformed + (uint64_t)g_ctl.bad_frames),
            sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : sig == SIGHUP ? "SIGHUP" :
            sig == SIGQUIT ? "SIGQUIT" : "duration");
    bus_close(b);
    model_free(mdl);
    return rc;
}
