/* Tests of sim/plant: the Bullet multibody built from a URDF against the textbook.
 *
 * Reference: Lewis, Dawson, Abdallah, Example 3.2-2, two-link planar elbow arm in a vertical
 * plane, point masses m1, m2 at the link ends (lengths a1, a2), q = 0 along the horizontal:
 *   M = [ (m1+m2) a1^2 + m2 a2^2 + 2 m2 a1 a2 c2    m2 a2^2 + m2 a1 a2 c2 ]
 *       [ m2 a2^2 + m2 a1 a2 c2                     m2 a2^2               ]
 *   V = [ -m2 a1 a2 (2 q1' q2' + q2'^2) s2 ;  m2 a1 a2 q1'^2 s2 ]
 *   G = [ (m1+m2) g a1 c1 + m2 g a2 c12 ;  m2 g a2 c12 ]
 * The URDF fixtures below model each point mass as a link with a tiny rotational inertia eps
 * about its own COM (Bullet needs inertia > 0 on the leaf); that adds eps [2 1; 1 1] to M,
 * which the closed form here includes so the comparison is exact, not approximate.
 *
 * Fixtures are URDF text generated here (plant_create_from_xml), so each test states its own
 * masses, damping and frames. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "plant.h"

/* ---------------------------------------------------------------- Fixture */

typedef struct {
    double m1, m2, a1, a2, g, eps;
    double b1, b2, f1, f2;       /* URDF damping / friction */
} arm2;

static const arm2 ARM_BOOK = { 1.0, 1.0, 1.0, 1.0, 9.8, 1e-6, 0, 0, 0, 0 };

typedef enum {
    FRAMES_PLAIN,      /* plane x-z, axes -y, identity joint rotations */
    FRAMES_ROTATED,    /* joint 1 frame rotated (rpy) so the local axis is +z */
    FRAMES_MERGED      /* mass-less link frames, point masses on extra links by fixed joints */
} frames_kind;

static char xml_buf[8192];

static const char *arm2_urdf(const arm2 *a, frames_kind k)
{
    char in1[256], in2[256];
    const char *rpy1 = k == FRAMES_ROTATED ? "1.5707963267948966 0 0" : "0 0 0";
    const char *axis = k == FRAMES_ROTATED ? "0 0 1" : "0 -1 0";
    snprintf(in1, sizeof in1,
             "<inertial><origin xyz=\"%.17g 0 0\"/><mass value=\"%.17g\"/>"
             "<inertia ixx=\"%.17g\" iyy=\"%.17g\" izz=\"%.17g\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>"
             "</inertial>", k == FRAMES_MERGED ? 0.0 : a->a1, a->m1, a->eps, a->eps, a->eps);
    snprintf(in2, sizeof in2,
             "<inertial><origin xyz=\"%.17g 0 0\"/><mass value=\"%.17g\"/>"
             "<inertia ixx=\"%.17g\" iyy=\"%.17g\" izz=\"%.17g\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>"
             "</inertial>", k == FRAMES_MERGED ? 0.0 : a->a2, a->m2, a->eps, a->eps, a->eps);
    if (k == FRAMES_MERGED) {
        snprintf(xml_buf, sizeof xml_buf,
            "<robot name=\"arm2\">"
            "<link name=\"base\"/>"
            "<link name=\"base_plate\"><inertial><mass value=\"5\"/>"
            "<inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>"
            "<joint name=\"plate\" type=\"fixed\"><parent link=\"base\"/><child link=\"base_plate\"/>"
            "<origin xyz=\"0 0 0.5\"/></joint>"
            "<joint name=\"j1\" type=\"continuous\"><parent link=\"base_plate\"/><child link=\"l1\"/>"
            "<origin xyz=\"0 0 -0.5\"/><axis xyz=\"%s\"/>"
            "<dynamics damping=\"%.17g\" friction=\"%.17g\"/></joint>"
            "<link name=\"l1\"/>"
            "<joint name=\"tip1\" type=\"fixed\"><parent link=\"l1\"/><child link=\"p1\"/>"
            "<origin xyz=\"%.17g 0 0\"/></joint>"
            "<link name=\"p1\">%s</link>"
            "<joint name=\"j2\" type=\"continuous\"><parent link=\"p1\"/><child link=\"l2\"/>"
            "<origin xyz=\"0 0 0\"/><axis xyz=\"%s\"/>"
            "<dynamics damping=\"%.17g\" friction=\"%.17g\"/></joint>"
            "<link name=\"l2\"/>"
            "<joint name=\"tip2\" type=\"fixed\"><parent link=\"l2\"/><child link=\"p2\"/>"
            "<origin xyz=\"%.17g 0 0\"/></joint>"
            "<link name=\"p2\">%s</link>"
            "</robot>", axis, a->b1, a->f1, a->a1, in1, axis, a->b2, a->f2, a->a2, in2);
    } else {
        snprintf(xml_buf, sizeof xml_buf,
            "<robot name=\"arm2\">"
            "<link name=\"base\"/>"
            "<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"l1\"/>"
            "<origin xyz=\"0 0 0\" rpy=\"%s\"/><axis xyz=\"%s\"/>"
            "<limit lower=\"-10\" upper=\"10\" effort=\"100\" velocity=\"100\"/>"
            "<dynamics damping=\"%.17g\" friction=\"%.17g\"/></joint>"
            "<link name=\"l1\">%s</link>"
            "<joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/>"
            "<origin xyz=\"%.17g 0 0\"/><axis xyz=\"%s\"/>"
            "<limit lower=\"-10\" upper=\"10\" effort=\"100\" velocity=\"100\"/>"
            "<dynamics damping=\"%.17g\" friction=\"%.17g\"/></joint>"
            "<link name=\"l2\">%s</link>"
            "</robot>", rpy1, axis, a->b1, a->f1, in1, a->a1, axis, a->b2, a->f2, in2);
    }
    return xml_buf;
}

