/* Tests of firmware/traj.c: quintic segments meet their boundary conditions (q, q', q'' at
 * both ends), consecutive segments are continuous in q and q' at interior waypoints (with the
 * via-point velocity heuristic of traj.h), the trajectory holds after its end, the lead-in
 * starts from q_start, a goal planned from a moving state is continuous, and a rest-to-rest
 * quintic peaks at 1.875 dq/T. Segment polynomials are evaluated here from their coefficients
 * at the exact segment ends, independent of traj_eval. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "traj.h"

#define TOL 1e-9

/* ------------------------------------------------------------------------------------------ */
/* Fixture                                                                                    */

static traj g_t;                                   /* ~30 kB: static */

typedef struct { double q, qd, qdd; } pvA;

static pvA poly(const traj_segment *s, size_t j, double tau)
{
    const double *c = s->c[j];
    pvA r = { 0, 0, 0 };
    for (int i = 5; i >= 0; i--) r.q = r.q * tau + c[i];
    for (int i = 5; i >= 1; i--) r.qd = r.qd * tau + (double)i * c[i];
    for (int i = 5; i >= 2; i--) r.qdd = r.qdd * tau + (double)(i * (i - 1)) * c[i];
    return r;
}

static void near(double got, double want, double tol, const char *what, int a, int b)
{
    if (!(fabs(got - want) <= tol)) fail_msg("%s [%d,%d]: %.15g, expected %.15g (tol %.1e)", what, a, b, got, want, tol);
}

/* shipped-like waypoints, two joints */
#define NW 5
static const double WT[NW] = { 0.0, 2.0, 4.0, 6.0, 8.0 };
static const double WQ[NW][ARMCTL_MAX_JOINTS] = {
    { -1.5708, 0.0 }, { -0.6, 1.2 }, { 0.2, -0.8 }, { -0.9, 0.6 }, { -1.5708, 0.0 } };

/* the via-point heuristic of traj.h, for knot k of (t, q) */
static double via_velocity(const double *t, const double (*q)[ARMCTL_MAX_JOINTS], size_t n, size_t k, size_t j)
{
    if (k == 0 || k + 1 >= n) return 0.0;
    const double m0 = (q[k][j] - q[k - 1][j]) / (t[k] - t[k - 1]), m1 = (q[k + 1][j] - q[k][j]) / (t[k + 1] - t[k]);
    return m0 * m1 > 0.0 ? 0.5 * (m0 + m1) : 0.0;
}

/* ------------------------------------------------------------------------------------------ */
/* Tests                                                                                       */

