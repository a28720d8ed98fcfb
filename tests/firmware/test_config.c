/* Tests of firmware/config.c: the shipped config loads with the values written in it, and each
 * kind of broken copy is refused with "<file>:<line>: <field>: <what>" naming the right file,
 * line and field path. The broken copies are the shipped text with one edit, written to a
 * temporary folder next to a copy of the URDF; the expected line is found in the edited text. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "config.h"

#define ROBOT_DIR ARMCTL_SRC_DIR "/robots/two_link_planar"
#define SHIPPED ROBOT_DIR "/two_link_planar.yaml"
#define URDF_NAME "two_link_planar.urdf"

/* ------------------------------------------------------------------------------------------ */
/* Fixture                                                                                    */

static char g_tmp[256];
static char *g_text;                     /* the shipped YAML */
static armctl_config g_cfg;              /* large: static */

static char *slurp(const char *path, size_t *n_out)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    const long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    if (fread(buf, 1, (size_t)n, f) != (size_t)n) { free(buf); fclose(f); return NULL; }
    buf[n] = '\0';
    fclose(f);
    if (n_out) *n_out = (size_t)n;
    return buf;
}

static void write_file(const char *path, const char *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, n, f) != n) fail_msg("cannot write %s", path);
    fclose(f);
}

static int setup(void **state)
{
    (void)state;
    snprintf(g_tmp, sizeof g_tmp, "/tmp/armctl_test_config_XXXXXX");
    if (mkdtemp(g_tmp) == NULL) return -1;
    g_text = slurp(SHIPPED, NULL);
    size_t n;
    char *urdf = slurp(ROBOT_DIR "/" URDF_NAME, &n);
    if (!g_text || !urdf) return -1;
    char p[512];
    snprintf(p, sizeof p, "%s/%s", g_tmp, URDF_NAME);
    FILE *f = fopen(p, "wb");
    if (!f) return -1;
    fwrite(urdf, 1, n, f);
    fclose(f);
    free(urdf);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_tmp);   /* our own mkdtemp folder */
    if (g_tmp[0] && strncmp(g_tmp, "/tmp/armctl_test_config_", 24) == 0 && system(cmd) != 0) return -1;
    free(g_text);
    return 0;
}

/* 1-based line of the first line of text containing needle (0: none) */
static unsigned line_of(const char *text, const char *needle)
{
    const char *at = strstr(text, needle);
    if (!at) return 0;
    unsigned line = 1;
    for (const char *p = text; p < at; p++) line += *p == '\n';
    return line;
}

/* The shipped text with the first occurrence of `find` replaced by `repl`, written to
 * <tmp>/<name>.yaml; returns the edited text (static, valid until the next call) and the path. */
static char *variant(const char *name, const char *find, const char *repl, char *path, size_t pathlen)
{
    static char out[16384];
    const char *at = strstr(g_text, find);
    if (!at) fail_msg("fixture: '%s' not in the shipped config", find);
    const size_t pre = (size_t)(at - g_text), fl = strlen(find), rl = strlen(repl), tl = strlen(g_text);
    if (tl - fl + rl + 1 > sizeof out) fail_msg("fixture: config text too long");
    memcpy(out, g_text, pre);
    memcpy(out + pre, repl, rl);
    memcpy(out + pre + rl, at + fl, tl - pre - fl + 1);
    snprintf(path, pathlen, "%s/%s.yaml", g_tmp, name);
    write_file(path, out, strlen(out));
    return out;
}

/* Loads a broken variant and checks "<path>:<line>: <field>" plus a word of the message;
 * the line may be up to `slack` after the line of line_needle. */