static const char *const NAMES_12[] = { "j1", "j2" };
static const char *const NAMES_21[] = { "j2", "j1" };

static plant *arm2_plant_i(const arm2 *a, frames_kind k, double dt_s, bool reversed,
                           plant_integrator integ)
{
    char err[512] = "";
    plant_params p = { a->g, dt_s, 0.0, integ };
    plant *pl = plant_create_from_xml(arm2_urdf(a, k), "arm2.urdf", reversed ? NAMES_21 : NAMES_12,
                                      2, &p, err, sizeof err);
    if (!pl) fail_msg("plant_create_from_xml: %s", err);
    return pl;
}

static plant *arm2_plant(const arm2 *a, frames_kind k, double dt_s, bool reversed)
{
    return arm2_plant_i(a, k, dt_s, reversed, PLANT_INTEGRATOR_RK4);
}

/* Closed form (book order q = [q1, q2]). */
static void arm2_M(const arm2 *a, const double q[2], double M[2][2])
{
    double c2 = cos(q[1]);
    M[0][0] = (a->m1 + a->m2) * a->a1 * a->a1 + a->m2 * a->a2 * a->a2
              + 2.0 * a->m2 * a->a1 * a->a2 * c2 + 2.0 * a->eps;
    M[0][1] = a->m2 * a->a2 * a->a2 + a->m2 * a->a1 * a->a2 * c2 + a->eps;
    M[1][0] = M[0][1];
    M[1][1] = a->m2 * a->a2 * a->a2 + a->eps;
}

static void arm2_V(const arm2 *a, const double q[2], const double qd[2], double V[2])
{
    double s2 = sin(q[1]), k = a->m2 * a->a1 * a->a2;
    V[0] = -k * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) * s2;
    V[1] = k * qd[0] * qd[0] * s2;
}

static void arm2_G(const arm2 *a, const double q[2], double G[2])
{
    double c1 = cos(q[0]), c12 = cos(q[0] + q[1]);
    G[0] = (a->m1 + a->m2) * a->g * a->a1 * c1 + a->m2 * a->g * a->a2 * c12;
    G[1] = a->m2 * a->g * a->a2 * c12;
}

/* q'' = M^-1 (tau - V - G): tau is the total joint torque (actuator + damping). */
static void arm2_qdd(const arm2 *a, const double q[2], const double qd[2], const double tau[2],
                     double qdd[2])
{
    double M[2][2], V[2], G[2];
    arm2_M(a, q, M);
    arm2_V(a, q, qd, V);
    arm2_G(a, q, G);
    double r0 = tau[0] - V[0] - G[0];
    double r1 = tau[1] - V[1] - G[1];
    double det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    qdd[0] = (M[1][1] * r0 - M[0][1] * r1) / det;
    qdd[1] = (-M[1][0] * r0 + M[0][0] * r1) / det;
}

