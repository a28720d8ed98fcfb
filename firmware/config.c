/* YAML configuration: libcyaml schema (types, unknown keys, missing fields), then range and
 * consistency checks here. Every error reads "<file>:<line>: <field>: <what>"; the line of a
 * field found invalid after loading comes from a libyaml pass over the same file. */
#include "config.h"

#include <cyaml/cyaml.h>
#include <yaml.h>

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the YAML shape (raw, as loaded) ---- */
typedef struct {
    char name[ARMCTL_NAME_LEN];
    char urdf[ARMCTL_PATH_LEN];
    double gravity_m_s2;
} y_robot;
typedef struct {
    char url[ARMCTL_URL_LEN];
    unsigned feedback_timeout_us;
    unsigned free_feedback_timeout_ms;
    unsigned max_missed_ticks;
} y_bus;
typedef struct {
    unsigned rate_hz;
    int clock;
    int rt_priority;
    int cpu;
} y_loop;
typedef struct {
    char lcm_url[ARMCTL_URL_LEN];
    unsigned state_decimation;
    unsigned stats_period_ms;
} y_telemetry;
typedef struct {
    char law[ARMCTL_NAME_LEN];
    char estimator[ARMCTL_NAME_LEN];
    double estimator_nu;
} y_control;
typedef struct {
    double t_s;
    double q_rad[ARMCTL_MAX_JOINTS];
    unsigned n_q;
} y_waypoint;
typedef struct {
    double start_delay_s;
    y_waypoint waypoints[ARMCTL_MAX_WAYPOINTS];
    unsigned n_waypoints;
} y_trajectory;
typedef struct {
    char protocol[ARMCTL_NAME_LEN];
    unsigned can_id, reply_id;
    double p_max_rad, v_max_rad_s, t_max_Nm, kp_max, kd_max;
} y_drive;
typedef struct {
    double kp, ki, kd, i_limit_Nm;
    int antiwindup;
    double kaw_1_s;
} y_pid;
typedef struct {
    double gear_ratio, rotor_inertia_kg_m2;
} y_motor;
typedef struct {
    char name[ARMCTL_NAME_LEN];
    double q_min_rad, q_max_rad, tau_max_Nm;
    y_drive drive;
    y_pid pid;
    y_motor motor;
} y_joint;
typedef struct {
    y_robot robot;
    y_bus bus;
    y_loop loop;
    y_telemetry telemetry;
    y_control control;
    y_trajectory trajectory;
    y_joint joints[ARMCTL_MAX_JOINTS];
    unsigned n_joints;
} y_config;

#define REQ CYAML_FLAG_DEFAULT
#define STRICT CYAML_FLAG_STRICT

