/* Control laws, chosen by name (control.law / --law). A law is a table entry of pure steps on
 * caller-owned state; adding a law (PD+gravity, computed torque, ...) adds an entry here and
 * touches nothing in the loop. */
#ifndef ARMCTL_LAW_H
#define ARMCTL_LAW_H

#include <stddef.h>

#include "config.h"
#include "pid.h"

typedef struct {
    size_t n;
    double dt_s;
    const double *q_rad, *qd_rad_s;                       /* measured / estimated */
    const double *q_des_rad, *qd_des_rad_s, *qdd_des_rad_s2;
} law_in;

typedef struct {
    pid_state pid[ARMCTL_MAX_JOINTS];
} law_state;

typedef struct {
    const char *name;
    const char *what;
    /* config checks beyond the schema; 0 or -1 with err */
    int  (*check)(const armctl_config *c, char *err, size_t errlen);
    /* bumpless (re)start: integrators and memories cleared */
    void (*reset)(const armctl_config *c, law_state *s);
    /* tau_Nm[n]: the law's wish, before saturation */
    void (*step)(const armctl_config *c, const law_state *s, const law_in *in, double *tau_Nm);
    /* after saturation: tau_Nm the wish, tau_applied_Nm what goes out (anti-windup) */
    void (*commit)(const armctl_config *c, law_state *s, const law_in *in, const double *tau_Nm,
                   const double *tau_applied_Nm);
} law_ops;

extern const law_ops law_table[];     /* NULL-terminated by name */
const law_ops *law_find(const char *name);

#endif