/* Classical RK4 step of the closed form with tau held (zero-order hold), as the plant does. */
static void arm2_rk4(const arm2 *a, const double q[2], const double qd[2], const double tau[2],
                     double h, double q1[2], double qd1[2])
{
    double k1q[2], k1v[2], k2q[2], k2v[2], k3q[2], k3v[2], k4q[2], k4v[2], qs[2], vs[2];
    for (int i = 0; i < 2; i++) k1q[i] = qd[i];
    arm2_qdd(a, q, qd, tau, k1v);
    for (int i = 0; i < 2; i++) { qs[i] = q[i] + 0.5 * h * k1q[i]; vs[i] = qd[i] + 0.5 * h * k1v[i]; }
    for (int i = 0; i < 2; i++) k2q[i] = vs[i];
    arm2_qdd(a, qs, vs, tau, k2v);
    for (int i = 0; i < 2; i++) { qs[i] = q[i] + 0.5 * h * k2q[i]; vs[i] = qd[i] + 0.5 * h * k2v[i]; }
    for (int i = 0; i < 2; i++) k3q[i] = vs[i];
    arm2_qdd(a, qs, vs, tau, k3v);
    for (int i = 0; i < 2; i++) { qs[i] = q[i] + h * k3q[i]; vs[i] = qd[i] + h * k3v[i]; }
    for (int i = 0; i < 2; i++) k4q[i] = vs[i];
    arm2_qdd(a, qs, vs, tau, k4v);
    for (int i = 0; i < 2; i++) {
        q1[i] = q[i] + h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
        qd1[i] = qd[i] + h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
}

/* Total energy measured from the hanging-down minimum (so "relative" has a meaning). */
static double arm2_energy(const arm2 *a, const double q[2], const double qd[2])
{
    double M[2][2];
    arm2_M(a, q, M);
    double K = 0.5 * (M[0][0] * qd[0] * qd[0] + 2.0 * M[0][1] * qd[0] * qd[1]
                      + M[1][1] * qd[1] * qd[1]);
    double P = (a->m1 + a->m2) * a->g * a->a1 * sin(q[0]) + a->m2 * a->g * a->a2 * sin(q[0] + q[1]);
    double P_min = -(a->m1 + a->m2) * a->g * a->a1 - a->m2 * a->g * a->a2;
    return K + P - P_min;
}

/* Plant state in book order, whatever the config order. */
static void set_book(plant *pl, bool reversed, const double q[2], const double qd[2])
{
    double qp[2] = { reversed ? q[1] : q[0], reversed ? q[0] : q[1] };
    double vp[2] = { reversed ? qd[1] : qd[0], reversed ? qd[0] : qd[1] };
    plant_set_state(pl, qp, vp);
}

static void get_book(const plant *pl, bool reversed, double q[2], double qd[2])
{
    double qp[2], vp[2];
    plant_get_state(pl, qp, vp);
    q[0] = reversed ? qp[1] : qp[0];
    q[1] = reversed ? qp[0] : qp[1];
    qd[0] = reversed ? vp[1] : vp[0];
    qd[1] = reversed ? vp[0] : vp[1];
}

static void step_book(plant *pl, bool reversed, const double tau[2])
{
    double tp[2] = { reversed ? tau[1] : tau[0], reversed ? tau[0] : tau[1] };
    plant_step(pl, tp, NULL);
}

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double urand(double lo, double hi)   /* xorshift64*, deterministic */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    uint64_t r = rng_state * 2685821657736338717ull;
    return lo + (hi - lo) * (double)(r >> 11) * (1.0 / 9007199254740992.0);
}

/* ---------------------------------------------------------------- Tests */

/* One step of dt = 1e-4 from random states with random torques.
 * Semi-implicit Euler: (q'(t+dt) - q'(t)) / dt is exactly the acceleration at the start state,
 * so it must equal M^-1 (tau - b q' - V - G) to rounding, and q(t+dt) = q + dt q'(t+dt).
 * RK4: the step must equal an RK4 step of the closed form (same held torque) to rounding, and
 * the finite-difference acceleration must still be within O(dt) of the closed form. */