static void test_quintic_boundary_conditions(void **state)
{
    (void)state;
    /* Fixture: from a moving, accelerating state to rest at the goal */
    traj_point now;
    memset(&now, 0, sizeof now);
    const double q0[3] = { 0.3, -1.0, 2.0 }, v0[3] = { 1.5, 0.0, -4.0 }, a0[3] = { -2.0, 7.0, 0.0 }, q1[3] = { 1.3, -1.0, -2.5 };
    for (int j = 0; j < 3; j++) { now.q_rad[j] = q0[j]; now.qd_rad_s[j] = v0[j]; now.qdd_rad_s2[j] = a0[j]; }
    const double t0 = 3.25, T = 1.7;
    traj_plan_goal(&g_t, 3, t0, &now, q1, T);
    /* Assert: both ends, from the polynomial itself */
    assert_int_equal(g_t.n_seg, 1);
    for (int j = 0; j < 3; j++) {
        const pvA s = poly(&g_t.seg[0], (size_t)j, 0.0), e = poly(&g_t.seg[0], (size_t)j, T);
        near(s.q, q0[j], TOL, "q(0)", j, 0);
        near(s.qd, v0[j], TOL, "qd(0)", j, 0);
        near(s.qdd, a0[j], TOL, "qdd(0)", j, 0);
        near(e.q, q1[j], TOL, "q(T)", j, 0);
        near(e.qd, 0.0, TOL, "qd(T)", j, 0);
        near(e.qdd, 0.0, TOL, "qdd(T)", j, 0);
    }
    /* and through traj_eval at the start and just before the end */
    traj_point p;
    traj_eval(&g_t, t0, &p);
    for (int j = 0; j < 3; j++) {
        near(p.q_rad[j], q0[j], TOL, "eval q(t0)", j, 0);
        near(p.qd_rad_s[j], v0[j], TOL, "eval qd(t0)", j, 0);
        near(p.qdd_rad_s2[j], a0[j], TOL, "eval qdd(t0)", j, 0);
    }
    traj_eval(&g_t, t0 + T - 1e-9, &p);
    for (int j = 0; j < 3; j++) near(p.q_rad[j], q1[j], 1e-8, "eval q(T-)", j, 0);

    /* the general quintic with nonzero end velocity and acceleration, via the waypoint planner's
     * interior knots (end acceleration 0, end velocity from the heuristic) */
    traj_plan_waypoints(&g_t, 2, NULL, 0.0, NW, WT, WQ);
    for (size_t s = 0; s < g_t.n_seg; s++) {
        for (size_t j = 0; j < 2; j++) {
            const pvA a = poly(&g_t.seg[s], j, 0.0), b = poly(&g_t.seg[s], j, g_t.seg[s].T_s);
            near(a.q, WQ[s][j], TOL, "segment start q", (int)s, (int)j);
            near(b.q, WQ[s + 1][j], TOL, "segment end q", (int)s, (int)j);
            near(a.qd, via_velocity(WT, WQ, NW, s, j), TOL, "segment start qd", (int)s, (int)j);
            near(b.qd, via_velocity(WT, WQ, NW, s + 1, j), TOL, "segment end qd", (int)s, (int)j);
            near(a.qdd, 0.0, TOL, "segment start qdd", (int)s, (int)j);
            near(b.qdd, 0.0, TOL, "segment end qdd", (int)s, (int)j);
        }
    }
}

static void test_continuity_at_waypoints(void **state)
{
    (void)state;
    traj_plan_waypoints(&g_t, 2, NULL, 0.0, NW, WT, WQ);
    assert_int_equal(g_t.n_seg, NW - 1);
    for (size_t s = 0; s + 1 < g_t.n_seg; s++) {
        if (fabs(g_t.seg[s].t0_s + g_t.seg[s].T_s - g_t.seg[s + 1].t0_s) > 1e-12) fail_msg("segments %zu/%zu leave a gap", s, s + 1);
        for (size_t j = 0; j < 2; j++) {
            const pvA a = poly(&g_t.seg[s], j, g_t.seg[s].T_s), b = poly(&g_t.seg[s + 1], j, 0.0);
            near(a.q, b.q, TOL, "q jump at knot", (int)s + 1, (int)j);
            near(a.qd, b.qd, TOL, "qd jump at knot", (int)s + 1, (int)j);
        }
    }
    /* seen through traj_eval on a fine grid: no step in q bigger than the max speed allows */
    traj_point p, prev;
    traj_eval(&g_t, 0.0, &prev);
    const double h = 1e-4;
    for (double t = h; t <= 8.0; t += h) {
        traj_eval(&g_t, t, &p);
        for (size_t j = 0; j < 2; j++) {
            if (fabs(p.q_rad[j] - prev.q_rad[j]) > 5.0 * h) fail_msg("q jumps by %g at t = %.4f s", p.q_rad[j] - prev.q_rad[j], t);
            if (fabs(p.qd_rad_s[j] - prev.qd_rad_s[j]) > 10.0 * h) fail_msg("qd jumps by %g at t = %.4f s", p.qd_rad_s[j] - prev.qd_rad_s[j], t);
        }
        prev = p;
    }
}

