/* Per-joint PID with anti-windup, split in two so saturation can sit between them:
 *   v = pid_output(...)            the law's wish (unsaturated)
 *   u = sat(v)                     done by the loop (controller limit, drive limit)
 *   pid_update(..., v, u, ...)     the integrator learns what was really applied.
 * Integral by the trapezoidal rule, as the BLT-discretised PID (4.5.18). */
#ifndef ARMCTL_PID_H
#define ARMCTL_PID_H

#include "config.h"

typedef struct {
    double integ_Nm;        /* integral term, already in torque units */
    double prev_err_rad;    /* e_{k-1}, for the trapezoid */
    bool   have_prev;
} pid_state;

void   pid_reset(pid_state *s);
/* v_k = kp e + I + kd e_rate [Nm]. */
double pid_output(const joint_pid_cfg *c, const pid_state *s, double err_rad, double err_rate_rad_s);
/* Integrator step with anti-windup. v_Nm is what pid_output asked for (plus any feed-forward
 * the law added), u_Nm what was applied after saturation.
 *  clamping:         integrate only while not saturated, or while the error drives the output
 *                    back out of saturation (conditional integration, Astrom & Wittenmark).
 *  back_calculation: I += T (ki e + kaw (u - v)): the integrator tracks the saturated output
 *                    with time constant 1/kaw (the observer form (4.5.23) with A0 = 1 - alpha z^-1,
 *                    alpha = 1 - kaw T).
 *  Both clamp |I| <= i_limit_Nm. */
void   pid_update(const joint_pid_cfg *c, pid_state *s, double err_rad, double v_Nm, double u_Nm,
                  double dt_s);

#endif
