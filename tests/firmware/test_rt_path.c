/* The RT-path proof (ctl.h): after ctl_connect, ctl_tick neither allocates, prints, locks a
 * mutex nor publishes LCM. The binary is linked with --wrap for each of those calls; the
 * wrappers count calls made while the thread-local flag in_rt is set, which is only around
 * ctl_tick. The controller runs the shipped config on a private udp bus against a minimal
 * fake MIT drive (a thread answering every command with mit_encode_reply from a unit-inertia
 * joint), in free clock mode, through enable, a goal, disable, re-enable and e-stop.
 * A control test shows the counters do count (so this test can fail). */
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>

#include <cmocka.h>
#include <lcm/lcm.h>
/* from <sanitizer/allocator_interface.h> (libasan exports it; Debian's gcc ships no header) */
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void *, size_t),
                                              void (*free_hook)(const volatile void *));

#include "armctl_event_t.h"
#include "bus.h"
#include "config.h"
#include "ctl.h"
#include "mit.h"

#define SHIPPED ARMCTL_SRC_DIR "/robots/two_link_planar/two_link_planar.yaml"
#define BUS_URL "udp:239.74.163.9:43997"

/* ------------------------------------------------------------------------------------------ */
/* The wrappers                                                                               */

static _Thread_local bool in_rt;

/* W_HEAP: ASan's allocator hooks, which see every allocation and free of the process (inside
 * libc, liblcm, anything), not only the direct calls --wrap can redirect */
enum { W_MALLOC, W_CALLOC, W_REALLOC, W_FREE, W_PRINTF, W_FPRINTF, W_PUTS, W_FPUTS, W_FWRITE, W_MUTEX, W_LCM,
       W_HEAP, W_SENDTO, W_N };
static const char *const W_NAME[W_N] = { "malloc", "calloc", "realloc", "free", "printf", "fprintf", "puts",
                                         "fputs", "fwrite", "pthread_mutex_lock", "lcm_publish",
                                         "any heap use (ASan hook)", "sendto" };
static atomic_long g_count[W_N];
#define COUNT(w) do { if (in_rt) atomic_fetch_add(&g_count[w], 1); } while (0)

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void  __real_free(void *p);
int   __real_puts(const char *s);
int   __real_fputs(const char *s, FILE *f);
size_t __real_fwrite(const void *p, size_t s, size_t n, FILE *f);
int   __real_pthread_mutex_lock(pthread_mutex_t *m);
int   __real_lcm_publish(lcm_t *l, const char *ch, const void *d, unsigned int n);
ssize_t __real_sendto(int fd, const void *b, size_t n, int fl, const struct sockaddr *a, socklen_t al);

void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t m);
void *__wrap_realloc(void *p, size_t n);
void  __wrap_free(void *p);
int   __wrap_printf(const char *fmt, ...);
int   __wrap_fprintf(FILE *f, const char *fmt, ...);
int   __wrap_puts(const char *s);
int   __wrap_fputs(const char *s, FILE *f);
size_t __wrap_fwrite(const void *p, size_t s, size_t n, FILE *f);
int   __wrap_pthread_mutex_lock(pthread_mutex_t *m);
int   __wrap_lcm_publish(lcm_t *l, const char *ch, const void *d, unsigned int n);
ssize_t __wrap_sendto(int fd, const void *b, size_t n, int fl, const struct sockaddr *a, socklen_t al);

void *__wrap_malloc(size_t n) { COUNT(W_MALLOC); return __real_malloc(n); }
void *__wrap_calloc(size_t n, size_t m) { COUNT(W_CALLOC); return __real_calloc(n, m); }
void *__wrap_realloc(void *p, size_t n) { COUNT(W_REALLOC); return __real_realloc(p, n); }
void  __wrap_free(void *p) { COUNT(W_FREE); __real_free(p); }
int __wrap_printf(const char *fmt, ...)
{
    COUNT(W_PRINTF);
    va_list a;
    va_start(a, fmt);
    const int r = vprintf(fmt, a);
    va_end(a);
    return r;
}
int __wrap_fprintf(FILE *f, const char *fmt, ...)
{
    COUNT(W_FPRINTF);
    va_list a;
    va_start(a, fmt);
    const int r = vfprintf(f, fmt, a);
    va_end(a);
    return r;
}
int __wrap_puts(const char *s) { COUNT(W_PUTS); return __real_puts(s); }
int __wrap_fputs(const char *s, FILE *f) { COUNT(W_FPUTS); return __real_fputs(s, f); }
size_t __wrap_fwrite(const void *p, size_t s, size_t n, FILE *f) { COUNT(W_FWRITE); return __real_fwrite(p, s, n, f); }
int __wrap_pthread_mutex_lock(pthread_mutex_t *m) { COUNT(W_MUTEX); return __real_pthread_mutex_lock(m); }
int __wrap_lcm_publish(lcm_t *l, const char *ch, const void *d, unsigned int n) { COUNT(W_LCM); return __real_lcm_publish(l, ch, d, n); }
ssize_t __wrap_sendto(int fd, const void *b, size_t n, int fl, const struct sockaddr *a, socklen_t al)
{
    COUNT(W_SENDTO);
    return __real_sendto(fd, b, n, fl, a, al);
}

