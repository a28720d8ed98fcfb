/* armctl-cmd: send one command to a running armctl over LCM and wait for its answer.
 *   armctl-cmd enable | disable | estop
 *   armctl-cmd goal Q1,Q2,... [--duration S]
 * Options: --lcm URL (default $LCM_DEFAULT_URL or udpm://239.255.76.67:7667?ttl=0),
 *          --timeout-ms N (default 2000), --seq N.
 * Exit status: 0 accepted, 1 refused, 2 bad usage, 3 no answer. */
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "armctl_command_t.h"
#include "config.h"
#include "armctl_event_t.h"

#define DEFAULT_LCM_URL "udpm://239.255.76.67:7667?ttl=0"
#define MAX_Q 12

typedef struct { int32_t seq; int answered; int accepted; char text[256]; } wait_ctx;

static void on_event(const lcm_recv_buf_t *rb, const char *ch, const armctl_event_t *e, void *user)
{
    (void)rb; (void)ch;
    wait_ctx *w = user;
    char key[32];
    snprintf(key, sizeof key, "seq=%d ", w->seq);
    if (strncmp(e->text, "command ", 8) != 0 || strstr(e->text, key) == NULL) return;
    w->answered = 1;
    w->accepted = strstr(e->text, " accepted") != NULL;
    snprintf(w->text, sizeof w->text, "%s", e->text);
}

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000ll + ts.tv_nsec;
}

static void usage(void)
{
    fprintf(stderr, "usage: armctl-cmd enable|disable|estop|goal Q1,Q2,... [--duration S] [--lcm URL] "
                    "[--timeout-ms N] [--seq N]\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) { usage(); return 2; }
    const char *url = getenv("LCM_DEFAULT_URL") ? getenv("LCM_DEFAULT_URL") : DEFAULT_LCM_URL;
    double duration_s = 2.0;
    long timeout_ms = 2000;
    double q[MAX_Q];
    int n = 0;
    armctl_command_t m;
    memset(&m, 0, sizeof m);
    m.seq = (int32_t)((mono_ns() / 1000) % 1000000000);
    const char *verb = argv[1];
    int argi = 2;
    if (strcmp(verb, "enable") == 0) m.kind = ARMCTL_COMMAND_T_KIND_ENABLE;
    else if (strcmp(verb, "disable") == 0) m.kind = ARMCTL_COMMAND_T_KIND_DISABLE;
    else if (strcmp(verb, "estop") == 0) m.kind = ARMCTL_COMMAND_T_KIND_ESTOP;
    else if (strcmp(verb, "goal") == 0) {
        m.kind = ARMCTL_COMMAND_T_KIND_GOAL;
        if (argc < 3) { fprintf(stderr, "armctl-cmd: goal needs joint positions, e.g. goal -1.2,0.5\n"); return 2; }
        char *s = argv[2], *end;
        for (;;) {
            if (n >= MAX_Q) { fprintf(stderr, "armctl-cmd: more than %d joint values\n", MAX_Q); return 2; }
            q[n] = strtod(s, &end);
            if (end == s || !isfinite(q[n])) { fprintf(stderr, "armctl-cmd: goal value %d ('%s') is not a number\n", n + 1, s); return 2; }
            n++;
            if (*end == ',') { s = end + 1; continue; }
            if (*end != '\0') { fprintf(stderr, "armctl-cmd: unexpected '%s' in goal\n", end); return 2; }
            break;
        }
        argi = 3;
    } else { usage(); return 2; }
    for (; argi < argc; argi++) {
        const char *a = argv[argi], *v = argi + 1 < argc ? argv[argi + 1] : NULL;
        if (!v) { fprintf(stderr, "armctl-cmd: %s needs a value\n", a); return 2; }
        if (strcmp(a, "--duration") == 0) duration_s = atof(v);
        else if (strcmp(a, "--lcm") == 0) url = v;
        else if (strcmp(a, "--timeout-ms") == 0) timeout_ms = atol(v);
        else if (strcmp(a, "--seq") == 0) m.seq = atoi(v);
        else { fprintf(stderr, "armctl-cmd: unknown option '%s'\n", a); usage(); return 2; }
        argi++;
    }
    if (m.kind == ARMCTL_COMMAND_T_KIND_GOAL && !(duration_s > 0.0)) {
        fprintf(stderr, "armctl-cmd: --duration must be > 0\n");
        return 2;
    }
    if (!lcm_url_is_local(url)) {
        fprintf(stderr, "armctl-cmd: LCM '%s' must keep ttl=0 (or be memq://, file://)\n", url);
        return 2;
    }
    lcm_t *lcm = lcm_create(url);
    if (!lcm) { fprintf(stderr, "armctl-cmd: LCM '%s' did not start\n", url); return 3; }
    wait_ctx w = { .seq = m.seq };
    armctl_event_t_subscribe(lcm, "ARMCTL_EVENT", on_event, &w);
    m.t_mono_ns = mono_ns();
    m.n = n;
    m.q_goal_rad = q;
    m.duration_s = duration_s;
    if (armctl_command_t_publish(lcm, "ARMCTL_COMMAND", &m) != 0) {
        fprintf(stderr, "armctl-cmd: publish failed\n");
        return 3;
    }
    const int64_t until = mono_ns() + timeout_ms * 1000000ll;
    while (!w.answered && mono_ns() < until) lcm_handle_timeout(lcm, 50);
    lcm_destroy(lcm);
    if (!w.answered) {
        fprintf(stderr, "armctl-cmd: no answer from armctl within %ld ms (is it running on %s?)\n", timeout_ms, url);
        return 3;
    }
    printf("%s\n", w.text);
    return w.accepted ? 0 : 1;
}
