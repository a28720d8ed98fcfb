/* Joint-space trajectories: quintic polynomial segments through waypoints, then hold.
 * Each segment matches position, velocity and acceleration at both ends (textbook ch. 4,
 * "path generation"); velocities at interior waypoints follow the usual heuristic (mean of the
 * adjacent slopes when they agree in sign, else 0), accelerations there are 0. Planning and
 * evaluation are pure arithmetic on caller-owned storage: safe on the RT thread. */
#ifndef ARMCTL_TRAJ_H
#define ARMCTL_TRAJ_H

#include <stddef.h>

#include "armctl_limits.h"

#define TRAJ_MAX_SEGMENTS (ARMCTL_MAX_WAYPOINTS + 1)

typedef struct {
    double t0_s, T_s;                       /* start time, duration */
    double c[ARMCTL_MAX_JOINTS][6];         /* q(t0 + tau) = sum c_i tau^i */
} traj_segment;

typedef struct {
    size_t n_joints;
    size_t n_seg;
    traj_segment seg[TRAJ_MAX_SEGMENTS];
    double q_end_rad[ARMCTL_MAX_JOINTS];    /* held after the last segment */
    double t_end_s;
} traj;

typedef struct {
    double q_rad[ARMCTL_MAX_JOINTS];
    double qd_rad_s[ARMCTL_MAX_JOINTS];
    double qdd_rad_s2[ARMCTL_MAX_JOINTS];
} traj_point;

/* Hold q forever. */
void traj_hold(traj *t, size_t n_joints, const double *q_rad);

/* From q_start at time -lead_s, through times_s[i] / q_rad[i] (times_s[0] = 0, increasing),
 * then hold the last. lead_s may be 0 (then q_start is ignored: the first point starts). */
void traj_plan_waypoints(traj *t, size_t n_joints, const double *q_start, double lead_s,
                         size_t n_points, const double *times_s,
                         const double (*q_rad)[ARMCTL_MAX_JOINTS]);

/* One quintic from state now (q, qd, qdd at t0_s) to rest at goal at t0_s + duration_s. */
void traj_plan_goal(traj *t, size_t n_joints, double t0_s, const traj_point *now,
                    const double *q_goal, double duration_s);

void traj_eval(const traj *t, double t_s, traj_point *out);

/* Peak |velocity| of the quintic from (q0, v0, a0) to rest at q1 in T, sampled at 129 points
 * (within 0.1 % of the true peak for T-scaled quintics). For checking a goal before planning it. */
double traj_quintic_peak_speed(double q0, double v0, double a0, double q1, double T_s);

#endif