static const cyaml_schema_field_t robot_f[] = {
    CYAML_FIELD_STRING("name", REQ, y_robot, name, 1),
    CYAML_FIELD_STRING("urdf", REQ, y_robot, urdf, 1),
    CYAML_FIELD_FLOAT("gravity_m_s2", STRICT, y_robot, gravity_m_s2),
    CYAML_FIELD_END
};
static const cyaml_schema_field_t bus_f[] = {
    CYAML_FIELD_STRING("url", REQ, y_bus, url, 1),
    CYAML_FIELD_UINT("feedback_timeout_us", REQ, y_bus, feedback_timeout_us),
    CYAML_FIELD_UINT("free_feedback_timeout_ms", REQ, y_bus, free_feedback_timeout_ms),
    CYAML_FIELD_UINT("max_missed_ticks", REQ, y_bus, max_missed_ticks),
    CYAML_FIELD_END
};
static const cyaml_strval_t clock_names[] = {
    { "realtime", CLOCK_MODE_REALTIME }, { "free", CLOCK_MODE_FREE },
};
static const cyaml_schema_field_t loop_f[] = {
    CYAML_FIELD_UINT("rate_hz", REQ, y_loop, rate_hz),
    CYAML_FIELD_ENUM("clock", STRICT, y_loop, clock, clock_names, 2),
    CYAML_FIELD_INT("rt_priority", REQ, y_loop, rt_priority),
    CYAML_FIELD_INT("cpu", REQ, y_loop, cpu),
    CYAML_FIELD_END
};
static const cyaml_schema_field_t telemetry_f[] = {
    CYAML_FIELD_STRING("lcm_url", REQ, y_telemetry, lcm_url, 1),
    CYAML_FIELD_UINT("state_decimation", REQ, y_telemetry, state_decimation),
    CYAML_FIELD_UINT("stats_period_ms", REQ, y_telemetry, stats_period_ms),
    CYAML_FIELD_END
};
static const cyaml_schema_field_t control_f[] = {
    CYAML_FIELD_STRING("law", REQ, y_control, law, 1),
    CYAML_FIELD_STRING("estimator", REQ, y_control, estimator, 1),
    CYAML_FIELD_FLOAT("estimator_nu", STRICT, y_control, estimator_nu),
    CYAML_FIELD_END
};
static const cyaml_schema_value_t double_entry = { CYAML_VALUE_FLOAT(STRICT, double) };
static const cyaml_schema_field_t waypoint_f[] = {
    CYAML_FIELD_FLOAT("t_s", STRICT, y_waypoint, t_s),
    CYAML_FIELD_SEQUENCE_COUNT("q_rad", REQ, y_waypoint, q_rad, n_q, &double_entry, 1, ARMCTL_MAX_JOINTS),
    CYAML_FIELD_END
};
static const cyaml_schema_value_t waypoint_entry = { CYAML_VALUE_MAPPING(REQ, y_waypoint, waypoint_f) };
static const cyaml_schema_field_t trajectory_f[] = {
    CYAML_FIELD_FLOAT("start_delay_s", STRICT, y_trajectory, start_delay_s),
    CYAML_FIELD_SEQUENCE_COUNT("waypoints", REQ, y_trajectory, waypoints, n_waypoints, &waypoint_entry, 1, ARMCTL_MAX_WAYPOINTS),
    CYAML_FIELD_END
};
static const cyaml_schema_field_t drive_f[] = {
    CYAML_FIELD_STRING("protocol", REQ, y_drive, protocol, 1),
    CYAML_FIELD_UINT("can_id", REQ, y_drive, can_id),
    CYAML_FIELD_UINT("reply_id", REQ, y_drive, reply_id),
    CYAML_FIELD_FLOAT("p_max_rad", STRICT, y_drive, p_max_rad),
    CYAML_FIELD_FLOAT("v_max_rad_s", STRICT, y_drive, v_max_rad_s),
    CYAML_FIELD_FLOAT("t_max_Nm", STRICT, y_drive, t_max_Nm),
    CYAML_FIELD_FLOAT("kp_max", STRICT, y_drive, kp_max),
    CYAML_FIELD_FLOAT("kd_max", STRICT, y_drive, kd_max),
    CYAML_FIELD_END
};
static const cyaml_strval_t aw_names[] = {
    { "clamping", ANTIWINDUP_CLAMPING }, { "back_calculation", ANTIWINDUP_BACK_CALCULATION },
};
static const cyaml_schema_field_t pid_f[] = {
    CYAML_FIELD_FLOAT("kp", STRICT, y_pid, kp),
    CYAML_FIELD_FLOAT("ki", STRICT, y_pid, ki),
    CYAML_FIELD_FLOAT("kd", STRICT, y_pid, kd),
    CYAML_FIELD_FLOAT("i_limit_Nm", STRICT, y_pid, i_limit_Nm),
    CYAML_FIELD_ENUM("antiwindup", STRICT, y_pid, antiwindup, aw_names, 2),
    CYAML_FIELD_FLOAT("kaw_1_s", STRICT, y_pid, kaw_1_s),
    CYAML_FIELD_END
};
static const cyaml_schema_field_t motor_f[] = {
    CYAML_FIELD_FLOAT("gear_ratio", STRICT, y_motor, gear_ratio),
    CYAML_FIELD_FLOAT("rotor_inertia_kg_m2", STRICT, y_motor, rotor_inertia_kg_m2),
    CYAML_FIELD_END
};
static const cyaml_schema_field_t joint_f[] = {
    CYAML_FIELD_STRING("name", REQ, y_joint, name, 1),
    CYAML_FIELD_FLOAT("q_min_rad", STRICT, y_joint, q_min_rad),
    CYAML_FIELD_FLOAT("q_max_rad", STRICT, y_joint, q_max_rad),
    CYAML_FIELD_FLOAT("tau_max_Nm", STRICT, y_joint, tau_max_Nm),
    CYAML_FIELD_MAPPING("drive", REQ, y_joint, drive, drive_f),
    CYAML_FIELD_MAPPING("pid", REQ, y_joint, pid, pid_f),
    /* the one optional block: direct drive (gear 1, no rotor inertia) when absent */
    CYAML_FIELD_MAPPING("motor", CYAML_FLAG_OPTIONAL, y_joint, motor, motor_f),
    CYAML_FIELD_END
};
static const cyaml_schema_value_t joint_entry = { CYAML_VALUE_MAPPING(REQ, y_joint, joint_f) };
static const cyaml_schema_field_t top_f[] = {
    CYAML_FIELD_MAPPING("robot", REQ, y_config, robot, robot_f),
    CYAML_FIELD_MAPPING("bus", REQ, y_config, bus, bus_f),
    CYAML_FIELD_MAPPING("loop", REQ, y_config, loop, loop_f),
    CYAML_FIELD_MAPPING("telemetry", REQ, y_config, telemetry, telemetry_f),
    CYAML_FIELD_MAPPING("control", REQ, y_config, control, control_f),
    CYAML_FIELD_MAPPING("trajectory", REQ, y_config, trajectory, trajectory_f),
    CYAML_FIELD_SEQUENCE_COUNT("joints", REQ, y_config, joints, n_joints, &joint_entry, 1, ARMCTL_MAX_JOINTS),
    CYAML_FIELD_END
};
static const cyaml_schema_value_t top_schema = { CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, y_config, top_f) };