static void accel_run(plant *pl, frames_kind k, bool reversed, const arm2 *a,
                      plant_integrator integ, double dt)
{
    double worst = 0.0, worst_fd = 0.0;
    for (int trial = 0; trial < 200; trial++) {
        double q[2] = { urand(-3.1, 3.1), urand(-3.1, 3.1) };
        double qd[2] = { urand(-4, 4), urand(-4, 4) };
        double tau[2] = { urand(-30, 30), urand(-15, 15) };
        /* + URDF damping and Coulomb friction (sat(q'/band)), held from the start state */
        double s0 = fmax(-1.0, fmin(1.0, qd[0] / PLANT_FRICTION_BAND_DEFAULT));
        double s1 = fmax(-1.0, fmin(1.0, qd[1] / PLANT_FRICTION_BAND_DEFAULT));
        double tau_j[2] = { tau[0] - a->b1 * qd[0] - a->f1 * s0,
                            tau[1] - a->b2 * qd[1] - a->f2 * s1 };
        double want[2], q1[2], qd1[2], rq[2], rv[2];
        arm2_qdd(a, q, qd, tau_j, want);
        arm2_rk4(a, q, qd, tau_j, dt, rq, rv);
        set_book(pl, reversed, q, qd);
        step_book(pl, reversed, tau);
        get_book(pl, reversed, q1, qd1);
        for (int i = 0; i < 2; i++) {
            double got = (qd1[i] - qd[i]) / dt;
            double efd = fabs(got - want[i]) / (1.0 + fabs(want[i]));
            if (efd > worst_fd) worst_fd = efd;
            if (integ == PLANT_INTEGRATOR_SEMI_IMPLICIT_EULER) {
                if (efd > worst) worst = efd;
                if (efd > 1e-7)
                    fail_msg("euler frames %d reversed %d trial %d: q=(%.4f,%.4f) "
                             "qd=(%.4f,%.4f) tau=(%.3f,%.3f): qdd%d Bullet %.9g, closed form "
                             "%.9g (rel err %.3g)", (int)k, (int)reversed, trial, q[0], q[1],
                             qd[0], qd[1], tau[0], tau[1], i + 1, got, want[i], efd);
                double pe = fabs(q1[i] - (q[i] + dt * qd1[i]));
                if (pe > 1e-12)
                    fail_msg("q%d(t+dt) = %.15g, expected q + dt qd' = %.15g", i + 1, q1[i],
                             q[i] + dt * qd1[i]);
            } else {
                double ev = fabs(qd1[i] - rv[i]) / dt / (1.0 + fabs(want[i]));
                double eq = fabs(q1[i] - rq[i]);
                if (ev > worst) worst = ev;
                if (ev > 1e-7 || eq > 1e-12)
                    fail_msg("rk4 frames %d reversed %d trial %d: q=(%.4f,%.4f) qd=(%.4f,%.4f) "
                             "tau=(%.3f,%.3f): joint %d: Bullet (q, qd) = (%.15g, %.15g), closed-"
                             "form RK4 (%.15g, %.15g)", (int)k, (int)reversed, trial, q[0], q[1],
                             qd[0], qd[1], tau[0], tau[1], i + 1, q1[i], qd1[i], rq[i], rv[i]);
                if (efd > 2e-2)   /* O(dt) by construction: a sanity bound only */
                    fail_msg("rk4 trial %d: finite-difference qdd%d %.9g vs closed form %.9g "
                             "(rel %.3g > 2e-2)", trial, i + 1, got, want[i], efd);
            }
        }
    }
    print_message("  %s frames %d reversed %d: worst relative error vs closed form %.3g "
                  "(finite-difference qdd %.3g) over 200 states\n",
                  integ == PLANT_INTEGRATOR_RK4 ? "rk4  " : "euler", (int)k, (int)reversed,
                  worst, worst_fd);
}

static void accel_case(frames_kind k, bool reversed, const arm2 *a, plant_integrator integ)
{
    const double dt = 1e-4;
    plant *pl = arm2_plant_i(a, k, dt, reversed, integ);
    accel_run(pl, k, reversed, a, integ, dt);
    plant_destroy(pl);
}

static void accel_both(frames_kind k, bool reversed, const arm2 *a)
{
    accel_case(k, reversed, a, PLANT_INTEGRATOR_SEMI_IMPLICIT_EULER);
    accel_case(k, reversed, a, PLANT_INTEGRATOR_RK4);
}

static void test_accel_matches_closed_form(void **st)
{
    (void)st;
    accel_both(FRAMES_PLAIN, false, &ARM_BOOK);
}

static void test_accel_rotated_frames(void **st)
{
    (void)st;
    accel_both(FRAMES_ROTATED, false, &ARM_BOOK);
}

static void test_accel_merged_fixed_links(void **st)
{
    (void)st;
    accel_both(FRAMES_MERGED, false, &ARM_BOOK);
}

static void test_accel_config_order_reversed(void **st)
{
    (void)st;
    accel_both(FRAMES_PLAIN, true, &ARM_BOOK);
}

static void test_accel_other_masses_and_damping(void **st)
{
    (void)st;
    arm2 a = { 2.5, 0.7, 0.8, 0.45, 9.81, 1e-5, 0.9, 0.3, 0.0, 0.0 };
    accel_both(FRAMES_PLAIN, false, &a);
    accel_both(FRAMES_MERGED, true, &a);
}

/* Holding tau = G(q0) (constant, computed once) must keep the arm at q0 for 1 s at 1 kHz. */
static void gravity_hold(plant_integrator integ)
{
    const double dt = 1e-3;
    plant *pl = arm2_plant_i(&ARM_BOOK, FRAMES_PLAIN, dt, false, integ);
    const double q0s[][2] = { { 0.0, 0.0 }, { 0.5, -1.0 }, { -0.7, 2.0 }, { 1.2, 0.3 } };
    for (size_t c = 0; c < sizeof q0s / sizeof q0s[0]; c++) {
        double G[2], zero[2] = { 0, 0 }, q[2], qd[2], worst = 0.0;
        arm2_G(&ARM_BOOK, q0s[c], G);
        set_book(pl, false, q0s[c], zero);
        for (int k = 0; k < 1000; k++) {
            step_book(pl, false, G);
            get_book(pl, false, q, qd);
            for (int i = 0; i < 2; i++) {
                double e = fabs(q[i] - q0s[c][i]);
                if (e > worst) worst = e;
            }
        }
        print_message("  %s q0=(%.2f,%.2f): max |q - q0| over 1 s = %.3g rad\n",
                      integ == PLANT_INTEGRATOR_RK4 ? "rk4  " : "euler", q0s[c][0], q0s[c][1],
                      worst);
        if (!(worst < 1e-6))
            fail_msg("q0=(%.2f,%.2f): arm drifted %.3g rad under tau = G(q0) (limit 1e-6): "
                     "gravity direction or magnitude differs from the book", q0s[c][0],
                     q0s[c][1], worst);
        /* and without the compensation it must fall (the test can fail the other way) */
        set_book(pl, false, q0s[c], zero);
        for (int k = 0; k < 100; k++) step_book(pl, false, zero);
        get_book(pl, false, q, qd);
        if (!(fabs(q[0] - q0s[c][0]) > 1e-3))
            fail_msg("q0=(%.2f,%.2f): arm did not move without torque (gravity off?)",
                     q0s[c][0], q0s[c][1]);
    }
    plant_destroy(pl);
}

