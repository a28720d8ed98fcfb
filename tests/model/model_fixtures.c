#include "model_fixtures.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

const char *const fx_robots[] = {
    "two_link_planar", "two_link_polar", "three_link_cylindrical", "scara", "stanford", "puma560",
    "lai_two_link_vertical", "seven_dof_arm", NULL,
};

const char *const fx_models[] = {
    "two_link_planar", "two_link_polar", "three_link_cylindrical", "scara", "stanford", "puma560",
    "lai_two_link_vertical", "seven_dof_arm", "tests/model/tree_arm.urdf", NULL,
};

model *fx_build(const char *name, int frictionless)
{
    char path[512], err[512];
    if (strstr(name, ".urdf")) snprintf(path, sizeof path, "%s/%s", ARMCTL_SRC_DIR, name);
    else snprintf(path, sizeof path, "%s/robots/%s/%s.urdf", ARMCTL_SRC_DIR, name, name);
    model_extras ex;
    memset(&ex, 0, sizeof ex);
    model *m = NULL;
    if (frictionless) {
        /* extras in URDF order with zero friction: first build to learn the joint names */
        model *m0 = model_build(path, NULL, err, sizeof err);
        if (!m0) fail_msg("%s refused: %s", name, err);
        ex.n_joints = model_dof(m0);
        for (size_t i = 0; i < ex.n_joints; ++i) {
            snprintf(ex.joint[i].name, sizeof ex.joint[i].name, "%s", model_joint_name(m0, i));
            ex.joint[i].gear_ratio = 1.0;
        }
        model_free(m0);
        m = model_build(path, &ex, err, sizeof err);
    } else {
        m = model_build(path, NULL, err, sizeof err);
    }
    if (!m) fail_msg("%s refused: %s", name, err);
    return m;
}

double fx_uniform(fx_rng *r, double lo, double hi)
{
    r->s = r->s * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * (double)(r->s >> 11) * (1.0 / 9007199254740992.0);
}

void fx_random_state(const model *m, fx_rng *r, double *q, double *qd, double *qdd)
{
    for (size_t i = 0; i < model_dof(m); ++i) {
        const int pr = model_joint_is_prismatic(m, i);
        double lo = model_joint_lower(m, i), hi = model_joint_upper(m, i);
        if (!isfinite(lo) || !isfinite(hi)) { lo = pr ? -1.0 : -M_PI; hi = pr ? 1.0 : M_PI; }
        q[i] = fx_uniform(r, lo, hi);
        if (qd) qd[i] = fx_uniform(r, -2, 2);
        if (qdd) qdd[i] = fx_uniform(r, -2, 2);
    }
}

double fx_max_abs_diff(size_t n, const double *a, const double *b)
{
    double d = 0;
    for (size_t i = 0; i < n; ++i) d = fmax(d, fabs(a[i] - b[i]));
    return d;
}

double fx_max_abs(size_t n, const double *a)
{
    double d = 0;
    for (size_t i = 0; i < n; ++i) d = fmax(d, fabs(a[i]));
    return d;
}