static void expect_error_at(const char *name, const char *find, const char *repl, const char *line_needle,
                            unsigned slack, const char *field, const char *what)
{
    char path[512];
    const char *text = variant(name, find, repl, path, sizeof path);
    const unsigned line = line_of(text, line_needle);
    if (line == 0) fail_msg("fixture: '%s' not in the edited text", line_needle);
    char err[1024] = "";
    const int rc = config_load(path, &g_cfg, err, sizeof err);
    printf("%-18s -> %s\n", name, err);
    if (rc != -1) fail_msg("%s: broken config was accepted", name);
    bool ok = false;
    char want[768];
    for (unsigned l = line; l <= line + slack && !ok; l++) {
        snprintf(want, sizeof want, "%s:%u: %s: ", path, l, field);
        ok = strncmp(err, want, strlen(want)) == 0;
    }
    if (!ok) fail_msg("%s: error '%s' does not start with '%s:%u%s: %s: '", name, err, path, line,
                      slack ? "(+1)" : "", field);
    if (what && strstr(err, what) == NULL) fail_msg("%s: error '%s' does not say '%s'", name, err, what);
}

static void expect_error(const char *name, const char *find, const char *repl, const char *line_needle,
                         const char *field, const char *what)
{
    expect_error_at(name, find, repl, line_needle, 0, field, what);
}

/* ------------------------------------------------------------------------------------------ */
/* Tests                                                                                       */

static void test_shipped_config_loads(void **state)
{
    (void)state;
    char err[512] = "";
    if (config_load(SHIPPED, &g_cfg, err, sizeof err) != 0) fail_msg("shipped config refused: %s", err);
    const armctl_config *c = &g_cfg;
    assert_string_equal(c->robot_name, "two_link_planar");
    if (strcmp(c->urdf_path, ROBOT_DIR "/" URDF_NAME) != 0) fail_msg("urdf resolved to '%s'", c->urdf_path);
    assert_string_equal(c->bus_url, "udp:239.74.163.2:43113");
    assert_string_equal(c->lcm_url, "udpm://239.255.76.67:7667?ttl=0");
    assert_string_equal(c->law, "pid");
    assert_string_equal(c->estimator, "filtered_derivative");
    if (c->gravity_m_s2 != 9.8 || c->estimator_nu != 0.8 || c->traj_start_delay_s != 0.5)
        fail_msg("g %g nu %g delay %g, expected 9.8 0.8 0.5", c->gravity_m_s2, c->estimator_nu, c->traj_start_delay_s);
    assert_int_equal(c->rate_hz, 1000);
    assert_int_equal(c->feedback_timeout_us, 600);
    assert_int_equal(c->free_feedback_timeout_ms, 1000);
    assert_int_equal(c->clock, CLOCK_MODE_REALTIME);
    assert_int_equal(c->rt_priority, 80);
    assert_int_equal(c->cpu, -1);
    assert_int_equal(c->state_decimation, 1);
    assert_int_equal(c->stats_period_ms, 100);
    assert_int_equal(c->n_joints, 2);
    const struct { const char *name; uint32_t id, reply; double tau, tmax, kp, ki, kd, il; } J[2] = {
        { "shoulder", 0x01, 0x101, 60.0, 80.0, 900.0, 3000.0, 60.0, 45.0 },
        { "elbow", 0x02, 0x102, 30.0, 40.0, 400.0, 1500.0, 25.0, 20.0 } };
    for (int j = 0; j < 2; j++) {
        const joint_cfg *jc = &c->joints[j];
        assert_string_equal(jc->name, J[j].name);
        assert_string_equal(jc->drive.protocol, "mit");
        if (jc->drive.can_id != J[j].id || jc->drive.reply_id != J[j].reply)
            fail_msg("%s: can_id 0x%X reply 0x%X, expected 0x%X 0x%X", jc->name, jc->drive.can_id, jc->drive.reply_id, J[j].id, J[j].reply);
        if (jc->tau_max_Nm != J[j].tau || jc->drive.range.t_max_Nm != J[j].tmax || jc->pid.kp_Nm_rad != J[j].kp ||
            jc->pid.ki_Nm_rad_s != J[j].ki || jc->pid.kd_Nm_s_rad != J[j].kd || jc->pid.i_limit_Nm != J[j].il ||
            jc->pid.kaw_1_s != 30.0 || jc->pid.antiwindup != ANTIWINDUP_BACK_CALCULATION)
            fail_msg("%s: tau %g tmax %g kp %g ki %g kd %g il %g kaw %g aw %d", jc->name, jc->tau_max_Nm,
                     jc->drive.range.t_max_Nm, jc->pid.kp_Nm_rad, jc->pid.ki_Nm_rad_s, jc->pid.kd_Nm_s_rad,
                     jc->pid.i_limit_Nm, jc->pid.kaw_1_s, jc->pid.antiwindup);
        if (jc->q_min_rad != -3.0 || jc->q_max_rad != 3.0 || jc->drive.range.p_max_rad != 6.5 ||
            jc->drive.range.v_max_rad_s != 30.0 || jc->drive.range.kp_max != 500.0 || jc->drive.range.kd_max != 5.0)
            fail_msg("%s: limits or drive ranges differ from the file", jc->name);
    }
    assert_int_equal(c->n_waypoints, 5);
    const double wp[5][3] = { { 0, -1.5708, 0 }, { 2, -0.6, 1.2 }, { 4, 0.2, -0.8 }, { 6, -0.9, 0.6 }, { 8, -1.5708, 0 } };
    for (int w = 0; w < 5; w++) {
        if (c->waypoints[w].t_s != wp[w][0] || c->waypoints[w].q_rad[0] != wp[w][1] || c->waypoints[w].q_rad[1] != wp[w][2])
            fail_msg("waypoint %d: t %g q %g %g", w, c->waypoints[w].t_s, c->waypoints[w].q_rad[0], c->waypoints[w].q_rad[1]);
    }
    assert_int_equal(config_joint_by_can_id(c, 0x02), 1);
    assert_int_equal(config_joint_by_can_id(c, 0x03), -1);
    assert_int_equal(config_joint_by_reply(c, 0x101, 0x01), 0);
    assert_int_equal(config_joint_by_reply(c, 0x102, 0x02), 1);
    assert_int_equal(config_joint_by_reply(c, 0x102, 0x01), -1);   /* wrong drive byte */
}