/* ---- libcyaml's log, captured into one error line ---- */
#define CY_MAX_BT 12
typedef struct {
    char msg[256];                /* first "Load: ..." message */
    struct { char part[64]; unsigned line; bool seq; } bt[CY_MAX_BT];  /* innermost first */
    int n_bt;
    bool have_msg, in_backtrace;
} cy_log;

static void cy_log_fn(cyaml_log_t level, void *ctx, const char *fmt, va_list args)
{
    cy_log *L = ctx;
    if (level < CYAML_LOG_ERROR) return;
    char text[256];
    vsnprintf(text, sizeof text, fmt, args);
    text[strcspn(text, "\n")] = '\0';
    if (strncmp(text, "Load: Backtrace:", 16) == 0) { L->in_backtrace = true; return; }
    if (!L->have_msg && strncmp(text, "Load: ", 6) == 0) {
        snprintf(L->msg, sizeof L->msg, "%.249s", text + 6);
        L->have_msg = true;
        return;
    }
    if (!L->in_backtrace || L->n_bt >= CY_MAX_BT) return;
    /* "  in mapping field 'b' (line: 4, column: 6)", "  in sequence entry '2' (line: ...)" */
    unsigned line = 0, col = 0;
    const char *lp = strstr(text, "(line: ");
    if (lp) sscanf(lp, "(line: %u, column: %u)", &line, &col);
    const char *q1 = strchr(text, '\'');
    const char *q2 = q1 ? strchr(q1 + 1, '\'') : NULL;
    if (!(q1 && q2)) return;                     /* "in mapping (line ...)": no name */
    const bool seq = strstr(text, "sequence entry") != NULL;
    char name[48];
    snprintf(name, sizeof name, "%.*s", (int)(q2 - q1 - 1), q1 + 1);
    if (seq) snprintf(L->bt[L->n_bt].part, sizeof L->bt[0].part, "[%d]", atoi(name) - 1);  /* cyaml counts from 1 */
    else snprintf(L->bt[L->n_bt].part, sizeof L->bt[0].part, "%s", name);
    L->bt[L->n_bt].line = line;
    L->bt[L->n_bt].seq = seq;
    L->n_bt++;
}

static unsigned yaml_line_of(const char *file, const char *want);
static unsigned yaml_problem_line(const char *file);