static void test_gravity_hold(void **st)
{
    (void)st;
    gravity_hold(PLANT_INTEGRATOR_RK4);
    gravity_hold(PLANT_INTEGRATOR_SEMI_IMPLICIT_EULER);
}

/* Free swing, no damping, zero torque, 2 s at 1 kHz: total energy (closed form, measured from
 * the hanging-down minimum so that "relative" has a meaning) must stay within 1e-3 of E0 with
 * the default RK4 integrator. Bullet's semi-implicit Euler is first order (and, in joint
 * velocities with M(q), not symplectic): it is held only to 5e-2, and its figure is printed so
 * the choice of integrator stays an informed one. */
static double swing_energy_error(const double q0[2], plant_integrator integ, double *vmax)
{
    const double dt = 1e-3;
    plant *pl = arm2_plant_i(&ARM_BOOK, FRAMES_PLAIN, dt, false, integ);
    double zero[2] = { 0, 0 }, q[2], qd[2], worst = 0.0;
    set_book(pl, false, q0, zero);
    double E0 = arm2_energy(&ARM_BOOK, q0, zero);
    *vmax = 0.0;
    for (int k = 0; k < 2000; k++) {
        step_book(pl, false, zero);
        get_book(pl, false, q, qd);
        double e = fabs(arm2_energy(&ARM_BOOK, q, qd) - E0) / E0;
        if (e > worst) worst = e;
        if (fabs(qd[0]) > *vmax) *vmax = fabs(qd[0]);
    }
    plant_destroy(pl);
    return worst;
}

static void test_energy_conservation(void **st)
{
    (void)st;
    const double q0s[][2] = { { 0.0, 0.0 }, { 0.3, -0.5 }, { -1.0, 1.5 }, { 1.4, 0.2 } };
    for (size_t c = 0; c < sizeof q0s / sizeof q0s[0]; c++) {
        double vmax, vmax_e;
        double e_rk4 = swing_energy_error(q0s[c], PLANT_INTEGRATOR_RK4, &vmax);
        double e_eul = swing_energy_error(q0s[c], PLANT_INTEGRATOR_SEMI_IMPLICIT_EULER, &vmax_e);
        print_message("  q0=(%.2f,%.2f): max |E - E0|/E0 over 2 s at 1 kHz: rk4 %.3g, "
                      "semi-implicit Euler %.3g (|q1'| up to %.2f rad/s)\n", q0s[c][0],
                      q0s[c][1], e_rk4, e_eul, vmax);
        if (!(e_rk4 < 1e-3))
            fail_msg("q0=(%.2f,%.2f): rk4 energy drift %.3g relative (limit 1e-3)", q0s[c][0],
                     q0s[c][1], e_rk4);
        if (!(e_eul < 5e-2))
            fail_msg("q0=(%.2f,%.2f): euler energy drift %.3g relative (limit 5e-2)", q0s[c][0],
                     q0s[c][1], e_eul);
        if (!(vmax > 1.0)) fail_msg("arm barely moved (max |q1'| %.3g): not a swing test", vmax);
    }
}

/* One link, no gravity, viscous damping b: q'(t) = q'(0) exp(-b t / I), I = m a^2 + eps. */
static const char *pendulum_urdf(double m, double a, double eps, double b, double f)
{
    snprintf(xml_buf, sizeof xml_buf,
        "<robot name=\"p1\"><link name=\"base\"/>"
        "<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"l\"/>"
        "<axis xyz=\"0 0 1\"/><dynamics damping=\"%.17g\" friction=\"%.17g\"/></joint>"
        "<link name=\"l\"><inertial><origin xyz=\"%.17g 0 0\"/><mass value=\"%.17g\"/>"
        "<inertia ixx=\"%.17g\" iyy=\"%.17g\" izz=\"%.17g\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>"
        "</inertial></link></robot>", b, f, a, m, eps, eps, eps);
    return xml_buf;
}