static void test_unknown_key(void **state)
{
    (void)state;
    expect_error("unknown_key", "  gravity_m_s2: 9.8", "  gravity_m_s2: 9.8\n  colour: blue", "colour:",
                 "robot.colour", "unknown key");
    expect_error("unknown_key_pid", "kaw_1_s: 30.0 }", "kaw_1_s: 30.0, kff: 1 }", "kff:", "joints[0].pid.kff", "unknown key");
}

static void test_missing_field(void **state)
{
    (void)state;
    /* no line of its own: the mapping that lacks the field, at its key's line or the line its
     * block starts on (libcyaml's position of the mapping) */
    expect_error_at("missing_field", "  stats_period_ms: 100                # ARMCTL_STATS at 10 Hz\n", "", "telemetry:",
                    1, "telemetry.stats_period_ms", "missing");
    /* inside a flow mapping of a sequence entry */
    expect_error("missing_kd", "kd: 25.0, ", "", "kp: 400.0", "joints[1].pid.kd", "missing");
}

static void test_wrong_type(void **state)
{
    (void)state;
    expect_error("wrong_type", "rate_hz: 1000", "rate_hz: fast", "rate_hz:", "loop.rate_hz", NULL);
    expect_error("wrong_enum", "clock: realtime", "clock: wallclock", "clock: wallclock", "loop.clock", NULL);
}

static void test_out_of_range(void **state)
{
    (void)state;
    expect_error("nu_range", "estimator_nu: 0.8", "estimator_nu: 1.5", "estimator_nu:", "control.estimator_nu", "1.5");
    expect_error("neg_kp", "pid: { kp: 400.0", "pid: { kp: -400.0", "kp: -400.0", "joints[1].pid.kp", "-400");
    expect_error("tau_over_tmax", "tau_max_Nm: 60.0", "tau_max_Nm: 90.0", "tau_max_Nm: 90.0", "joints[0].tau_max_Nm",
                 "t_max_Nm 80");
    /* a field on the continuation line of a two-line flow mapping */
    expect_error("neg_tmax", "t_max_Nm: 40.0", "t_max_Nm: -40.0", "t_max_Nm: -40.0", "joints[1].drive.t_max_Nm", "-40");
}