/* "file:line: field.path: message" from the captured log */
static void cy_format(const cy_log *L, const char *path, const char *fallback, char *err, size_t errlen)
{
    const char *msg = L->have_msg ? L->msg : fallback;
    int first = 0;
    char missing[64] = "";
    const char *mk = "Missing required mapping field: ";
    if (strncmp(msg, mk, strlen(mk)) == 0) {
        /* the innermost entry is the last key read, not the missing one: name the mapping */
        snprintf(missing, sizeof missing, "%s", msg + strlen(mk));
        if (L->n_bt > 0 && !L->bt[0].seq) first = 1;
        msg = "missing required field";
    }
    char field[256] = "";
    for (int i = L->n_bt - 1; i >= first; i--) {
        if (!L->bt[i].seq && field[0]) strncat(field, ".", sizeof field - strlen(field) - 1);
        strncat(field, L->bt[i].part, sizeof field - strlen(field) - 1);
    }
    if (missing[0]) {
        if (field[0]) strncat(field, ".", sizeof field - strlen(field) - 1);
        strncat(field, missing, sizeof field - strlen(field) - 1);
    }
    unsigned line = L->n_bt > first ? L->bt[first].line : (L->n_bt ? L->bt[0].line : 0);
    if (strncmp(msg, "libyaml: ", 9) == 0) {        /* a parse error: libyaml knows where */
        const unsigned pl = yaml_problem_line(path);
        if (pl) line = pl;
    }
    const char *uk = "Unexpected key: ";
    if (strncmp(msg, uk, strlen(uk)) == 0) {        /* name the key itself, at its own line */
        if (field[0]) strncat(field, ".", sizeof field - strlen(field) - 1);
        strncat(field, msg + strlen(uk), sizeof field - strlen(field) - 1);
        msg = "unknown key";
        const unsigned kl = yaml_line_of(path, field);
        if (kl) line = kl;
    }
    if (line) snprintf(err, errlen, "%s:%u: %s: %s", path, line, field[0] ? field : "(top level)", msg);
    else snprintf(err, errlen, "%s: %s%s%s", path, field, field[0] ? ": " : "", msg);
}

/* ---- line of a field path ("joints[1].pid.kp") from a libyaml event pass ---- */
enum { YL_MAXD = 16 };
typedef struct { bool is_seq; int index; bool expect_key; char key[64]; } yl_level;

static bool yl_path_is(const yl_level *st, int depth, const char *want)
{
    char path[256] = "";
    for (int d = 0; d <= depth; d++) {
        char part[80];
        if (st[d].is_seq) snprintf(part, sizeof part, "[%d]", st[d].index);
        else snprintf(part, sizeof part, "%s%s", path[0] ? "." : "", st[d].key);
        strncat(path, part, sizeof path - strlen(path) - 1);
    }
    return strcmp(path, want) == 0;
}

static unsigned yaml_line_of(const char *file, const char *want)
{
    FILE *fp = fopen(file, "rb");
    if (!fp) return 0;
    yaml_parser_t p;
    if (!yaml_parser_initialize(&p)) { fclose(fp); return 0; }
    yaml_parser_set_input_file(&p, fp);
    yl_level st[YL_MAXD];
    int depth = -1;
    unsigned found = 0;
    bool done = false;
    while (!done && !found) {
        yaml_event_t ev;
        if (!yaml_parser_parse(&p, &ev)) break;
        const unsigned line = (unsigned)ev.start_mark.line + 1;
        yl_level *top = depth >= 0 ? &st[depth] : NULL;
        switch (ev.type) {
        case YAML_STREAM_END_EVENT: done = true; break;
        case YAML_SCALAR_EVENT:
            if (top && !top->is_seq && top->expect_key) {          /* a key */
                snprintf(top->key, sizeof top->key, "%s", (const char *)ev.data.scalar.value);
                top->expect_key = false;
                if (yl_path_is(st, depth, want)) found = line;
            } else if (top && top->is_seq) {                        /* a sequence entry */
                top->index++;
                if (yl_path_is(st, depth, want)) found = line;
            } else if (top) {                                       /* a mapping value */
                top->expect_key = true;
            }
            break;
        case YAML_MAPPING_START_EVENT: case YAML_SEQUENCE_START_EVENT:
            if (top && top->is_seq) {
                top->index++;
                if (yl_path_is(st, depth, want)) found = line;
            }
            if (depth + 1 >= YL_MAXD) { done = true; break; }
            depth++;
            st[depth] = (yl_level){ .is_seq = ev.type == YAML_SEQUENCE_START_EVENT, .index = -1,
                                    .expect_key = true };
            break;
        case YAML_MAPPING_END_EVENT: case YAML_SEQUENCE_END_EVENT:
            if (depth >= 0) depth--;
            if (depth >= 0 && !st[depth].is_seq) st[depth].expect_key = true;
            break;
        default: break;
        }
        yaml_event_delete(&ev);
    }
    yaml_parser_delete(&p);
    fclose(fp);
    return found;
}