static void heap_alloc_hook(const volatile void *p, size_t n) { (void)p; (void)n; COUNT(W_HEAP); }
static void heap_free_hook(const volatile void *p) { (void)p; COUNT(W_HEAP); }

static void reset_counts(void) { for (int i = 0; i < W_N; i++) atomic_store(&g_count[i], 0); }

/* ------------------------------------------------------------------------------------------ */
/* Fixture: config, buses, the fake drive                                                    */

static armctl_config g_cfg;
static ctl g_ctl;                                  /* ~4 MB: static */

typedef struct {
    bus *b;
    const armctl_config *cfg;
    atomic_bool stop;
    double q[ARMCTL_MAX_JOINTS], qd[ARMCTL_MAX_JOINTS], tau[ARMCTL_MAX_JOINTS];
    atomic_long commands, specials, replies;
} fake_drive;
static fake_drive g_drv;

#define DRIVE_J_KG_M2 1.0
#define DRIVE_DT_S 1e-3

static void drive_reply(fake_drive *d, int j)
{
    const joint_cfg *jc = &d->cfg->joints[j];
    const mit_reply rep = { (uint8_t)(jc->drive.can_id & 0xFF), d->q[j], d->qd[j], d->tau[j] };
    bus_frame f;
    memset(&f, 0, sizeof f);
    f.id = jc->drive.reply_id;
    f.len = MIT_REPLY_LEN;
    mit_encode_reply(&jc->drive.range, &rep, f.data);
    if (bus_send(d->b, &f) == 0) atomic_fetch_add(&d->replies, 1);
}

/* answers each command at once: specials with the state, torque commands after one plant step */
static void *drive_main(void *arg)
{
    fake_drive *d = arg;
    while (!atomic_load(&d->stop)) {
        bus_frame f;
        if (bus_recv(d->b, &f, bus_now_ns() + 10000000ull) != 1) continue;
        const int j = config_joint_by_can_id(d->cfg, f.id);
        if (j < 0) continue;
        const mit_range *r = &d->cfg->joints[j].drive.range;
        mit_cmd c;
        mit_special sp;
        const int rc = mit_decode_cmd(r, f.data, f.len, &c, &sp);
        if (rc < 0) continue;
        if (sp != MIT_SPECIAL_NONE) {
            atomic_fetch_add(&d->specials, 1);
        } else {
            atomic_fetch_add(&d->commands, 1);
            d->tau[j] = mit_drive_torque(r, &c, d->q[j], d->qd[j]);
            d->qd[j] += d->tau[j] / DRIVE_J_KG_M2 * DRIVE_DT_S;
            d->q[j] += d->qd[j] * DRIVE_DT_S;
        }
        drive_reply(d, j);
    }
    return NULL;
}

static pthread_t g_drv_thread;
static bus *g_ctl_bus;

