#include "pid.h"

#include <math.h>

void pid_reset(pid_state *s)
{
    s->integ_Nm = 0.0;
    s->prev_err_rad = 0.0;
    s->have_prev = false;
}

double pid_output(const joint_pid_cfg *c, const pid_state *s, double err_rad, double err_rate_rad_s)
{
    return c->kp_Nm_rad * err_rad + s->integ_Nm + c->kd_Nm_s_rad * err_rate_rad_s;
}

static double clampd(double x, double lim) { return x > lim ? lim : (x < -lim ? -lim : x); }

void pid_update(const joint_pid_cfg *c, pid_state *s, double err_rad, double v_Nm, double u_Nm,
                double dt_s)
{
    /* (4.5.18): v^I_k = v^I_{k-1} + (T / T_Id)(e_k + e_{k-1}), T_Id = 2 T_I, i.e. ki T (e_k + e_{k-1}) / 2 */
    const double e_prev = s->have_prev ? s->prev_err_rad : err_rad;
    const double di = c->ki_Nm_rad_s * dt_s * 0.5 * (err_rad + e_prev);
    s->prev_err_rad = err_rad;
    s->have_prev = true;
    if (c->antiwindup == ANTIWINDUP_CLAMPING) {
        const bool saturated = u_Nm != v_Nm;
        /* integrate when it would pull the output back towards the admissible range */
        if (!saturated || (di * v_Nm < 0.0)) s->integ_Nm += di;
    } else if (c->ki_Nm_rad_s > 0.0) {      /* no integral action: nothing to wind up */
        s->integ_Nm += di + c->kaw_1_s * dt_s * (u_Nm - v_Nm);
    }
    if (!isfinite(s->integ_Nm)) s->integ_Nm = 0.0;
    s->integ_Nm = clampd(s->integ_Nm, c->i_limit_Nm);
}
