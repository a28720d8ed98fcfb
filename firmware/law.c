#include "law.h"

#include <stdio.h>
#include <string.h>

/* ---- pid: independent joint PID (textbook 4.4, "classical joint control") ---- */
static int pid_check(const armctl_config *c, char *err, size_t errlen)
{
    for (size_t j = 0; j < c->n_joints; j++) {
        if (c->joints[j].pid.kp_Nm_rad <= 0.0) {
            char field[48];
            snprintf(field, sizeof field, "joints[%zu].pid.kp", j);
            snprintf(err, errlen, "%s:%u: %s: law 'pid' needs kp > 0", c->path, config_line_of(c->path, field), field);
            return -1;
        }
    }
    return 0;
}

static void pid_law_reset(const armctl_config *c, law_state *s)
{
    for (size_t j = 0; j < c->n_joints; j++) pid_reset(&s->pid[j]);
}

static void pid_law_step(const armctl_config *c, const law_state *s, const law_in *in, double *tau)
{
    for (size_t j = 0; j < in->n; j++) {
        const double e = in->q_des_rad[j] - in->q_rad[j];
        const double ed = in->qd_des_rad_s[j] - in->qd_rad_s[j];
        tau[j] = pid_output(&c->joints[j].pid, &s->pid[j], e, ed);
    }
}

static void pid_law_commit(const armctl_config *c, law_state *s, const law_in *in, const double *tau,
                           const double *tau_applied)
{
    for (size_t j = 0; j < in->n; j++) {
        const double e = in->q_des_rad[j] - in->q_rad[j];
        pid_update(&c->joints[j].pid, &s->pid[j], e, tau[j], tau_applied[j], in->dt_s);
    }
}

const law_ops law_table[] = {
    { "pid", "independent joint PID with anti-windup (clamping or back-calculation)",
      pid_check, pid_law_reset, pid_law_step, pid_law_commit },
    { NULL, NULL, NULL, NULL, NULL, NULL },
};

const law_ops *law_find(const char *name)
{
    for (const law_ops *l = law_table; l->name; l++) {
        if (strcmp(l->name, name) == 0) return l;
    }
    return NULL;
}