static const char *const NAME_J[] = { "j" };

static void test_damping_decay(void **st)
{
    (void)st;
    const double m = 2.0, a = 0.5, eps = 1e-6, b = 0.4, dt = 1e-3, v0 = 3.0;
    const double I = m * a * a + eps;
    char err[256];
    plant_params p = { 0.0, dt, 0.0, PLANT_INTEGRATOR_RK4 };
    plant *pl = plant_create_from_xml(pendulum_urdf(m, a, eps, b, 0.0), "p1.urdf", NAME_J, 1,
                                      &p, err, sizeof err);
    if (!pl) fail_msg("%s", err);
    assert_true(fabs(plant_joint_damping(pl, 0) - b) < 1e-15);
    double q0 = 0.0;
    plant_set_state(pl, &q0, &v0);
    double worst = 0.0, v = 0.0, tau_j = 0.0;
    for (int k = 1; k <= 1000; k++) {
        double before;
        plant_get_state(pl, NULL, &before);
        plant_step(pl, NULL, &tau_j);
        if (fabs(tau_j + b * before) > 1e-12)
            fail_msg("step %d: joint torque %.9g, expected -b q' = %.9g", k, tau_j, -b * before);
        plant_get_state(pl, NULL, &v);
        double want = v0 * exp(-b * k * dt / I);
        double e = fabs(v - want) / want;
        if (e > worst) worst = e;
    }
    print_message("  v(1 s) = %.6f rad/s, exp(-b t/I) predicts %.6f; worst rel err %.3g\n", v,
                  v0 * exp(-b / I), worst);
    if (!(worst < 1e-3))
        fail_msg("damping decay off by %.3g relative (limit 1e-3)", worst);
    plant_destroy(pl);
}

/* Coulomb friction: constant deceleration f / I outside the smoothing band, then rest. */
static void test_coulomb_friction(void **st)
{
    (void)st;
    const double m = 1.0, a = 1.0, eps = 1e-6, f = 0.5, dt = 1e-3, v0 = 2.0;
    const double I = m * a * a + eps;
    char err[256];
    plant_params p = { 0.0, dt, 0.0, PLANT_INTEGRATOR_RK4 };
    plant *pl = plant_create_from_xml(pendulum_urdf(m, a, eps, 0.0, f), "p1.urdf", NAME_J, 1,
                                      &p, err, sizeof err);
    if (!pl) fail_msg("%s", err);
    double q0 = 0.0, v = 0.0;
    plant_set_state(pl, &q0, &v0);
    for (int k = 0; k < 2000; k++) plant_step(pl, NULL, NULL);       /* 2 s: v0 - f t / I = 1 */
    plant_get_state(pl, NULL, &v);
    double want = v0 - f * 2.0 / I;
    print_message("  v(2 s) = %.6f rad/s, v0 - f t / I = %.6f\n", v, want);
    if (!(fabs(v - want) < 1e-6))
        fail_msg("friction deceleration: v(2 s) = %.9g, expected %.9g", v, want);
    for (int k = 0; k < 8000; k++) plant_step(pl, NULL, NULL);       /* stops at t = 4 s */
    plant_get_state(pl, NULL, &v);
    print_message("  v(10 s) = %.3g rad/s (band %.3g)\n", v, PLANT_FRICTION_BAND_DEFAULT);
    if (!(fabs(v) < 1e-6))
        fail_msg("friction did not bring the joint to rest: v(10 s) = %.3g", v);
    plant_destroy(pl);
}

/* General inertia: tilted axis, inertial frame rotated (rpy) with off-diagonal terms, COM off
 * the axis and along it. One DOF: I_axis q'' = tau - a.(r x m g) at any q'. */