static void test_hold_after_end(void **state)
{
    (void)state;
    traj_plan_waypoints(&g_t, 2, NULL, 0.0, NW, WT, WQ);
    if (g_t.t_end_s != 8.0) fail_msg("t_end %g, expected 8", g_t.t_end_s);
    const double ts[] = { 8.0, 8.001, 9.0, 1e6 };
    for (size_t i = 0; i < 4; i++) {
        traj_point p;
        traj_eval(&g_t, ts[i], &p);
        for (size_t j = 0; j < 2; j++) {
            if (p.q_rad[j] != WQ[NW - 1][j] || p.qd_rad_s[j] != 0.0 || p.qdd_rad_s2[j] != 0.0)
                fail_msg("t = %g: joint %zu at %g, %g, %g; expected a hold at %g", ts[i], j, p.q_rad[j], p.qd_rad_s[j],
                         p.qdd_rad_s2[j], WQ[NW - 1][j]);
        }
    }
    /* traj_hold: forever, from t = 0 */
    const double qh[2] = { 0.25, -0.5 };
    traj_hold(&g_t, 2, qh);
    traj_point p;
    traj_eval(&g_t, -5.0, &p);
    if (p.q_rad[0] != 0.25 || p.q_rad[1] != -0.5 || p.qd_rad_s[0] != 0.0) fail_msg("traj_hold does not hold");
}

static void test_lead_in_from_q_start(void **state)
{
    (void)state;
    const double q_start[2] = { -1.2, 0.4 }, lead = 0.5;
    traj_plan_waypoints(&g_t, 2, q_start, lead, NW, WT, WQ);
    assert_int_equal(g_t.n_seg, NW);
    traj_point p;
    traj_eval(&g_t, -lead, &p);
    for (int j = 0; j < 2; j++) {
        near(p.q_rad[j], q_start[j], TOL, "q(-lead)", j, 0);
        near(p.qd_rad_s[j], 0.0, TOL, "qd(-lead)", j, 0);
    }
    traj_eval(&g_t, -lead - 3.0, &p);                       /* before the start: the start */
    for (int j = 0; j < 2; j++) near(p.q_rad[j], q_start[j], TOL, "q before the lead-in", j, 0);
    /* the lead-in arrives at waypoint 0 at t = 0, with the heuristic velocity there */
    const double kt[NW + 1] = { -lead, 0.0, 2.0, 4.0, 6.0, 8.0 };
    double kq[NW + 1][ARMCTL_MAX_JOINTS];
    memcpy(kq[0], q_start, sizeof q_start);
    for (int w = 0; w < NW; w++) memcpy(kq[w + 1], WQ[w], sizeof WQ[w]);
    for (size_t j = 0; j < 2; j++) {
        const pvA e = poly(&g_t.seg[0], j, lead);
        near(e.q, WQ[0][j], TOL, "lead-in end q", 0, (int)j);
        near(e.qd, via_velocity(kt, (const double (*)[ARMCTL_MAX_JOINTS])kq, NW + 1, 1, j), TOL, "lead-in end qd", 0, (int)j);
    }
    traj_eval(&g_t, 0.0, &p);
    for (int j = 0; j < 2; j++) near(p.q_rad[j], WQ[0][j], TOL, "q(0) = waypoint 0", j, 0);
}

static void test_goal_from_moving_state(void **state)
{
    (void)state;
    traj_plan_waypoints(&g_t, 2, NULL, 0.0, NW, WT, WQ);
    const double t_now = 3.1234;                            /* mid-segment: moving and accelerating */
    traj_point before;
    traj_eval(&g_t, t_now, &before);
    if (fabs(before.qd_rad_s[0]) < 0.05) fail_msg("fixture: joint 0 is not moving at t = %g", t_now);
    const double goal[2] = { 0.5, 0.5 };
    traj_plan_goal(&g_t, 2, t_now, &before, goal, 1.5);
    traj_point after;
    traj_eval(&g_t, t_now, &after);
    for (int j = 0; j < 2; j++) {
        near(after.q_rad[j], before.q_rad[j], TOL, "q continuity at the new goal", j, 0);
        near(after.qd_rad_s[j], before.qd_rad_s[j], TOL, "qd continuity at the new goal", j, 0);
        near(after.qdd_rad_s2[j], before.qdd_rad_s2[j], TOL, "qdd continuity at the new goal", j, 0);
    }
    /* one tick later the motion goes on smoothly */
    traj_point next;
    traj_eval(&g_t, t_now + 1e-3, &next);
    for (int j = 0; j < 2; j++) {
        const double predicted = before.q_rad[j] + before.qd_rad_s[j] * 1e-3;
        near(next.q_rad[j], predicted, 1e-5, "q one ms after the new goal", j, 0);
    }
    traj_eval(&g_t, t_now + 1.5, &after);
    for (int j = 0; j < 2; j++) near(after.q_rad[j], goal[j], TOL, "goal reached", j, 0);
}

