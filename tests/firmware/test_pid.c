/* Tests of firmware/pid.c: anti-windup against a saturated plant (a unit-inertia joint,
 * q'' = u / J, explicit Euler at 1 kHz, a 1 rad step with only 2 N m available), then
 * exact-arithmetic checks of one step (trapezoid (4.5.18), both anti-windup kinds), the
 * i_limit clamp and the reset. Numbers in the exact checks are binary fractions, so the
 * expected values are exact. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "pid.h"

/* ------------------------------------------------------------------------------------------ */
/* Fixture: the saturated step                                                                */

#define J_KG_M2   1.0
#define DT_S      1e-3
#define STEP_RAD  1.0
#define TAU_MAX   2.0
#define T_END_S   20.0

typedef struct {
    double overshoot_rad;        /* max q - step */
    double max_abs_i_sat_Nm;     /* largest |I| while the output was saturated */
    double i_at_unsat_Nm;        /* I when the output first left saturation */
    double settle_s;             /* last time |e| > 2 % of the step */
    double final_err_rad;
    double sat_s;                /* time spent saturated */
} step_result;

static step_result run_step(joint_pid_cfg c)
{
    pid_state s;
    pid_reset(&s);
    double q = 0.0, qd = 0.0;
    step_result r = { -1e9, 0.0, NAN, 0.0, 0.0, 0.0 };
    bool was_sat = false;
    const int n = (int)(T_END_S / DT_S);
    for (int k = 0; k < n; k++) {
        const double t = (double)k * DT_S;
        const double e = STEP_RAD - q, ed = 0.0 - qd;
        const double v = pid_output(&c, &s, e, ed);
        const double u = v > TAU_MAX ? TAU_MAX : (v < -TAU_MAX ? -TAU_MAX : v);
        pid_update(&c, &s, e, v, u, DT_S);
        const bool sat = u != v;
        if (sat) {
            r.sat_s += DT_S;
            if (fabs(s.integ_Nm) > r.max_abs_i_sat_Nm) r.max_abs_i_sat_Nm = fabs(s.integ_Nm);
        }
        if (was_sat && !sat && isnan(r.i_at_unsat_Nm)) r.i_at_unsat_Nm = s.integ_Nm;
        was_sat = sat;
        /* plant: J q'' = u, explicit Euler */
        q += qd * DT_S;
        qd += u / J_KG_M2 * DT_S;
        if (q - STEP_RAD > r.overshoot_rad) r.overshoot_rad = q - STEP_RAD;
        if (fabs(STEP_RAD - q) > 0.02 * STEP_RAD) r.settle_s = t;
    }
    r.final_err_rad = STEP_RAD - q;
    return r;
}