static void test_general_inertia_single_joint(void **st)
{
    (void)st;
    const double m = 1.7, cx = 0.3, cy = -0.2, cz = 0.45, g = 9.81, dt = 1e-4;
    const double rr = 0.3, rp = -0.4, ry = 0.9;            /* inertial rpy */
    const double Ixx = 0.05, Iyy = 0.08, Izz = 0.03, Ixy = 0.01, Ixz = -0.005, Iyz = 0.007;
    const double ax[3] = { 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0 };
    snprintf(xml_buf, sizeof xml_buf,
        "<robot name=\"gi\"><link name=\"base\"/>"
        "<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"l\"/>"
        "<axis xyz=\"%.17g %.17g %.17g\"/></joint>"
        "<link name=\"l\"><inertial><origin xyz=\"%.17g %.17g %.17g\" rpy=\"%.17g %.17g %.17g\"/>"
        "<mass value=\"%.17g\"/><inertia ixx=\"%.17g\" iyy=\"%.17g\" izz=\"%.17g\" ixy=\"%.17g\" "
        "ixz=\"%.17g\" iyz=\"%.17g\"/></inertial></link></robot>",
        ax[0], ax[1], ax[2], cx, cy, cz, rr, rp, ry, m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz);
    /* inertia in the link frame: R I R^T with R = Rz(y) Ry(p) Rx(r) (URDF rpy) */
    double cr = cos(rr), sr = sin(rr), cp = cos(rp), sp = sin(rp), cyw = cos(ry), syw = sin(ry);
    double R[3][3] = {
        { cyw * cp, cyw * sp * sr - syw * cr, cyw * sp * cr + syw * sr },
        { syw * cp, syw * sp * sr + cyw * cr, syw * sp * cr - cyw * sr },
        { -sp, cp * sr, cp * cr } };
    double Iin[3][3] = { { Ixx, Ixy, Ixz }, { Ixy, Iyy, Iyz }, { Ixz, Iyz, Izz } };
    /* a^T (R I R^T) a = (R^T a)^T I (R^T a) */
    double u[3];
    for (int i = 0; i < 3; i++) u[i] = R[0][i] * ax[0] + R[1][i] * ax[1] + R[2][i] * ax[2];
    double Ia = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) Ia += u[i] * Iin[i][j] * u[j];
    double c[3] = { cx, cy, cz };
    double cdota = c[0] * ax[0] + c[1] * ax[1] + c[2] * ax[2];
    double cperp2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - cdota * cdota;
    double I_axis = Ia + m * cperp2;

    char err[256];
    /* semi-implicit Euler: the finite difference of one step is exactly q'' */
    plant_params p = { g, dt, 0.0, PLANT_INTEGRATOR_SEMI_IMPLICIT_EULER };
    plant *pl = plant_create_from_xml(xml_buf, "gi.urdf", NAME_J, 1, &p, err, sizeof err);
    if (!pl) fail_msg("%s", err);
    for (int trial = 0; trial < 50; trial++) {
        double q = urand(-3, 3), qd = urand(-5, 5), tau = urand(-3, 3), v;
        /* COM in the world at q: Rodrigues rotation of c about ax by q */
        double cq = cos(q), sq = sin(q);
        double axc[3] = { ax[1] * c[2] - ax[2] * c[1], ax[2] * c[0] - ax[0] * c[2],
                          ax[0] * c[1] - ax[1] * c[0] };
        double r[3];
        for (int i = 0; i < 3; i++) r[i] = c[i] * cq + axc[i] * sq + ax[i] * cdota * (1.0 - cq);
        /* torque of gravity F = (0,0,-m g) about the axis: a . (r x F) */
        double rxF[3] = { r[1] * (-m * g), -r[0] * (-m * g), 0.0 };
        double tg = ax[0] * rxF[0] + ax[1] * rxF[1] + ax[2] * rxF[2];
        double want = (tau + tg) / I_axis;
        plant_set_state(pl, &q, &qd);
        plant_step(pl, &tau, NULL);
        plant_get_state(pl, NULL, &v);
        double got = (v - qd) / dt;
        if (!(fabs(got - want) < 1e-7 * (1.0 + fabs(want))))
            fail_msg("trial %d q=%.3f qd=%.3f tau=%.3f: qdd Bullet %.10g, expected %.10g "
                     "(I_axis %.6g)", trial, q, qd, tau, got, want, I_axis);
    }
    plant_destroy(pl);
}

/* Same inputs, same outputs, bit for bit (lockstep runs must be reproducible). */
static void test_deterministic(void **st)
{
    (void)st;
    plant *a = arm2_plant(&ARM_BOOK, FRAMES_PLAIN, 1e-3, false);
    plant *b = arm2_plant(&ARM_BOOK, FRAMES_PLAIN, 1e-3, false);
    double q0[2] = { 0.4, -0.3 }, qa[2], qb[2], va[2], vb[2];
    plant_set_state(a, q0, NULL);
    plant_set_state(b, q0, NULL);
    for (int k = 0; k < 500; k++) {
        double tau[2] = { 5.0 * sin(0.01 * k), -2.0 * cos(0.02 * k) };
        plant_step(a, tau, NULL);
        plant_step(b, tau, NULL);
    }
    plant_get_state(a, qa, va);
    plant_get_state(b, qb, vb);
    assert_memory_equal(qa, qb, sizeof qa);
    assert_memory_equal(va, vb, sizeof va);
    assert_int_equal(plant_steps(a), 500);
    plant_destroy(a);
    plant_destroy(b);
}

