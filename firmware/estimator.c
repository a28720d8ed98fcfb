#include "estimator.h"

#include <math.h>
#include <string.h>

void estimator_reset(est_state *s, double q_rad)
{
    s->prev_q_rad = q_rad;
    s->v_rad_s = 0.0;
    s->primed = true;
}

/* (4.5.7) filtered derivative, v_k = nu v_{k-1} + (q_k - q_{k-1})/T, scaled by (1 - nu): the
 * book's form has a DC gain of 1/(1 - nu) (a constant 1 rad/s reads as 1/(1-nu) rad/s), so the
 * difference term is weighted by (1 - nu) to make the estimate unbiased. nu = 0 is (4.5.6). */
static double est_filtered_derivative(const est_cfg *c, est_state *s, double q_rad,
                                      double v_drive_rad_s, double dt_s)
{
    (void)v_drive_rad_s;
    if (!s->primed) estimator_reset(s, q_rad);
    const double raw = (q_rad - s->prev_q_rad) / dt_s;
    s->v_rad_s = c->nu * s->v_rad_s + (1.0 - c->nu) * raw;
    s->prev_q_rad = q_rad;
    return s->v_rad_s;
}

/* The velocity the drive measures itself (MIT reply field). */
static double est_drive(const est_cfg *c, est_state *s, double q_rad, double v_drive_rad_s, double dt_s)
{
    (void)c; (void)dt_s;
    s->prev_q_rad = q_rad;
    s->v_rad_s = isfinite(v_drive_rad_s) ? v_drive_rad_s : 0.0;
    s->primed = true;
    return s->v_rad_s;
}

const estimator_ops estimator_table[] = {
    { "filtered_derivative", "v = nu v + (1-nu) dq/T from the encoder positions (4.5.7)", est_filtered_derivative },
    { "drive", "the velocity the drive reports in its reply", est_drive },
    { NULL, NULL, NULL },
};

const estimator_ops *estimator_find(const char *name)
{
    for (const estimator_ops *e = estimator_table; e->name; e++) {
        if (strcmp(e->name, name) == 0) return e;
    }
    return NULL;
}