static joint_pid_cfg base_cfg(void)
{
    return (joint_pid_cfg){ .kp_Nm_rad = 100.0, .ki_Nm_rad_s = 200.0, .kd_Nm_s_rad = 20.0, .i_limit_Nm = 1e9 };
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: windup                                                                               */

static void test_antiwindup_against_saturated_plant(void **state)
{
    (void)state;
    /* Fixture: three integrators, the same huge i_limit so only the anti-windup differs */
    joint_pid_cfg none = base_cfg(), clamp = base_cfg(), back = base_cfg();
    none.antiwindup = ANTIWINDUP_BACK_CALCULATION;
    none.kaw_1_s = 0.0;                      /* back-calculation with no tracking = plain PID */
    clamp.antiwindup = ANTIWINDUP_CLAMPING;
    back.antiwindup = ANTIWINDUP_BACK_CALCULATION;
    back.kaw_1_s = 5.0;                      /* ~ 1/sqrt(Ti Td) = 1/sqrt(0.5 * 0.2) = 3.2 1/s */

    /* Test */
    const step_result rn = run_step(none), rc = run_step(clamp), rb = run_step(back);
    printf("variant     overshoot[rad]  max|I|sat[Nm]  I@unsat[Nm]  sat[s]  settle[s]  final e[rad]\n");
    const step_result *all[3] = { &rn, &rc, &rb };
    const char *names[3] = { "none", "clamping", "back_calc" };
    for (int i = 0; i < 3; i++)
        printf("%-10s  %14.4f  %13.3f  %11.3f  %6.3f  %9.3f  %12.2e\n", names[i], all[i]->overshoot_rad,
               all[i]->max_abs_i_sat_Nm, all[i]->i_at_unsat_Nm, all[i]->sat_s, all[i]->settle_s, all[i]->final_err_rad);

    /* Assert: the plain PID winds up and overshoots a lot (the control of this test) */
    if (rn.overshoot_rad < 0.3 * STEP_RAD)
        fail_msg("no anti-windup overshoots only %.3f rad; the fixture does not saturate enough", rn.overshoot_rad);
    /* both anti-windup variants overshoot far less: under half of the wound-up one */
    if (!(rc.overshoot_rad < 0.5 * rn.overshoot_rad))
        fail_msg("clamping overshoot %.4f rad is not < half of %.4f rad without anti-windup", rc.overshoot_rad, rn.overshoot_rad);
    if (!(rb.overshoot_rad < 0.5 * rn.overshoot_rad))
        fail_msg("back-calculation overshoot %.4f rad is not < half of %.4f rad without anti-windup", rb.overshoot_rad, rn.overshoot_rad);
    /* the integral stays bounded while saturated. Clamping integrates only when the error
     * pulls the output back into range, so |I| stays below what the P term can ask for,
     * kp |step| + tau_max; back-calculation settles at the tracking equilibrium
     * I = u - kp e - kd e' + ki e / kaw, at most kp |step| + tau_max + ki |step| / kaw
     * (e' <= 0 while accelerating towards the goal). Without anti-windup it grows without bound. */
    const double bound_c = clamp.kp_Nm_rad * STEP_RAD + TAU_MAX;
    if (rc.max_abs_i_sat_Nm > bound_c)
        fail_msg("clamping: |I| reached %.3f N m while saturated (> %.1f)", rc.max_abs_i_sat_Nm, bound_c);
    const double bound_b = back.kp_Nm_rad * STEP_RAD + TAU_MAX + back.ki_Nm_rad_s * STEP_RAD / back.kaw_1_s;
    if (rb.max_abs_i_sat_Nm > bound_b)
        fail_msg("back-calculation: |I| reached %.3f N m while saturated (> %.1f)", rb.max_abs_i_sat_Nm, bound_b);
    if (!(rn.max_abs_i_sat_Nm > 10.0 * bound_b))
        fail_msg("no anti-windup: |I| only %.3f N m while saturated; the control case does not wind up", rn.max_abs_i_sat_Nm);
    /* the wound-up integrator leaves saturation with a large positive I; the others do not */
    if (!(rn.i_at_unsat_Nm > 10.0 * TAU_MAX))
        fail_msg("no anti-windup: I %.3f N m on leaving saturation, expected wound up (> %g)", rn.i_at_unsat_Nm, 10.0 * TAU_MAX);
    if (!(fabs(rc.i_at_unsat_Nm) <= TAU_MAX) || !(rb.i_at_unsat_Nm < rn.i_at_unsat_Nm * 0.5))
        fail_msg("I on leaving saturation: clamping %.3f, back-calculation %.3f, none %.3f", rc.i_at_unsat_Nm,
                 rb.i_at_unsat_Nm, rn.i_at_unsat_Nm);
    /* the anti-windup variants still reach the goal (integral action intact); the wound-up
     * one, with this little torque, ends in a growing limit cycle and never does */
    for (int i = 1; i < 3; i++) {
        if (fabs(all[i]->final_err_rad) > 1e-3)
            fail_msg("%s: final error %.3g rad after %g s", names[i], all[i]->final_err_rad, T_END_S);
    }
    /* the anti-windup variants settle sooner */
    if (!(rc.settle_s < rn.settle_s && rb.settle_s < rn.settle_s))
        fail_msg("settling (2 %%): none %.3f s, clamping %.3f s, back-calculation %.3f s", rn.settle_s, rc.settle_s, rb.settle_s);
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: exact arithmetic of one step                                                        */

static void test_output_exact(void **state)
{
    (void)state;
    const joint_pid_cfg c = { .kp_Nm_rad = 4.0, .ki_Nm_rad_s = 8.0, .kd_Nm_s_rad = 0.25, .i_limit_Nm = 10.0 };
    pid_state s = { .integ_Nm = 0.5, .prev_err_rad = 0.0, .have_prev = true };
    /* v = kp e + I + kd e' = 4 * 0.25 + 0.5 + 0.25 * (-2) = 1.0 */
    const double v = pid_output(&c, &s, 0.25, -2.0);
    if (v != 1.0) fail_msg("pid_output = %.17g, expected 1.0", v);
    /* the output does not touch the state */
    if (s.integ_Nm != 0.5) fail_msg("pid_output changed the integral to %g", s.integ_Nm);
}

static void test_update_trapezoid(void **state)
{
    (void)state;
    const antiwindup_kind kinds[2] = { ANTIWINDUP_CLAMPING, ANTIWINDUP_BACK_CALCULATION };
    for (int k = 0; k < 2; k++) {
        const joint_pid_cfg c = { .kp_Nm_rad = 4.0, .ki_Nm_rad_s = 8.0, .kd_Nm_s_rad = 0.25, .i_limit_Nm = 10.0,
                                  .antiwindup = kinds[k], .kaw_1_s = 2.0 };
        pid_state s;
        pid_reset(&s);
        const double T = 0.125;
        /* first step after reset: no previous error, so e_{k-1} = e_k: dI = ki T e = 8 * 0.125 * 0.5 = 0.5 */
        pid_update(&c, &s, 0.5, 1.0, 1.0, T);
        if (s.integ_Nm != 0.5) fail_msg("kind %d: I after step 1 = %.17g, expected 0.5", k, s.integ_Nm);
        /* second: dI = ki T (e_k + e_{k-1}) / 2 = 8 * 0.125 * (0.25 + 0.5) / 2 = 0.375 -> 0.875 */
        pid_update(&c, &s, 0.25, 1.0, 1.0, T);
        if (s.integ_Nm != 0.875) fail_msg("kind %d: I after step 2 = %.17g, expected 0.875 (trapezoid)", k, s.integ_Nm);
        /* third, error sign change: 8 * 0.125 * (-0.75 + 0.25) / 2 = -0.25 -> 0.625 */
        pid_update(&c, &s, -0.75, 1.0, 1.0, T);
        if (s.integ_Nm != 0.625) fail_msg("kind %d: I after step 3 = %.17g, expected 0.625", k, s.integ_Nm);
    }
}

static void test_update_saturated(void **state)
{
    (void)state;
    const double T = 0.125;
    /* back-calculation: I += T (ki e) + kaw T (u - v) = 0.5 + 2 * 0.125 * (1 - 3) = 0 */
    joint_pid_cfg c = { .kp_Nm_rad = 4.0, .ki_Nm_rad_s = 8.0, .i_limit_Nm = 10.0,
                        .antiwindup = ANTIWINDUP_BACK_CALCULATION, .kaw_1_s = 2.0 };
    pid_state s;
    pid_reset(&s);
    pid_update(&c, &s, 0.5, 3.0, 1.0, T);
    if (s.integ_Nm != 0.0) fail_msg("back-calculation: I = %.17g, expected 0.5 - 0.5 = 0", s.integ_Nm);
    /* clamping, saturated high and the error pushes further up: no integration */
    c.antiwindup = ANTIWINDUP_CLAMPING;
    pid_reset(&s);
    pid_update(&c, &s, 0.5, 3.0, 1.0, T);
    if (s.integ_Nm != 0.0) fail_msg("clamping: integrated %.17g while saturated in the error's direction", s.integ_Nm);
    /* saturated high but the error pulls back down: integrate (-0.5) */
    pid_reset(&s);
    pid_update(&c, &s, -0.5, 3.0, 1.0, T);
    if (s.integ_Nm != -0.5) fail_msg("clamping: I = %.17g, expected -0.5 (error leads out of saturation)", s.integ_Nm);
    /* saturated low, error negative: no integration; error positive: integrate */
    pid_reset(&s);
    pid_update(&c, &s, -0.5, -3.0, -1.0, T);
    if (s.integ_Nm != 0.0) fail_msg("clamping low: integrated %.17g", s.integ_Nm);
    pid_reset(&s);
    pid_update(&c, &s, 0.5, -3.0, -1.0, T);
    if (s.integ_Nm != 0.5) fail_msg("clamping low: I = %.17g, expected 0.5", s.integ_Nm);
}

static void test_i_limit_clamp(void **state)
{
    (void)state;
    const antiwindup_kind kinds[2] = { ANTIWINDUP_CLAMPING, ANTIWINDUP_BACK_CALCULATION };
    for (int k = 0; k < 2; k++) {
        const joint_pid_cfg c = { .kp_Nm_rad = 1.0, .ki_Nm_rad_s = 100.0, .i_limit_Nm = 0.75, .antiwindup = kinds[k],
                                  .kaw_1_s = 1.0 };
        pid_state s;
        pid_reset(&s);
        for (int i = 0; i < 100; i++) pid_update(&c, &s, 1.0, 0.0, 0.0, 0.01);
        if (s.integ_Nm != 0.75) fail_msg("kind %d: I = %.17g after 100 steps, expected the limit 0.75", k, s.integ_Nm);
        for (int i = 0; i < 100; i++) pid_update(&c, &s, -1.0, 0.0, 0.0, 0.01);
        if (s.integ_Nm != -0.75) fail_msg("kind %d: I = %.17g, expected -0.75", k, s.integ_Nm);
        /* a non-finite error does not poison the integrator */
        pid_update(&c, &s, NAN, 0.0, 0.0, 0.01);
        if (!isfinite(s.integ_Nm) || fabs(s.integ_Nm) > 0.75) fail_msg("kind %d: I = %g after a NaN error", k, s.integ_Nm);
    }
}

static void test_reset_bumpless(void **state)
{
    (void)state;
    const joint_pid_cfg c = { .kp_Nm_rad = 4.0, .ki_Nm_rad_s = 8.0, .kd_Nm_s_rad = 0.5, .i_limit_Nm = 100.0,
                              .antiwindup = ANTIWINDUP_CLAMPING };
    pid_state s;
    pid_reset(&s);
    for (int i = 0; i < 50; i++) pid_update(&c, &s, 10.0, 0.0, 0.0, 0.125);
    if (s.integ_Nm == 0.0) fail_msg("fixture: the integrator did not move");
    pid_reset(&s);
    if (s.integ_Nm != 0.0 || s.have_prev) fail_msg("reset left I %g have_prev %d", s.integ_Nm, s.have_prev);
    /* right after a reset the output is pure PD: 4 * 0.5 + 0.5 * 1 = 2.5 */
    const double v = pid_output(&c, &s, 0.5, 1.0);
    if (v != 2.5) fail_msg("output after reset %.17g, expected 2.5 (no stale integral)", v);
    /* and the first update does not average with the stale error 10: dI = 8 * 0.125 * 0.5 = 0.5 */
    pid_update(&c, &s, 0.5, v, v, 0.125);
    if (s.integ_Nm != 0.5) fail_msg("first update after reset: I = %.17g, expected 0.5 (stale e_{k-1} used?)", s.integ_Nm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_antiwindup_against_saturated_plant),
        cmocka_unit_test(test_output_exact),
        cmocka_unit_test(test_update_trapezoid),
        cmocka_unit_test(test_update_saturated),
        cmocka_unit_test(test_i_limit_clamp),
        cmocka_unit_test(test_reset_bumpless),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