static void test_errors_name_the_culprit(void **st)
{
    (void)st;
    char err[512];
    plant_params p = { 9.8, 1e-3, 0.0, PLANT_INTEGRATOR_RK4 };
    const char *bad[] = { "j1", "elbow_typo" };
    plant *pl = plant_create_from_xml(arm2_urdf(&ARM_BOOK, FRAMES_PLAIN), "arm2.urdf", bad, 2, &p,
                                      err, sizeof err);
    assert_null(pl);
    if (!strstr(err, "elbow_typo") || !strstr(err, "arm2.urdf"))
        fail_msg("message does not name the joint and the file: '%s'", err);

    const char *fixed[] = { "j1", "tip1" };
    pl = plant_create_from_xml(arm2_urdf(&ARM_BOOK, FRAMES_MERGED), "m.urdf", fixed, 2, &p, err,
                               sizeof err);
    assert_null(pl);
    if (!strstr(err, "tip1")) fail_msg("fixed joint message: '%s'", err);

    pl = plant_create_from_xml("<robot name=\"x\"><link name=", "broken.urdf", NAMES_12, 2, &p,
                               err, sizeof err);
    assert_null(pl);
    if (!strstr(err, "broken.urdf")) fail_msg("parse message: '%s'", err);

    pl = plant_create("/nonexistent/arm.urdf", NAMES_12, 2, &p, err, sizeof err);
    assert_null(pl);
    if (!strstr(err, "/nonexistent/arm.urdf")) fail_msg("open message: '%s'", err);

    const char *dup[] = { "j1", "j1" };
    pl = plant_create_from_xml(arm2_urdf(&ARM_BOOK, FRAMES_PLAIN), "arm2.urdf", dup, 2, &p, err,
                               sizeof err);
    assert_null(pl);
    if (!strstr(err, "twice")) fail_msg("duplicate message: '%s'", err);
}

/* The shipped robot (robots/two_link_planar) is the book's arm: its URDF must give the same
 * dynamics, with the URDF's own damping and friction, and hold still under tau = G(q0). */
static void test_shipped_two_link_planar(void **st)
{
    (void)st;
#ifdef ARMCTL_SRC_DIR
    const char *path = ARMCTL_SRC_DIR "/robots/two_link_planar/two_link_planar.urdf";
#else
    const char *path = "robots/two_link_planar/two_link_planar.urdf";
#endif
    FILE *f = fopen(path, "r");
    if (!f) {
        print_message("  %s not found: skipped\n", path);
        skip();
    }
    fclose(f);
    static const char *const names[] = { "shoulder", "elbow" };
    char err[512];
    for (int integ = 0; integ < 2; integ++) {
        plant_params p = { 9.8, 1e-4, 0.0, (plant_integrator)integ };
        plant *pl = plant_create(path, names, 2, &p, err, sizeof err);
        if (!pl) fail_msg("%s", err);
        arm2 a = ARM_BOOK;
        a.b1 = plant_joint_damping(pl, 0);
        a.b2 = plant_joint_damping(pl, 1);
        a.f1 = plant_joint_friction(pl, 0);
        a.f2 = plant_joint_friction(pl, 1);
        print_message("  %s: damping (%.3g, %.3g) friction (%.3g, %.3g)\n", path, a.b1, a.b2,
                      a.f1, a.f2);
        accel_run(pl, FRAMES_PLAIN, false, &a, (plant_integrator)integ, 1e-4);
        plant_destroy(pl);
    }
    plant_params p = { 9.8, 1e-3, 0.0, PLANT_INTEGRATOR_RK4 };
    plant *pl = plant_create(path, names, 2, &p, err, sizeof err);
    if (!pl) fail_msg("%s", err);
    double q0[2] = { 0.5, -1.0 }, G[2], q[2], qd[2], worst = 0.0;
    arm2_G(&ARM_BOOK, q0, G);
    plant_set_state(pl, q0, NULL);
    for (int k = 0; k < 1000; k++) {
        plant_step(pl, G, NULL);
        plant_get_state(pl, q, qd);
        worst = fmax(worst, fmax(fabs(q[0] - q0[0]), fabs(q[1] - q0[1])));
    }
    print_message("  shipped arm under tau = G(q0): max |q - q0| over 1 s = %.3g rad\n", worst);
    if (!(worst < 1e-6)) fail_msg("shipped arm drifted %.3g rad under tau = G(q0)", worst);
    plant_destroy(pl);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_accel_matches_closed_form),
        cmocka_unit_test(test_accel_rotated_frames),
        cmocka_unit_test(test_accel_merged_fixed_links),
        cmocka_unit_test(test_accel_config_order_reversed),
        cmocka_unit_test(test_accel_other_masses_and_damping),
        cmocka_unit_test(test_gravity_hold),
        cmocka_unit_test(test_energy_conservation),
        cmocka_unit_test(test_damping_decay),
        cmocka_unit_test(test_coulomb_friction),
        cmocka_unit_test(test_general_inertia_single_joint),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_errors_name_the_culprit),
        cmocka_unit_test(test_shipped_two_link_planar),
    };
    return cmocka_run_group_tests_name("sim_plant", tests, NULL, NULL);
}
