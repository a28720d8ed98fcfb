/* Joint velocity estimators, chosen by name in the config (control.estimator).
 * Each is a pure step on caller-owned state; a table maps names to steps. */
#ifndef ARMCTL_ESTIMATOR_H
#define ARMCTL_ESTIMATOR_H

#include <stdbool.h>

typedef struct {
    double nu;              /* filter pole for filtered_derivative, 0 <= nu < 1 */
} est_cfg;

typedef struct {
    double prev_q_rad;
    double v_rad_s;
    bool   primed;
} est_state;

typedef struct {
    const char *name;
    const char *what;       /* one line for --help and the README */
    /* q_rad: this tick's position; v_drive_rad_s: the drive's own velocity (NaN if none) */
    double (*step)(const est_cfg *c, est_state *s, double q_rad, double v_drive_rad_s, double dt_s);
} estimator_ops;

/* NULL when name is unknown. */
const estimator_ops *estimator_find(const char *name);
/* The table, NULL-terminated by name (for listing the choices in messages). */
extern const estimator_ops estimator_table[];
void estimator_reset(est_state *s, double q_rad);

#endif