static void test_duplicate_can_id(void **state)
{
    (void)state;
    expect_error("dup_can_id", "can_id: 0x02", "can_id: 0x01", "reply_id: 0x102", "joints[1].drive.can_id", "shoulder");
}

static void test_waypoints(void **state)
{
    (void)state;
    expect_error("wp_joints", "{ t_s: 2.0, q_rad: [-0.6, 1.2] }", "{ t_s: 2.0, q_rad: [-0.6, 1.2, 0.3] }", "[-0.6, 1.2, 0.3]",
                 "trajectory.waypoints[1].q_rad", "3 values for 2 joints");
    expect_error("wp_time", "{ t_s: 4.0,", "{ t_s: 2.0,", "q_rad: [0.2, -0.8]", "trajectory.waypoints[2].t_s", "later");
}

static void test_missing_urdf(void **state)
{
    (void)state;
    expect_error("no_urdf", "urdf: two_link_planar.urdf", "urdf: nosuch.urdf", "urdf:", "robot.urdf", "nosuch.urdf");
}

static void test_nonexistent_and_malformed(void **state)
{
    (void)state;
    char path[512], err[1024] = "";
    snprintf(path, sizeof path, "%s/does_not_exist.yaml", g_tmp);
    if (config_load(path, &g_cfg, err, sizeof err) != -1) fail_msg("missing file accepted");
    printf("%-18s -> %s\n", "nonexistent", err);
    if (strstr(err, path) == NULL || strstr(err, "cannot open") == NULL) fail_msg("error '%s' does not name %s", err, path);

    /* an unclosed flow sequence: the parser's error must name the file and a line at or
     * after the broken one */
    const char *text = variant("malformed", "q_rad: [0.2, -0.8] }", "q_rad: [0.2, -0.8 }", path, sizeof path);
    const unsigned bad = line_of(text, "[0.2, -0.8 }");
    if (config_load(path, &g_cfg, err, sizeof err) != -1) fail_msg("malformed YAML accepted");
    printf("%-18s -> %s\n", "malformed", err);
    char want[600];
    snprintf(want, sizeof want, "%s:", path);
    if (strncmp(err, want, strlen(want)) != 0) fail_msg("error '%s' does not start with '%s'", err, want);
    unsigned got = 0;
    if (sscanf(err + strlen(want), "%u", &got) != 1) fail_msg("error '%s' has no line number", err);
    if (got != bad) fail_msg("malformed YAML reported at line %u, the broken line is %u", got, bad);
}

/* A tab where indentation is expected: libyaml's scanner error is on the tab's own line. */
static void test_malformed_tab_line(void **state)
{
    (void)state;
    char path[512], err[1024] = "", want[600];
    unsigned got = 0;
    const char *text = variant("tab", "  rate_hz: 1000", "\trate_hz: 1000", path, sizeof path);
    const unsigned tab_line = line_of(text, "\trate_hz");
    if (config_load(path, &g_cfg, err, sizeof err) != -1) fail_msg("tab-indented YAML accepted");
    printf("%-18s -> %s\n", "tab", err);
    snprintf(want, sizeof want, "%s:", path);
    if (strncmp(err, want, strlen(want)) != 0) fail_msg("error '%s' does not start with '%s'", err, want);
    if (sscanf(err + strlen(want), "%u", &got) != 1) fail_msg("error '%s' has no line number", err);
    if (got != tab_line) fail_msg("the tab is on line %u, the error names line %u: %s", tab_line, got, err);

}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shipped_config_loads),
        cmocka_unit_test(test_unknown_key),
        cmocka_unit_test(test_missing_field),
        cmocka_unit_test(test_wrong_type),
        cmocka_unit_test(test_out_of_range),
        cmocka_unit_test(test_duplicate_can_id),
        cmocka_unit_test(test_waypoints),
        cmocka_unit_test(test_missing_urdf),
        cmocka_unit_test(test_nonexistent_and_malformed),
        cmocka_unit_test(test_malformed_tab_line),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