/* line of libyaml's own parse error (its problem mark), 0 when the file parses */
static unsigned yaml_problem_line(const char *file)
{
    FILE *fp = fopen(file, "rb");
    if (!fp) return 0;
    yaml_parser_t p;
    if (!yaml_parser_initialize(&p)) { fclose(fp); return 0; }
    yaml_parser_set_input_file(&p, fp);
    unsigned line = 0;
    for (;;) {
        yaml_event_t ev;
        if (!yaml_parser_parse(&p, &ev)) { line = (unsigned)p.problem_mark.line + 1; break; }
        const bool end = ev.type == YAML_STREAM_END_EVENT;
        yaml_event_delete(&ev);
        if (end) break;
    }
    yaml_parser_delete(&p);
    fclose(fp);
    return line;
}

/* ---- validation with positions ---- */
typedef struct { const char *file; char *err; size_t errlen; bool failed; } vctx;

static void verr(vctx *v, const char *field, const char *fmt, ...)
{
    if (v->failed) return;         /* the first problem is the one reported */
    v->failed = true;
    char what[256];
    va_list a;
    va_start(a, fmt);
    vsnprintf(what, sizeof what, fmt, a);
    va_end(a);
    unsigned line = yaml_line_of(v->file, field);
    if (line) snprintf(v->err, v->errlen, "%s:%u: %s: %s", v->file, line, field, what);
    else snprintf(v->err, v->errlen, "%s: %s: %s", v->file, field, what);
}

static void need_range(vctx *v, const char *field, double x, double lo, double hi)
{
    if (!isfinite(x) || x < lo || x > hi) verr(v, field, "%g is out of range [%g, %g]", x, lo, hi);
}
static void need_pos(vctx *v, const char *field, double x)
{
    if (!isfinite(x) || x <= 0.0) verr(v, field, "%g must be a finite number > 0", x);
}

/* out = dir/p (p unchanged when absolute); false when it does not fit */
static bool resolve(char *out, size_t n, const char *dir, const char *p)
{
    const size_t ld = (p[0] == '/' || dir[0] == '\0') ? 0 : strlen(dir), lp = strlen(p);
    if (ld + 1 + lp + 1 > n) return false;
    if (ld) { memcpy(out, dir, ld); out[ld] = '/'; memcpy(out + ld + 1, p, lp + 1); }
    else memcpy(out, p, lp + 1);
    return true;
}

