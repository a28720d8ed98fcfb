#include "traj.h"

#include <math.h>
#include <string.h>

/* Quintic with boundary conditions (q0, v0, a0) at 0 and (q1, v1, a1) at T. */
static void quintic(double q0, double v0, double a0, double q1, double v1, double a1, double T,
                    double c[6])
{
    const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
    const double h = q1 - q0;
    c[0] = q0;
    c[1] = v0;
    c[2] = 0.5 * a0;
    c[3] = (20.0 * h - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T3);
    c[4] = (-30.0 * h + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T4);
    c[5] = (12.0 * h - 6.0 * (v1 + v0) * T + (a1 - a0) * T2) / (2.0 * T5);
}

void traj_hold(traj *t, size_t n_joints, const double *q_rad)
{
    t->n_joints = n_joints;
    t->n_seg = 0;
    t->t_end_s = 0.0;
    for (size_t j = 0; j < n_joints; j++) t->q_end_rad[j] = q_rad[j];
}

void traj_plan_waypoints(traj *t, size_t n_joints, const double *q_start, double lead_s,
                         size_t n_points, const double *times_s,
                         const double (*q_rad)[ARMCTL_MAX_JOINTS])
{
    /* the knot list: optional lead-in from q_start, then the waypoints */
    double kt[TRAJ_MAX_SEGMENTS + 1];
    const double *kq[TRAJ_MAX_SEGMENTS + 1];
    size_t nk = 0;
    if (lead_s > 0.0) { kt[nk] = -lead_s; kq[nk] = q_start; nk++; }
    for (size_t i = 0; i < n_points && nk < TRAJ_MAX_SEGMENTS + 1; i++) { kt[nk] = times_s[i]; kq[nk] = q_rad[i]; nk++; }

    t->n_joints = n_joints;
    t->n_seg = nk > 0 ? nk - 1 : 0;
    for (size_t j = 0; j < n_joints; j++) t->q_end_rad[j] = nk ? kq[nk - 1][j] : q_start[j];
    t->t_end_s = nk ? kt[nk - 1] : 0.0;
    for (size_t s = 0; s + 1 < nk; s++) {
        traj_segment *sg = &t->seg[s];
        sg->t0_s = kt[s];
        sg->T_s = kt[s + 1] - kt[s];
        for (size_t j = 0; j < n_joints; j++) {
            double v[2];
            for (int e = 0; e < 2; e++) {       /* via-point velocity at knot s + e */
                const size_t k = s + (size_t)e;
                if (k == 0 || k + 1 >= nk) { v[e] = 0.0; continue; }
                const double m0 = (kq[k][j] - kq[k - 1][j]) / (kt[k] - kt[k - 1]);
                const double m1 = (kq[k + 1][j] - kq[k][j]) / (kt[k + 1] - kt[k]);
                v[e] = (m0 * m1 > 0.0) ? 0.5 * (m0 + m1) : 0.0;
            }
            quintic(kq[s][j], v[0], 0.0, kq[s + 1][j], v[1], 0.0, sg->T_s, sg->c[j]);
        }
    }
}

void traj_plan_goal(traj *t, size_t n_joints, double t0_s, const traj_point *now,
                    const double *q_goal, double duration_s)
{
    t->n_joints = n_joints;
    t->n_seg = 1;
    t->seg[0].t0_s = t0_s;
    t->seg[0].T_s = duration_s;
    for (size_t j = 0; j < n_joints; j++) {
        quintic(now->q_rad[j], now->qd_rad_s[j], now->qdd_rad_s2[j], q_goal[j], 0.0, 0.0, duration_s, t->seg[0].c[j]);
        t->q_end_rad[j] = q_goal[j];
    }
    t->t_end_s = t0_s + duration_s;
}

double traj_quintic_peak_speed(double q0, double v0, double a0, double q1, double T_s)
{
    double c[6];
    quintic(q0, v0, a0, q1, 0.0, 0.0, T_s, c);
    double peak = 0.0;
    for (int i = 0; i <= 128; i++) {
        const double tau = T_s * (double)i / 128.0;
        const double v = c[1] + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
        if (fabs(v) > peak) peak = fabs(v);
    }
    return peak;
}

void traj_eval(const traj *t, double t_s, traj_point *out)
{
    const traj_segment *sg = NULL;
    for (size_t s = 0; s < t->n_seg; s++) {
        if (t_s < t->seg[s].t0_s + t->seg[s].T_s) { sg = &t->seg[s]; break; }
    }
    if (sg == NULL) {                       /* after the end: hold */
        for (size_t j = 0; j < t->n_joints; j++) {
            out->q_rad[j] = t->q_end_rad[j];
            out->qd_rad_s[j] = 0.0;
            out->qdd_rad_s2[j] = 0.0;
        }
        return;
    }
    double tau = t_s - sg->t0_s;
    if (tau < 0.0) tau = 0.0;               /* before the first segment: its start */
    for (size_t j = 0; j < t->n_joints; j++) {
        const double *c = sg->c[j];
        out->q_rad[j] = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
        out->qd_rad_s[j] = c[1] + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
        out->qdd_rad_s2[j] = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]));
    }
}