static int setup(void **state)
{
    (void)state;
    char err[512];
    if (config_load(SHIPPED, &g_cfg, err, sizeof err) != 0) { fprintf(stderr, "config: %s\n", err); return -1; }
    g_cfg.clock = CLOCK_MODE_FREE;
    /* controller bus: the drives' reply IDs; drive bus: their command IDs */
    bus_filter fc = { 0 }, fd = { 0 };
    for (size_t j = 0; j < g_cfg.n_joints; j++) {
        fc.ids[fc.n_ids++] = g_cfg.joints[j].drive.reply_id;
        fd.ids[fd.n_ids++] = g_cfg.joints[j].drive.can_id;
    }
    g_ctl_bus = bus_open(BUS_URL, &fc, err, sizeof err);
    if (!g_ctl_bus) { fprintf(stderr, "controller bus: %s\n", err); return -1; }
    memset(&g_drv, 0, sizeof g_drv);
    g_drv.cfg = &g_cfg;
    g_drv.b = bus_open(BUS_URL, &fd, err, sizeof err);
    if (!g_drv.b) { fprintf(stderr, "drive bus: %s\n", err); return -1; }
    g_drv.q[0] = -1.5708;                          /* the arm hangs */
    if (pthread_create(&g_drv_thread, NULL, drive_main, &g_drv) != 0) return -1;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    atomic_store(&g_drv.stop, true);
    pthread_join(g_drv_thread, NULL);
    bus_close(g_drv.b);
    bus_close(g_ctl_bus);
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Tests                                                                                       */

/* The control: each wrapper counts while in_rt is set, and only then. */
static void test_counters_count(void **state)
{
    (void)state;
    reset_counts();
    void *p = malloc(16);                          /* outside: not counted */
    free(p);
    for (int i = 0; i < W_N; i++) if (atomic_load(&g_count[i]) != 0) fail_msg("%s counted outside the RT flag", W_NAME[i]);
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    pthread_mutex_t mx = PTHREAD_MUTEX_INITIALIZER;
    FILE *null = fopen("/dev/null", "w");
    assert_non_null(null);
    in_rt = true;
    void *volatile keep;                           /* volatile: the allocations are not elided */
    keep = malloc(16);
    keep = realloc(keep, 32);
    free(keep);
    keep = calloc(2, 8);
    free(keep);
    printf("counted printf %d\n", 1);
    fprintf(null, "counted fprintf %d\n", 1);
    /* through a volatile pointer so the compiler keeps each call as written (it turns constant
     * fputs into fwrite and one-byte fwrite into fputc) */
    const char *volatile txt = "counted\n";
    volatile size_t one = 1;
    puts(txt);
    fputs(txt, null);
    fwrite(txt, one, 2, null);
    pthread_mutex_lock(&mx);
    armctl_event_t ev = { .t_mono_ns = 1, .tick = 2, .severity = 0, .source = (char *)"test", .text = (char *)"x" };
    const int pub = armctl_event_t_publish(lcm, "TEST", &ev);
    in_rt = false;
    pthread_mutex_unlock(&mx);
    fclose(null);
    lcm_destroy(lcm);
    if (pub != 0) fail_msg("memq publish failed");
    for (int i = 0; i < W_N; i++) {
        const long n = atomic_load(&g_count[i]);
        if (i == W_SENDTO) continue;               /* memq:// does not send */
        printf("control: %-18s counted %ld\n", W_NAME[i], n);
        if (n < 1) fail_msg("the %s wrapper did not count a call made with the RT flag set", W_NAME[i]);
    }
    reset_counts();
}

static int64_t tick_n(int64_t n, uint64_t *last_tick_ns)
{
    int64_t done = 0;
    for (int64_t i = 0; i < n; i++) {
        const uint64_t now = bus_now_ns();
        in_rt = true;
        ctl_tick(&g_ctl, now, now);
        in_rt = false;
        *last_tick_ns = bus_now_ns() - now;
        done++;
    }
    return done;
}

static void post(int kind, int seq, const double *goal, double dur)
{
    ctl_cmd_rec m;
    memset(&m, 0, sizeof m);
    m.kind = kind;
    m.seq = seq;
    m.duration_s = dur;
    if (goal) memcpy(m.q_goal_rad, goal, sizeof(double) * g_cfg.n_joints);
    const char *why = NULL;
    if (ctl_post_command(&g_ctl, &m, &why) != 0) fail_msg("command %d refused: %s", kind, why);
}

static void expect_state(ctl_state want, const char *when)
{
    const int s = atomic_load(&g_ctl.state);
    if (s != (int)want) fail_msg("%s: state %s, expected %s", when, ctl_state_name((ctl_state)s), ctl_state_name(want));
}

static void test_tick_does_not_allocate_print_lock_or_publish(void **state)
{
    (void)state;
    char err[512];
    /* Fixture: the controller on its bus, connected to the fake drives */
    if (ctl_init(&g_ctl, &g_cfg, g_ctl_bus, NULL, NULL, CLOCK_MODE_FREE, false, err, sizeof err) != 0)
        fail_msg("ctl_init: %s", err);
    if (ctl_connect(&g_ctl, 3000, err, sizeof err) != 0) fail_msg("ctl_connect: %s", err);
    expect_state(CTL_CONFIGURED, "after connect");
    reset_counts();

    /* Test: 2200 ticks through enable, goal, disable, re-enable, e-stop */
    const double goal[2] = { -1.0, 0.5 };
    uint64_t dt_ns = 0, worst_ns = 0;
    int64_t ticks = 0;
    const struct { int64_t at; int kind; } script[] = {
        { 100, CMD_ENABLE }, { 700, CMD_GOAL }, { 1500, CMD_DISABLE }, { 1600, CMD_ENABLE }, { 1800, CMD_ESTOP }, { 2200, 0 } };
    const ctl_state after[] = { CTL_ENABLED, CTL_ENABLED, CTL_CONFIGURED, CTL_ENABLED, CTL_ESTOPPED };
    int seq = 1;
    for (size_t s = 0; s < sizeof script / sizeof script[0]; s++) {
        while (ticks < script[s].at) {
            ticks += tick_n(1, &dt_ns);
            if (dt_ns > worst_ns) worst_ns = dt_ns;
        }
        if (script[s].kind == 0) break;
        post(script[s].kind, seq++, script[s].kind == CMD_GOAL ? goal : NULL, 1.0);
        ticks += tick_n(1, &dt_ns);
        expect_state(after[s], script[s].kind == CMD_ENABLE ? "enable" : script[s].kind == CMD_GOAL ? "goal" :
                               script[s].kind == CMD_DISABLE ? "disable" : "estop");
    }

    /* Assert: nothing forbidden happened inside a tick */
    printf("%lld ticks, worst tick %.3f ms; calls inside ctl_tick:\n", (long long)ticks, (double)worst_ns * 1e-6);
    for (int i = 0; i < W_N; i++) printf("  %-18s %ld\n", W_NAME[i], atomic_load(&g_count[i]));
    for (int i = 0; i < W_N; i++) {
        if (i == W_SENDTO) continue;
        if (atomic_load(&g_count[i]) != 0)
            fail_msg("ctl_tick called %s %ld times (must be 0 on the RT path)", W_NAME[i], atomic_load(&g_count[i]));
    }
    /* and the loop did real work: one command per joint per tick, fresh feedback every tick */
    const long sends = atomic_load(&g_count[W_SENDTO]);
    if (sends != ticks * (long)g_cfg.n_joints) fail_msg("%ld sends in %lld ticks for %zu joints", sends, (long long)ticks, g_cfg.n_joints);
    if (atomic_load(&g_ctl.tick) != ticks) fail_msg("ctl tick counter %lld, ran %lld", (long long)atomic_load(&g_ctl.tick), (long long)ticks);
    if (g_ctl.missed_feedback != 0) fail_msg("missed feedback %lld times", (long long)g_ctl.missed_feedback);
    if (g_ctl.bad_frames != 0 || g_ctl.foreign_frames != 0)
        fail_msg("bad frames %lld, foreign frames %lld", (long long)g_ctl.bad_frames, (long long)g_ctl.foreign_frames);
    const long cmds = atomic_load(&g_drv.commands);
    if (cmds < ticks * (long)g_cfg.n_joints - 2) fail_msg("the drives saw %ld torque commands in %lld ticks", cmds, (long long)ticks);

    /* the telemetry side of the rings: every tick sampled, fresh; the goal was tracked; no
     * torque after the e-stop */
    ctl_sample smp;
    int64_t n_samples = 0, n_fresh = 0, n_torque_after_estop = 0;
    double err_goal = NAN, max_tau = 0.0;
    while (spsc_pop(&g_ctl.samples, &smp)) {
        n_samples++;
        bool all = true;
        for (size_t j = 0; j < g_cfg.n_joints; j++) {
            all = all && smp.fresh[j];
            if (!isfinite(smp.tau_cmd_Nm[j])) fail_msg("tick %lld: non-finite torque", (long long)smp.tick);
            if (fabs(smp.tau_cmd_Nm[j]) > max_tau) max_tau = fabs(smp.tau_cmd_Nm[j]);
            if (smp.state == CTL_ESTOPPED && smp.tau_cmd_Nm[j] != 0.0) n_torque_after_estop++;
        }
        n_fresh += all;
        if (smp.tick == 1499) err_goal = fmax(fabs(smp.q_rad[0] - goal[0]), fabs(smp.q_rad[1] - goal[1]));
    }
    printf("samples %lld, all fresh %lld, |q - goal| at tick 1499 %.4f rad, max |tau| %.2f N m\n", (long long)n_samples,
           (long long)n_fresh, err_goal, max_tau);
    if (n_samples != ticks || n_fresh != ticks) fail_msg("%lld samples, %lld with fresh feedback, for %lld ticks",
                                                         (long long)n_samples, (long long)n_fresh, (long long)ticks);
    if (!(err_goal < 0.05)) fail_msg("0.8 s after the goal's end the arm is %.4f rad from it", err_goal);
    if (max_tau == 0.0) fail_msg("the law never commanded torque");
    if (n_torque_after_estop != 0) fail_msg("%lld nonzero torques after the e-stop", (long long)n_torque_after_estop);
    ctl_event_rec ev;
    int accepted = 0, refused = 0;
    while (spsc_pop(&g_ctl.events, &ev)) { accepted += ev.code == EV_CMD_ACCEPTED; refused += ev.code == EV_CMD_REFUSED; }
    if (accepted != 5 || refused != 0) fail_msg("events: %d commands accepted, %d refused; expected 5 / 0", accepted, refused);
    if (atomic_load(&g_ctl.goal_seq) != 2) fail_msg("goal_seq %d, expected 2", atomic_load(&g_ctl.goal_seq));
}

/* ctl_run itself on the realtime clock (the sleep, the timing, the statistics windows, the
 * overrun events), with the flag set for the whole loop on its own thread, as armctl runs it */
typedef struct { int64_t ran; } run_args;
static void *run_main(void *arg)
{
    run_args *a = arg;
    in_rt = true;
    a->ran = ctl_run(&g_ctl, 500);
    in_rt = false;
    return NULL;
}

static void test_realtime_loop_does_not_allocate_print_lock_or_publish(void **state)
{
    (void)state;
    char err[512];
    /* Fixture: a fresh controller on the realtime clock, enabled from its first tick */
    if (ctl_init(&g_ctl, &g_cfg, g_ctl_bus, NULL, NULL, CLOCK_MODE_REALTIME, true, err, sizeof err) != 0)
        fail_msg("ctl_init: %s", err);
    if (ctl_connect(&g_ctl, 3000, err, sizeof err) != 0) fail_msg("ctl_connect: %s", err);
    reset_counts();
    /* Test: 500 ticks at 1 kHz */
    run_args a = { 0 };
    pthread_t th;
    if (pthread_create(&th, NULL, run_main, &a) != 0) fail_msg("thread");
    pthread_join(th, NULL);
    /* Assert */
    for (int i = 0; i < W_N; i++) {
        const long n = atomic_load(&g_count[i]);
        if (i == W_SENDTO) continue;
        if (n != 0) fail_msg("ctl_run called %s %ld times in %lld realtime ticks", W_NAME[i], n, (long long)a.ran);
    }
    ctl_stats_rec w;
    int windows = 0;
    while (spsc_pop(&g_ctl.stats, &w)) windows++;
    printf("realtime: %lld ticks, %ld sends, %d statistics windows, %lld overruns, missed feedback %lld\n",
           (long long)a.ran, atomic_load(&g_count[W_SENDTO]), windows, (long long)g_ctl.overruns,
           (long long)g_ctl.missed_feedback);
    if (a.ran != 500) fail_msg("ctl_run ran %lld ticks, asked 500", (long long)a.ran);
    if (atomic_load(&g_count[W_SENDTO]) != 500 * (long)g_cfg.n_joints) fail_msg("sends do not match the ticks");
    if (windows < 4) fail_msg("%d statistics windows in 0.5 s at stats_period_ms %u", windows, g_cfg.stats_period_ms);
}

int main(void)
{
    if (__sanitizer_install_malloc_and_free_hooks(heap_alloc_hook, heap_free_hook) == 0) {
        fprintf(stderr, "test_rt_path: ASan's allocator hooks did not install\n");
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counters_count),
        cmocka_unit_test(test_tick_does_not_allocate_print_lock_or_publish),
        cmocka_unit_test(test_realtime_loop_does_not_allocate_print_lock_or_publish),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