static int convert(const y_config *y, armctl_config *c, vctx *v)
{
    char f[128];
    snprintf(c->robot_name, sizeof c->robot_name, "%s", y->robot.name);
    FILE *u = NULL;
    if (!resolve(c->urdf_path, sizeof c->urdf_path, c->dir, y->robot.urdf))
        verr(v, "robot.urdf", "path longer than %d characters", ARMCTL_PATH_LEN - 1);
    else if ((u = fopen(c->urdf_path, "rb")) == NULL)
        verr(v, "robot.urdf", "cannot open '%s': %s", c->urdf_path, strerror(errno));
    if (u) fclose(u);
    need_range(v, "robot.gravity_m_s2", y->robot.gravity_m_s2, 0.0, 100.0);
    c->gravity_m_s2 = y->robot.gravity_m_s2;

    if (strncmp(y->bus.url, "socketcan:", 10) != 0 && strncmp(y->bus.url, "udp", 3) != 0)
        verr(v, "bus.url", "'%s' is neither socketcan:<if> nor udp:<group>:<port>", y->bus.url);
    snprintf(c->bus_url, sizeof c->bus_url, "%s", y->bus.url);
    need_range(v, "loop.rate_hz", y->loop.rate_hz, 10, 10000);
    c->rate_hz = y->loop.rate_hz;
    const double period_us = 1e6 / (double)(y->loop.rate_hz ? y->loop.rate_hz : 1);
    need_range(v, "bus.feedback_timeout_us", y->bus.feedback_timeout_us, 10, period_us);
    c->feedback_timeout_us = y->bus.feedback_timeout_us;
    need_range(v, "bus.free_feedback_timeout_ms", y->bus.free_feedback_timeout_ms, 1, 60000);
    c->free_feedback_timeout_ms = y->bus.free_feedback_timeout_ms;
    need_range(v, "bus.max_missed_ticks", y->bus.max_missed_ticks, 1, 1000);
    c->max_missed_ticks = y->bus.max_missed_ticks;
    c->clock = (clock_mode)y->loop.clock;
    need_range(v, "loop.rt_priority", y->loop.rt_priority, 0, 99);
    c->rt_priority = y->loop.rt_priority;
    need_range(v, "loop.cpu", y->loop.cpu, -1, 1023);
    c->cpu = y->loop.cpu;

    if (strncmp(y->telemetry.lcm_url, "udpm://", 7) != 0 && strncmp(y->telemetry.lcm_url, "memq://", 7) != 0 &&
        strncmp(y->telemetry.lcm_url, "file://", 7) != 0)
        verr(v, "telemetry.lcm_url", "'%s' is not an LCM URL (udpm://, memq://, file://)", y->telemetry.lcm_url);
    if (!lcm_url_is_local(y->telemetry.lcm_url))
        verr(v, "telemetry.lcm_url", "'%s' must set ttl=0 so telemetry stays on this host", y->telemetry.lcm_url);
    snprintf(c->lcm_url, sizeof c->lcm_url, "%s", y->telemetry.lcm_url);
    need_range(v, "telemetry.state_decimation", y->telemetry.state_decimation, 1, 100000);
    c->state_decimation = y->telemetry.state_decimation;
    need_range(v, "telemetry.stats_period_ms", y->telemetry.stats_period_ms, 10, 60000);
    c->stats_period_ms = y->telemetry.stats_period_ms;

    snprintf(c->law, sizeof c->law, "%s", y->control.law);
    snprintf(c->estimator, sizeof c->estimator, "%s", y->control.estimator);
    if (!(y->control.estimator_nu >= 0.0 && y->control.estimator_nu < 1.0))
        verr(v, "control.estimator_nu", "%g must be in [0, 1) (pole of the filtered derivative)", y->control.estimator_nu);
    c->estimator_nu = y->control.estimator_nu;

    c->n_joints = y->n_joints;
    for (size_t j = 0; j < y->n_joints; j++) {
        const y_joint *yj = &y->joints[j];
        joint_cfg *cj = &c->joints[j];
        snprintf(cj->name, sizeof cj->name, "%s", yj->name);
        for (size_t k = 0; k < j; k++) {
            if (strcmp(c->joints[k].name, yj->name) == 0) {
                snprintf(f, sizeof f, "joints[%zu].name", j);
                verr(v, f, "joint '%s' appears twice", yj->name);
            }
        }
        snprintf(f, sizeof f, "joints[%zu].q_max_rad", j);
        if (!(isfinite(yj->q_min_rad) && isfinite(yj->q_max_rad) && yj->q_min_rad < yj->q_max_rad))
            verr(v, f, "q_max_rad %g must be finite and above q_min_rad %g", yj->q_max_rad, yj->q_min_rad);
        cj->q_min_rad = yj->q_min_rad;
        cj->q_max_rad = yj->q_max_rad;

        const y_drive *d = &yj->drive;
        snprintf(f, sizeof f, "joints[%zu].drive.protocol", j);
        if (strcmp(d->protocol, "mit") != 0) verr(v, f, "unknown protocol '%s' (known: mit)", d->protocol);
        snprintf(cj->drive.protocol, sizeof cj->drive.protocol, "%s", d->protocol);
        snprintf(f, sizeof f, "joints[%zu].drive.can_id", j);
        need_range(v, f, d->can_id, 1, 0x7FF);
        snprintf(f, sizeof f, "joints[%zu].drive.reply_id", j);
        need_range(v, f, d->reply_id, 0, 0x7FF);
        cj->drive.can_id = d->can_id;
        cj->drive.reply_id = d->reply_id;
        const struct { const char *n; double x; } rng[] = {
            { "p_max_rad", d->p_max_rad }, { "v_max_rad_s", d->v_max_rad_s }, { "t_max_Nm", d->t_max_Nm },
            { "kp_max", d->kp_max }, { "kd_max", d->kd_max } };
        for (size_t r = 0; r < 5; r++) {
            snprintf(f, sizeof f, "joints[%zu].drive.%s", j, rng[r].n);
            need_pos(v, f, rng[r].x);
        }
        cj->drive.range = (mit_range){ d->p_max_rad, d->v_max_rad_s, d->t_max_Nm, d->kp_max, d->kd_max };
        for (size_t k = 0; k < j; k++) {
            if (c->joints[k].drive.can_id == d->can_id) {
                snprintf(f, sizeof f, "joints[%zu].drive.can_id", j);
                verr(v, f, "CAN ID 0x%03x is already joint '%s'", d->can_id, c->joints[k].name);
            }
            if (c->joints[k].drive.can_id == d->reply_id || c->joints[k].drive.reply_id == d->can_id) {
                snprintf(f, sizeof f, "joints[%zu].drive.reply_id", j);
                verr(v, f, "command and reply IDs overlap with joint '%s'", c->joints[k].name);
            }
        }
        for (size_t k = 0; k < j; k++) {
            if (c->joints[k].drive.reply_id == d->reply_id && (c->joints[k].drive.can_id & 0xFF) == (d->can_id & 0xFF)) {
                snprintf(f, sizeof f, "joints[%zu].drive.can_id", j);
                verr(v, f, "replies of this drive and of joint '%s' look the same (reply ID 0x%03x, drive byte 0x%02x)",
                     c->joints[k].name, d->reply_id, d->can_id & 0xFF);
            }
        }
        if (d->can_id == d->reply_id) {
            snprintf(f, sizeof f, "joints[%zu].drive.reply_id", j);
            verr(v, f, "reply ID equals the command ID 0x%03x", d->can_id);
        }
        snprintf(f, sizeof f, "joints[%zu].q_max_rad", j);
        if (yj->q_max_rad > d->p_max_rad || yj->q_min_rad < -d->p_max_rad)
            verr(v, f, "position limits exceed the drive's encodable range +-%g rad", d->p_max_rad);
        snprintf(f, sizeof f, "joints[%zu].tau_max_Nm", j);
        need_pos(v, f, yj->tau_max_Nm);
        if (yj->tau_max_Nm > d->t_max_Nm) verr(v, f, "%g exceeds the drive's t_max_Nm %g", yj->tau_max_Nm, d->t_max_Nm);
        cj->tau_max_Nm = yj->tau_max_Nm;

        const y_pid *p = &yj->pid;
        const struct { const char *n; double x; } g[] = {
            { "kp", p->kp }, { "ki", p->ki }, { "kd", p->kd }, { "i_limit_Nm", p->i_limit_Nm }, { "kaw_1_s", p->kaw_1_s } };
        for (size_t r = 0; r < 5; r++) {
            snprintf(f, sizeof f, "joints[%zu].pid.%s", j, g[r].n);
            need_range(v, f, g[r].x, 0.0, 1e6);
        }
        snprintf(f, sizeof f, "joints[%zu].pid.i_limit_Nm", j);
        if (p->i_limit_Nm > yj->tau_max_Nm) verr(v, f, "%g exceeds tau_max_Nm %g", p->i_limit_Nm, yj->tau_max_Nm);
        cj->pid = (joint_pid_cfg){ p->kp, p->ki, p->kd, p->i_limit_Nm, (antiwindup_kind)p->antiwindup, p->kaw_1_s };
        const bool has_motor = yj->motor.gear_ratio != 0.0 || yj->motor.rotor_inertia_kg_m2 != 0.0;
        snprintf(f, sizeof f, "joints[%zu].motor.gear_ratio", j);
        if (has_motor) need_range(v, f, yj->motor.gear_ratio, 1e-3, 1e4);
        snprintf(f, sizeof f, "joints[%zu].motor.rotor_inertia_kg_m2", j);
        need_range(v, f, yj->motor.rotor_inertia_kg_m2, 0.0, 100.0);
        cj->gear_ratio = has_motor ? yj->motor.gear_ratio : 1.0;
        cj->rotor_inertia_kg_m2 = yj->motor.rotor_inertia_kg_m2;
        snprintf(f, sizeof f, "joints[%zu].pid.kaw_1_s", j);
        if (cj->pid.antiwindup == ANTIWINDUP_BACK_CALCULATION && p->ki > 0.0 && p->kaw_1_s <= 0.0)
            verr(v, f, "back_calculation needs kaw_1_s > 0");
    }

    /* > 0: the first segment always starts from the measured pose, never a step to waypoint 0 */
    need_range(v, "trajectory.start_delay_s", y->trajectory.start_delay_s, 0.01, 3600.0);
    c->traj_start_delay_s = y->trajectory.start_delay_s;
    c->n_waypoints = y->trajectory.n_waypoints;
    for (size_t w = 0; w < y->trajectory.n_waypoints; w++) {
        const y_waypoint *yw = &y->trajectory.waypoints[w];
        snprintf(f, sizeof f, "trajectory.waypoints[%zu].q_rad", w);
        if (yw->n_q != y->n_joints) verr(v, f, "%u values for %u joints", yw->n_q, y->n_joints);
        snprintf(f, sizeof f, "trajectory.waypoints[%zu].t_s", w);
        if (!isfinite(yw->t_s) || yw->t_s < 0.0) verr(v, f, "%g must be >= 0", yw->t_s);
        if (w == 0 && yw->t_s != 0.0) verr(v, f, "the first waypoint is the start: t_s must be 0");
        if (w > 0 && !(yw->t_s > y->trajectory.waypoints[w - 1].t_s))
            verr(v, f, "%g must be later than the previous waypoint (%g)", yw->t_s, y->trajectory.waypoints[w - 1].t_s);
        c->waypoints[w].t_s = yw->t_s;
        /* a rest-to-rest quintic peaks at 1.875 |dq| / T; via-point velocities add to it, so
         * ask for half the drive's range */
        for (size_t j = 0; w > 0 && j < yw->n_q && j < y->n_joints; j++) {
            const double T = yw->t_s - y->trajectory.waypoints[w - 1].t_s;
            const double vpk = T > 0 ? 1.875 * fabs(yw->q_rad[j] - y->trajectory.waypoints[w - 1].q_rad[j]) / T : 0.0;
            if (vpk > 0.5 * y->joints[j].drive.v_max_rad_s) {
                snprintf(f, sizeof f, "trajectory.waypoints[%zu].t_s", w);
                verr(v, f, "joint '%s' would peak at %.3g rad/s, above half its drive's v_max_rad_s %g",
                     y->joints[j].name, vpk, y->joints[j].drive.v_max_rad_s);
            }
        }
        for (size_t j = 0; j < yw->n_q && j < y->n_joints; j++) {
            snprintf(f, sizeof f, "trajectory.waypoints[%zu].q_rad[%zu]", w, j);
            need_range(v, f, yw->q_rad[j], y->joints[j].q_min_rad, y->joints[j].q_max_rad);
            c->waypoints[w].q_rad[j] = yw->q_rad[j];
        }
    }
    return v->failed ? -1 : 0;
}