static void test_rest_to_rest_peak_velocity(void **state)
{
    (void)state;
    const double dq[3] = { 1.0, -2.5, 0.01 }, T[3] = { 2.0, 0.5, 10.0 };
    for (int i = 0; i < 3; i++) {
        traj_point now;
        memset(&now, 0, sizeof now);
        now.q_rad[0] = 0.4;
        const double goal[1] = { 0.4 + dq[i] };
        traj_plan_goal(&g_t, 1, 0.0, &now, goal, T[i]);
        double peak = 0.0, t_peak = 0.0;
        const int n = 20000;
        for (int k = 0; k <= n; k++) {
            const double t = T[i] * (double)k / (double)n;
            traj_point p;
            traj_eval(&g_t, t, &p);
            if (fabs(p.qd_rad_s[0]) > fabs(peak)) { peak = p.qd_rad_s[0]; t_peak = t; }
        }
        const double want = 1.875 * dq[i] / T[i];
        printf("dq %5.2f rad in %4.1f s: peak %.9f rad/s at %.4f s, 1.875 dq/T = %.9f\n", dq[i], T[i], peak, t_peak, want);
        if (fabs(peak - want) > 1e-9 * fmax(1.0, fabs(want))) fail_msg("peak velocity %.12g rad/s, expected 1.875 dq/T = %.12g", peak, want);
        if (fabs(t_peak - 0.5 * T[i]) > T[i] / n) fail_msg("peak at %g s, expected at T/2 = %g s", t_peak, 0.5 * T[i]);
        traj_point mid;
        traj_eval(&g_t, 0.5 * T[i], &mid);
        near(mid.q_rad[0], 0.4 + 0.5 * dq[i], TOL, "q(T/2) = midpoint", i, 0);
    }
}

/* traj_quintic_peak_speed: rest-to-rest peaks at 1.875 dq / T (at T/2); from a moving start
 * the peak is at least the start speed, and it matches a dense evaluation of the plan */
static void test_quintic_peak_speed(void **state)
{
    (void)state;
    const double rr = traj_quintic_peak_speed(0.2, 0.0, 0.0, 1.4, 2.0);
    const double want = 1.875 * 1.2 / 2.0;
    if (fabs(rr - want) > 1e-3 * want) fail_msg("rest-to-rest peak %.6f, expected 1.875 dq/T = %.6f", rr, want);
    traj tr;
    traj_point now = { .q_rad = { 0.0 }, .qd_rad_s = { 2.0 }, .qdd_rad_s2 = { -1.0 } };
    const double goal[1] = { 0.5 };
    traj_plan_goal(&tr, 1, 0.0, &now, goal, 0.8);
    double dense = 0.0;
    for (int i = 0; i <= 8000; i++) {
        traj_point p;
        traj_eval(&tr, 0.8 * i / 8000.0, &p);
        dense = fmax(dense, fabs(p.qd_rad_s[0]));
    }
    const double est = traj_quintic_peak_speed(0.0, 2.0, -1.0, 0.5, 0.8);
    if (!(est >= 2.0 - 1e-12)) fail_msg("peak %.6f below the start speed 2", est);
    if (fabs(est - dense) > 1e-3 * dense) fail_msg("sampled peak %.6f, dense evaluation %.6f", est, dense);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quintic_peak_speed),
        cmocka_unit_test(test_quintic_boundary_conditions),
        cmocka_unit_test(test_continuity_at_waypoints),
        cmocka_unit_test(test_hold_after_end),
        cmocka_unit_test(test_lead_in_from_q_start),
        cmocka_unit_test(test_goal_from_moving_state),
        cmocka_unit_test(test_rest_to_rest_peak_velocity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