int config_load(const char *path, armctl_config *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    if (path == NULL || path[0] == '\0') { snprintf(err, errlen, "config: no file given (--config FILE)"); return -1; }
    if (strlen(path) >= sizeof out->path) { snprintf(err, errlen, "config: path too long"); return -1; }
    FILE *fp = fopen(path, "rb");
    if (!fp) { snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno)); return -1; }
    fclose(fp);
    snprintf(out->path, sizeof out->path, "%s", path);
    snprintf(out->dir, sizeof out->dir, "%s", path);
    char *slash = strrchr(out->dir, '/');
    if (slash) *slash = '\0'; else snprintf(out->dir, sizeof out->dir, ".");

    cy_log L;
    memset(&L, 0, sizeof L);
    const cyaml_config_t cy = { .log_fn = cy_log_fn, .log_ctx = &L, .mem_fn = cyaml_mem,
                                .log_level = CYAML_LOG_ERROR, .flags = CYAML_CFG_NO_ALIAS };
    y_config *y = NULL;
    cyaml_err_t e = cyaml_load_file(path, &cy, &top_schema, (cyaml_data_t **)&y, NULL);
    if (e != CYAML_OK) {
        cy_format(&L, path, cyaml_strerror(e), err, errlen);
        return -1;
    }
    vctx v = { path, err, errlen, false };
    int rc = convert(y, out, &v);
    cyaml_free(&cy, &top_schema, y, 0);
    return rc;
}

unsigned config_line_of(const char *path, const char *field) { return yaml_line_of(path, field); }

bool lcm_url_is_local(const char *url)
{
    if (strncmp(url, "memq://", 7) == 0 || strncmp(url, "file://", 7) == 0) return true;
    if (strncmp(url, "udpm://", 7) != 0) return false;
    const char *q = strchr(url, '?');
    for (const char *p = q; p != NULL; p = strchr(p + 1, '&')) {
        if (strncmp(p + 1, "ttl=", 4) == 0) {
            const char *v = p + 5;
            return v[0] == '0' && (v[1] == '\0' || v[1] == '&');
        }
    }
    return false;
}

int config_joint_by_reply(const armctl_config *c, uint32_t reply_id, uint8_t drive_id)
{
    for (size_t j = 0; j < c->n_joints; j++) {
        if (c->joints[j].drive.reply_id == reply_id && (c->joints[j].drive.can_id & 0xFF) == drive_id)
            return (int)j;
    }
    return -1;
}

int config_joint_by_can_id(const armctl_config *c, uint32_t can_id)
{
    for (size_t j = 0; j < c->n_joints; j++) {
        if (c->joints[j].drive.can_id == can_id) return (int)j;
    }
    return -1;
}
