/* Tests of firmware/model: URDF refusals, the textbook's closed forms (ch. 3, app. C) against the
 * general algorithms, the structural properties of section 3.3 on every shipped robot,
 * kinematics, and the positive-definiteness guard. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "closed_forms.h"
#include "model.h"
#include "model_fixtures.h"

#define N ARMCTL_MAX_JOINTS
#define STATES 200

/* ------------------------------------------------------------------------------------------ */
/* Fixture helpers                                                                           */

static const char *URDF_HEAD = "<?xml version=\"1.0\"?><robot name=\"t\"><link name=\"base\"/>";

/* A revolute joint jN from parent to child link with a 1 kg body 0.5 m out. */
static void add_rev(char *buf, size_t len, const char *jn, const char *parent, const char *child)
{
    char tmp[1024];
    snprintf(tmp, sizeof tmp,
             "<joint name=\"%s\" type=\"revolute\"><parent link=\"%s\"/><child link=\"%s\"/>"
             "<origin xyz=\"0 0 0.3\"/><axis xyz=\"0 1 0\"/>"
             "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>"
             "<link name=\"%s\"><inertial><origin xyz=\"0 0 0.15\"/><mass value=\"1\"/>"
             "<inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/>"
             "</inertial></link>",
             jn, parent, child, child);
    strncat(buf, tmp, len - strlen(buf) - 1);
}

static void expect_refusal(const char *xml, const model_extras *ex, const char *must_contain)
{
    char err[512] = "";
    model *m = model_build_string(xml, ex, err, sizeof err);
    if (m) {
        model_free(m);
        fail_msg("URDF was accepted; expected a refusal naming '%s'", must_contain);
    }
    if (!strstr(err, must_contain))
        fail_msg("refusal '%s' does not name '%s'", err, must_contain);
    print_message("refused as expected: %s\n", err);
}

/* ------------------------------------------------------------------------------------------ */
/* Refusals                                                                                  */

static void test_refuses_malformed_and_unsupported(void **state)
{
    (void)state;
    char x[8192];
    /* malformed XML */
    expect_refusal("<robot name=\"t\"><link name=\"a\"></robot>", NULL, "malformed");
    /* a loop: link c is the child of two joints */
    snprintf(x, sizeof x, "%s", URDF_HEAD);
    add_rev(x, sizeof x, "j1", "base", "a");
    add_rev(x, sizeof x, "j2", "a", "b");
    strcat(x, "<joint name=\"jloop\" type=\"revolute\"><parent link=\"b\"/><child link=\"a\"/>"
              "<axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>");
    expect_refusal(x, NULL, "loop");
    /* a floating base */
    snprintf(x, sizeof x, "%s<joint name=\"float_j\" type=\"floating\"><parent link=\"base\"/>"
             "<child link=\"a\"/></joint><link name=\"a\"><inertial><mass value=\"1\"/>"
             "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>",
             URDF_HEAD);
    expect_refusal(x, NULL, "float_j");
    /* an unsupported joint type */
    snprintf(x, sizeof x, "%s<joint name=\"plane_j\" type=\"planar\"><parent link=\"base\"/>"
             "<child link=\"a\"/><axis xyz=\"0 0 1\"/></joint><link name=\"a\"><inertial><mass value=\"1\"/>"
             "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>",
             URDF_HEAD);
    expect_refusal(x, NULL, "plane_j");
    /* non-positive mass */
    snprintf(x, sizeof x, "%s<joint name=\"j\" type=\"revolute\"><parent link=\"base\"/>"
             "<child link=\"massless_link\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
             "<link name=\"massless_link\"><inertial><mass value=\"0\"/>"
             "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>",
             URDF_HEAD);
    expect_refusal(x, NULL, "massless_link");
    /* triangle inequality: Izz > Ixx + Iyy */
    snprintf(x, sizeof x, "%s<joint name=\"j\" type=\"revolute\"><parent link=\"base\"/>"
             "<child link=\"thin_link\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
             "<link name=\"thin_link\"><inertial><mass value=\"1\"/>"
             "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.3\"/></inertial></link></robot>",
             URDF_HEAD);
    expect_refusal(x, NULL, "thin_link");
    /* a mimic joint (coupled DOF) */
    snprintf(x, sizeof x, "%s", URDF_HEAD);
    add_rev(x, sizeof x, "j1", "base", "a");
    strcat(x, "<joint name=\"mimic_j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>"
              "<axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>"
              "<mimic joint=\"j1\" multiplier=\"2\"/></joint><link name=\"b\"/></robot>");
    expect_refusal(x, NULL, "mimic_j");
    /* negative principal moment */
    snprintf(x, sizeof x, "%s<joint name=\"j\" type=\"revolute\"><parent link=\"base\"/>"
             "<child link=\"neg_link\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
             "<link name=\"neg_link\"><inertial><mass value=\"1\"/>"
             "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"-0.1\" iyz=\"0\" izz=\"0.1\"/></inertial></link></robot>",
             URDF_HEAD);
    expect_refusal(x, NULL, "neg_link");
}

static void test_refuses_more_joints_than_capacity(void **state)
{
    (void)state;
    static char x[65536];
    snprintf(x, sizeof x, "%s", URDF_HEAD);
    char parent[32] = "base", child[32], jn[32];
    for (int i = 1; i <= ARMCTL_MAX_JOINTS + 1; ++i) {
        snprintf(child, sizeof child, "l%d", i);
        snprintf(jn, sizeof jn, "joint_%d", i);
        add_rev(x, sizeof x, jn, parent, child);
        snprintf(parent, sizeof parent, "%s", child);
    }
    strcat(x, "</robot>");
    char name[32];
    snprintf(name, sizeof name, "joint_%d", ARMCTL_MAX_JOINTS + 1);
    expect_refusal(x, NULL, name);
}

static void test_joint_order_from_extras(void **state)
{
    (void)state;
    char x[8192];
    snprintf(x, sizeof x, "%s", URDF_HEAD);
    add_rev(x, sizeof x, "a_shoulder", "base", "l1");
    add_rev(x, sizeof x, "b_elbow", "l1", "l2");
    add_rev(x, sizeof x, "c_branch", "l1", "l3");   /* a tree: two children of l1 */
    strcat(x, "</robot>");
    model_extras ex;
    memset(&ex, 0, sizeof ex);
    ex.n_joints = 3;
    snprintf(ex.joint[0].name, ARMCTL_NAME_LEN, "a_shoulder");
    snprintf(ex.joint[1].name, ARMCTL_NAME_LEN, "c_branch");
    snprintf(ex.joint[2].name, ARMCTL_NAME_LEN, "b_elbow");
    ex.joint[2].gear_ratio = 10; ex.joint[2].rotor_inertia_kg_m2 = 1e-4;
    char err[512];
    model *m = model_build_string(x, &ex, err, sizeof err);
    if (!m) fail_msg("refused: %s", err);
    assert_string_equal(model_joint_name(m, 1), "c_branch");
    /* M of a tree: the two branches do not couple; the armature 100 * 1e-4 adds to M22 */
    double q[3] = {0.3, -0.7, 1.1}, M[9], M0[9];
    model_mass_matrix(m, q, M);
    if (fabs(M[1 * 3 + 2]) > 1e-15) fail_msg("branches coupled: M12 = %g", M[5]);
    ex.joint[2].gear_ratio = 0;
    ex.joint[2].rotor_inertia_kg_m2 = 0;
    model *m0 = model_build_string(x, &ex, err, sizeof err);
    model_mass_matrix(m0, q, M0);
    if (fabs(M[8] - M0[8] - 1e-2) > 1e-14) fail_msg("armature: M33 - M33(no rotor) = %g, want 0.01", M[8] - M0[8]);
    model_free(m0);
    model_free(m);
    /* a child listed before its parent is refused, naming both */
    snprintf(ex.joint[0].name, ARMCTL_NAME_LEN, "b_elbow");
    snprintf(ex.joint[2].name, ARMCTL_NAME_LEN, "a_shoulder");
    expect_refusal(x, &ex, "a_shoulder");
    snprintf(ex.joint[0].name, ARMCTL_NAME_LEN, "nope");
    expect_refusal(x, &ex, "nope");
}

/* ------------------------------------------------------------------------------------------ */
/* Closed forms                                                                              */

typedef void (*cf_fn)(const void *p, const double *q, const double *qd, double *M, double *V, double *G);

/* Compares M, C qd (= N - G, frictionless) and G of the model with a closed form over random
 * states; returns the largest differences. */
typedef struct { double dM, dV, dG, scale; } cf_diff;

static cf_diff compare_closed_form(model *m, cf_fn f, const void *p, unsigned long long seed)
{
    const size_t n = model_dof(m);
    fx_rng r = {seed};
    cf_diff d = {0, 0, 0, 0};
    for (int s = 0; s < STATES; ++s) {
        double q[N], qd[N], M[N * N], G[N], Nl[N], V[N], Mc[N * N], Vc[N], Gc[N];
        fx_random_state(m, &r, q, qd, NULL);
        model_mass_matrix(m, q, M);
        model_gravity(m, q, G);
        model_nonlinear(m, q, qd, Nl);
        for (size_t i = 0; i < n; ++i) V[i] = Nl[i] - G[i];
        f(p, q, qd, Mc, Vc, Gc);
        d.dM = fmax(d.dM, fx_max_abs_diff(n * n, M, Mc));
        d.dV = fmax(d.dV, fx_max_abs_diff(n, V, Vc));
        d.dG = fmax(d.dG, fx_max_abs_diff(n, G, Gc));
        d.scale = fmax(d.scale, fmax(fx_max_abs(n * n, Mc), fx_max_abs(n, Gc)));
    }
    return d;
}

static model *build_with_gravity(const char *name, double g)
{
    char path[512], err[512];
    snprintf(path, sizeof path, "%s/robots/%s/%s.urdf", ARMCTL_SRC_DIR, name, name);
    model *m0 = model_build(path, NULL, err, sizeof err);
    if (!m0) fail_msg("%s: %s", name, err);
    model_extras ex;
    memset(&ex, 0, sizeof ex);
    ex.n_joints = model_dof(m0);
    for (size_t i = 0; i < ex.n_joints; ++i)
        snprintf(ex.joint[i].name, ARMCTL_NAME_LEN, "%s", model_joint_name(m0, i));
    model_free(m0);
    ex.gravity_set = 1;
    ex.gravity_m_s2[2] = -g;
    model *m = model_build(path, &ex, err, sizeof err);
    if (!m) fail_msg("%s: %s", name, err);
    return m;
}

typedef struct { double m1, m2, a1, a2, g; } elbow_p;
static void elbow_cf(const void *pp, const double *q, const double *qd, double *M, double *V, double *G)
{
    const elbow_p *p = pp;
    cf_planar_elbow(p->m1, p->m2, p->a1, p->a2, p->g, q, qd, M, V, G);
}

static void test_closed_form_planar_elbow(void **state)
{
    (void)state;
    /* Example 3.2-2 exactly: point masses (zero inertia) at the link ends, a1 != a2, m1 != m2 */
    const elbow_p p = {1.3, 0.7, 0.9, 0.6, 9.8};
    char x[4096];
    snprintf(x, sizeof x,
             "%s<joint name=\"q1\" type=\"continuous\"><parent link=\"base\"/><child link=\"l1\"/>"
             "<axis xyz=\"0 -1 0\"/></joint><link name=\"l1\"><inertial><origin xyz=\"%g 0 0\"/>"
             "<mass value=\"%g\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link>"
             "<joint name=\"q2\" type=\"continuous\"><parent link=\"l1\"/><child link=\"l2\"/>"
             "<origin xyz=\"%g 0 0\"/><axis xyz=\"0 -1 0\"/></joint><link name=\"l2\"><inertial><origin xyz=\"%g 0 0\"/>"
             "<mass value=\"%g\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link></robot>",
             URDF_HEAD, p.a1, p.m1, p.a1, p.a2, p.m2);
    model_extras ex;
    memset(&ex, 0, sizeof ex);
    ex.gravity_set = 1;
    ex.gravity_m_s2[2] = -p.g;
    char err[512];
    model *m = model_build_string(x, &ex, err, sizeof err);
    if (!m) fail_msg("refused: %s", err);
    const cf_diff d = compare_closed_form(m, elbow_cf, &p, 1);
    print_message("planar elbow (3.2-2): max |dM| %.2e, |dV| %.2e, |dG| %.2e\n", d.dM, d.dV, d.dG);
    if (d.dM > 1e-12 || d.dV > 1e-12 || d.dG > 1e-12) fail_msg("Example 3.2-2 disagrees");
    model_free(m);

    /* the lead's shipped arm (1 kg, 1 m, 1e-6 kg m^2 rotational inertia per link): (16) to 1e-5 */
    const elbow_p p2 = {1, 1, 1, 1, 9.8};
    m = build_with_gravity("two_link_planar", 9.8);
    const cf_diff d2 = compare_closed_form(m, elbow_cf, &p2, 2);
    print_message("robots/two_link_planar vs (16): |dM| %.2e |dV| %.2e |dG| %.2e\n", d2.dM, d2.dV, d2.dG);
    if (d2.dM > 3.1e-6 || d2.dV > 1e-12 || d2.dG > 1e-12) fail_msg("two_link_planar disagrees with (15)-(16)");
    model_free(m);
}

typedef struct { double m, J, g; } polar_p;
static void polar_cf(const void *pp, const double *q, const double *qd, double *M, double *V, double *G)
{
    const polar_p *p = pp;
    cf_polar(p->m, p->J, p->g, q, qd, M, V, G);
}

typedef struct { double J, m1, m2, g; } cyl_p;
static void cyl_cf(const void *pp, const double *q, const double *qd, double *M, double *V, double *G)
{
    const cyl_p *p = pp;
    cf_cylindrical(p->J, p->m1, p->m2, p->g, q, qd, M, V, G);
}

static void test_closed_form_polar_and_cylindrical(void **state)
{
    (void)state;
    model *m = build_with_gravity("two_link_polar", 9.8);
    const polar_p p = {2.0, 0.05, 9.8};
    cf_diff d = compare_closed_form(m, polar_cf, &p, 3);
    print_message("polar (3.2-1): |dM| %.2e |dV| %.2e |dG| %.2e\n", d.dM, d.dV, d.dG);
    if (d.dM > 1e-12 || d.dV > 1e-12 || d.dG > 1e-12) fail_msg("Example 3.2-1 disagrees");
    model_free(m);

    m = build_with_gravity("three_link_cylindrical", 9.8);
    const cyl_p c = {0.2, 3.0, 2.0, 9.8};
    d = compare_closed_form(m, cyl_cf, &c, 4);
    print_message("cylindrical (3.2-3): |dM| %.2e |dV| %.2e |dG| %.2e\n", d.dM, d.dV, d.dG);
    if (d.dM > 1e-12 || d.dV > 1e-12 || d.dG > 1e-12) fail_msg("Exercise 3.2-3 disagrees");
    model_free(m);
}

static void scara_cf(const void *p, const double *q, const double *qd, double *M, double *V, double *G)
{
    cf_scara(p, q, qd, M, V, G);
}
static void scara_printed_cf(const void *p, const double *q, const double *qd, double *M, double *V, double *G)
{
    cf_scara_printed(p, q, qd, M, V, G);
}

static void test_closed_form_scara(void **state)
{
    (void)state;
    /* the numbers of robots/scara (tools/model/make_robots.py) */
    const cf_scara_params p = {0.425, 0.375, 12.0, 8.0, 2.0, 1.0, 0.25, 0.12, 0.008, 0.004, 9.8};
    model *m = build_with_gravity("scara", 9.8);
    const cf_diff d = compare_closed_form(m, scara_cf, &p, 5);
    print_message("SCARA, re-derived C.1: |dM| %.2e |dV| %.2e |dG| %.2e\n", d.dM, d.dV, d.dG);
    if (d.dM > 1e-12 || d.dV > 1e-12 || d.dG > 1e-12) fail_msg("re-derived C.1 disagrees with the model");
    /* The printed C.1 must disagree (it is misprinted: m33 = m3 m4, the L1^2 and L1 L2 C2
     * coefficients of m11 and m12, n1 without S2): documents the typos. */
    const cf_diff dp = compare_closed_form(m, scara_printed_cf, &p, 5);
    print_message("SCARA, as printed in C.1: |dM| %.2e |dV| %.2e (typos, see tests/model/README.md)\n",
                  dp.dM, dp.dV);
    if (dp.dM < 0.5 || dp.dV < 0.1) fail_msg("printed C.1 unexpectedly agrees: |dM| %g |dV| %g", dp.dM, dp.dV);
    /* and the printed m33 = m3 m4 alone is 1 kg off for m3 = 2, m4 = 1 (m3 + m4 = 3) */
    double q[4] = {0.1, 0.2, -0.1, 0.3}, qd[4] = {0}, M[16], Mp[16], V[4], G[4];
    cf_scara(&p, q, qd, M, V, G);
    cf_scara_printed(&p, q, qd, Mp, V, G);
    assert_true(fabs(M[10] - 3.0) < 1e-15 && fabs(Mp[10] - 2.0) < 1e-15);
    model_free(m);
}

static void lai_cf(const void *p, const double *q, const double *qd, double *M, double *V, double *G)
{
    cf_two_link(p, q, qd, M, V, G);
}

static void test_closed_form_lai_two_link(void **state)
{
    (void)state;
    /* Table 1 with our centres of mass at mid-link; friction 0.2 N m s/rad from the URDF */
    const cf_two_link_params p = {3.0, 0.6, 0.35, 0.175, 0.14, 0.262, 0.0313, 9.8};
    char path[512], err[512];
    snprintf(path, sizeof path, "%s/robots/lai_two_link_vertical/lai_two_link_vertical.urdf", ARMCTL_SRC_DIR);
    model_extras ex;
    memset(&ex, 0, sizeof ex);
    ex.gravity_set = 1;
    ex.gravity_m_s2[2] = -9.8;
    model *m = model_build(path, &ex, err, sizeof err);
    if (!m) fail_msg("%s", err);
    fx_rng r = {6};
    double worst = 0;
    for (int s = 0; s < STATES; ++s) {
        double q[2], qd[2], qdd[2], tau[2], M[4], V[2], G[2], ref[2];
        fx_random_state(m, &r, q, qd, qdd);
        model_rnea(m, q, qd, qdd, tau);
        cf_two_link(&p, q, qd, M, V, G);
        for (int i = 0; i < 2; ++i)
            ref[i] = M[2 * i] * qdd[0] + M[2 * i + 1] * qdd[1] + V[i] + G[i] + 0.2 * qd[i];
        worst = fmax(worst, fx_max_abs_diff(2, tau, ref));
    }
    print_message("Lai-Ohkawa-Jin two-link: max |tau - closed form| %.2e N m\n", worst);
    if (worst > 1e-12) fail_msg("two-link closed form disagrees by %g N m", worst);
    (void)lai_cf;
    model_free(m);
}

/* PUMA 560 with Armstrong's effective motor inertias (joint side) in the extras. */
static model *build_puma(void)
{
    static const double Im[6] = {1.14, 4.71, 0.827, 0.2, 0.179, 0.193};
    char path[512], err[512];
    snprintf(path, sizeof path, "%s/robots/puma560/puma560.urdf", ARMCTL_SRC_DIR);
    model_extras ex;
    memset(&ex, 0, sizeof ex);
    ex.n_joints = 6;
    for (int i = 0; i < 6; ++i) {
        snprintf(ex.joint[i].name, ARMCTL_NAME_LEN, "joint%d", i + 1);
        ex.joint[i].gear_ratio = 1.0;
        ex.joint[i].rotor_inertia_kg_m2 = Im[i];
    }
    ex.gravity_set = 1;
    ex.gravity_m_s2[2] = -9.81;
    model *m = model_build(path, &ex, err, sizeof err);
    if (!m) fail_msg("%s", err);
    return m;
}

static void test_closed_form_puma560(void **state)
{
    (void)state;
    /* Armstrong's joint angles are ours (Corke's standard DH) with q2 and q3 shifted by pi:
     * found by searching sign flips and offsets of q2, q3 in {0, +-pi/2, pi}; with it the
     * gravity terms agree to 1.3 % and M to 0.07 kg m^2 everywhere except m11 (below). */
    model *m = build_puma();
    fx_rng r = {7};
    double dM = 0, dM11 = 0, dM11p = 0, dG = 0;
    size_t worst_ij = 0;
    for (int s = 0; s < STATES; ++s) {
        double q[6], qa[6], M[36], G[6], Mc[36], Gc[36], Mp[36], Gp[6];
        fx_random_state(m, &r, q, NULL, NULL);
        memcpy(qa, q, sizeof qa);
        qa[1] += M_PI;
        qa[2] += M_PI;
        model_mass_matrix(m, q, M);
        model_gravity(m, q, G);
        cf_puma(qa, Mc, Gc);
        cf_puma_printed(qa, Mp, Gp);
        for (size_t k = 1; k < 36; ++k)
            if (fabs(M[k] - Mc[k]) > dM) { dM = fabs(M[k] - Mc[k]); worst_ij = k; }
        dM11 = fmax(dM11, fabs(M[0] - Mc[0]));
        dM11p = fmax(dM11p, fabs(M[0] - Mp[0]));
        for (int i = 0; i < 6; ++i) dG = fmax(dG, fabs(G[i] - Gc[i]));
    }
    print_message("PUMA 560 vs C.3 [Armstrong 1986]: max |dm_ij| (ij != 11) %.4f kg m^2 (m%zu%zu), |dm11| %.3f "
                  "(printed '1.38 C2': %.3f), max |dG| %.3f N m\n",
                  dM, worst_ij / 6 + 1, worst_ij % 6 + 1, dM11, dM11p, dG);
    /* Armstrong's explicit model keeps 3 digits and drops small terms; Corke's tabulation of
     * their link parameters (our URDF) reproduces it to these bounds (tests/model/README.md). */
    if (dM > 0.07) fail_msg("PUMA M disagrees with C.3 by %g kg m^2", dM);
    if (dM11 > 0.42) fail_msg("PUMA m11 disagrees with C.3 by %g kg m^2", dM11);
    if (dG > 0.5) fail_msg("PUMA G disagrees with C.3 by %g N m", dG);
    if (dM11p < 1.0) fail_msg("the printed m11 (1.38 C2) unexpectedly agrees: %g", dM11p);
    model_free(m);
}

static void test_closed_form_stanford(void **state)
{
    (void)state;
    static const double Jm[6] = {0.953, 2.193, 0.782, 0.106, 0.097, 0.020};
    char path[512], err[512];
    snprintf(path, sizeof path, "%s/robots/stanford/stanford.urdf", ARMCTL_SRC_DIR);
    model_extras ex;
    memset(&ex, 0, sizeof ex);
    ex.n_joints = 6;
    for (int i = 0; i < 6; ++i) {
        snprintf(ex.joint[i].name, ARMCTL_NAME_LEN, "joint%d", i + 1);
        ex.joint[i].rotor_inertia_kg_m2 = Jm[i];
    }
    ex.gravity_set = 1;
    ex.gravity_m_s2[2] = -9.8;
    model *m = model_build(path, &ex, err, sizeof err);
    if (!m) fail_msg("%s", err);
    fx_rng r = {8};
    double dM[36] = {0}, dG[6] = {0}, dGp[6] = {0};
    for (int s = 0; s < STATES; ++s) {
        double q[6], M[36], G[6], Mc[36], Gc[6], Mp[36], Gp[6];
        fx_random_state(m, &r, q, NULL, NULL);
        model_mass_matrix(m, q, M);
        model_gravity(m, q, G);
        cf_stanford(q, 9.8, Mc, Gc);
        cf_stanford_printed(q, 9.8, Mp, Gp);
        for (int k = 0; k < 36; ++k) dM[k] = fmax(dM[k], fabs(M[k] - Mc[k]));
        for (int k = 0; k < 6; ++k) {
            dG[k] = fmax(dG[k], fabs(G[k] - Gc[k]));
            dGp[k] = fmax(dGp[k], fabs(G[k] - Gp[k]));
        }
    }
    print_message("Stanford vs C.2: max |dm_ij| and |dn_i| (n2 with -2.734; as printed in the last column):\n");
    for (int i = 0; i < 6; ++i)
        print_message("  %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f   |dn_%d| %7.3f  printed %7.3f\n", dM[6 * i],
                      dM[6 * i + 1], dM[6 * i + 2], dM[6 * i + 3], dM[6 * i + 4], dM[6 * i + 5], i + 1, dG[i], dGp[i]);
    /* What follows from the masses alone must agree: m33 = 6.47 + Jm3 = 7.252, m66 = Izz6 + Jm6
     * = 0.0203, n3 = 6.47 g C2; the gravity of the arm (n2) to 1.1 % of its 170 N m; and the printed
     * n2 must be off by 2 * 2.734 g (53.6 N m), the misprinted sign. */
    if (dM[14] > 2e-3) fail_msg("Stanford m33 disagrees by %g", dM[14]);
    if (dM[35] > 2e-3) fail_msg("Stanford m66 disagrees by %g", dM[35]);
    if (dG[2] > 1e-6) fail_msg("Stanford n3 disagrees by %g", dG[2]);   /* URDF angles to 9 digits */
    if (dG[1] > 2.0) fail_msg("Stanford n2 (corrected sign) disagrees by %g N m", dG[1]);
    if (dGp[1] < 50.0) fail_msg("printed n2 unexpectedly agrees (%g N m)", dGp[1]);
    model_free(m);
}

/* ------------------------------------------------------------------------------------------ */
/* Properties (section 3.3) on every shipped robot                                           */

typedef struct {
    double sym, pd_min_rel, skew, ytheta, ybase, energy, inverse;
} props;

static props check_properties(model *m, int states, unsigned long long seed)
{
    const size_t n = model_dof(m), np = model_param_count(m), nb = model_base_param_count(m);
    props w = {0, INFINITY, 0, 0, 0, 0, 0};
    static double Y[N * MODEL_MAX_PARAMS], Yb[N * MODEL_MAX_PARAMS];
    double theta[MODEL_MAX_PARAMS], thb[MODEL_MAX_PARAMS];
    model_params(m, theta);
    model_base_params(m, theta, thb);
    fx_rng r = {seed};
    for (int s = 0; s < states; ++s) {
        double q[N], qd[N], qdd[N], tau[N], M[N * N], C[N * N], work[N * N], x[N], Nl[N];
        fx_random_state(m, &r, q, qd, qdd);
        model_mass_matrix(m, q, M);
        const double Ms = fx_max_abs(n * n, M);
        /* symmetric, positive definite */
        for (size_t i = 0; i < n; ++i)
            for (size_t j = 0; j < i; ++j) w.sym = fmax(w.sym, fabs(M[i * n + j] - M[j * n + i]) / Ms);
        model_pd_report rep;
        double b[N] = {0};
        if (model_solve_spd(n, M, b, 0.0, q, work, x, &rep) != MODEL_PD_OK)
            fail_msg("M not positive definite: pivot %zu = %g", rep.pivot_index, rep.min_pivot);
        w.pd_min_rel = fmin(w.pd_min_rel, rep.min_pivot / Ms);
        /* Mdot - 2C skew: Mdot by central differences along qd */
        double qp[N], qm[N], Mp[N * N], Mm[N * N];
        const double h = 1e-6;
        for (size_t i = 0; i < n; ++i) { qp[i] = q[i] + h * qd[i]; qm[i] = q[i] - h * qd[i]; }
        model_mass_matrix(m, qp, Mp);
        model_mass_matrix(m, qm, Mm);
        model_coriolis_matrix(m, q, qd, C);
        for (size_t i = 0; i < n; ++i)
            for (size_t j = 0; j <= i; ++j) {
                const double Aij = (Mp[i * n + j] - Mm[i * n + j]) / (2 * h) - 2 * C[i * n + j];
                const double Aji = (Mp[j * n + i] - Mm[j * n + i]) / (2 * h) - 2 * C[j * n + i];
                w.skew = fmax(w.skew, fabs(Aij + Aji) / Ms);
            }
        /* Y theta = RNEA (with qd_r = qd, qdd_r = qdd), and the base parameters */
        model_rnea(m, q, qd, qdd, tau);
        const double ts = fmax(1.0, fx_max_abs(n, tau));
        model_regressor(m, q, qd, qd, qdd, Y);
        model_base_regressor(m, q, qd, qd, qdd, Yb);
        for (size_t i = 0; i < n; ++i) {
            double a = 0, c = 0;
            for (size_t k = 0; k < np; ++k) a += Y[i * np + k] * theta[k];
            for (size_t k = 0; k < nb; ++k) c += Yb[i * nb + k] * thb[k];
            w.ytheta = fmax(w.ytheta, fabs(a - tau[i]) / ts);
            w.ybase = fmax(w.ybase, fabs(c - tau[i]) / ts);
        }
        /* Slotine-Li form: Y(q, qd, qd_r, qdd_r) theta = M qdd_r + C qd_r + G + F */
        double qdr[N], qddr[N], sl[N], G[N];
        fx_random_state(m, &r, qp, qdr, qddr);
        model_slotine_li(m, q, qd, qdr, qddr, sl);
        model_regressor(m, q, qd, qdr, qddr, Y);
        model_gravity(m, q, G);
        model_nonlinear(m, q, qd, Nl);
        for (size_t i = 0; i < n; ++i) {
            double a = 0, ref = G[i] + (Nl[i] - G[i]);   /* = G + F(qd) + C qd; replace C qd by C qd_r */
            for (size_t k = 0; k < np; ++k) a += Y[i * np + k] * theta[k];
            double Cqdr = 0, Cqd = 0, Mq = 0;
            for (size_t j = 0; j < n; ++j) {
                Cqdr += C[i * n + j] * qdr[j];
                Cqd += C[i * n + j] * qd[j];
                Mq += M[i * n + j] * qddr[j];
            }
            ref = ref - Cqd + Cqdr + Mq;
            const double e = fmax(fabs(a - sl[i]), fabs(sl[i] - ref)) / fmax(1.0, fabs(ref));
            w.ytheta = fmax(w.ytheta, e);
        }
        /* forward then inverse: RNEA(q, qd, M^-1 (tau - N)) = tau */
        double rhs[N], qdd2[N], tau2[N];
        model_nonlinear(m, q, qd, Nl);
        for (size_t i = 0; i < n; ++i) rhs[i] = tau[i] + 3.0 * (double)i - Nl[i];
        if (model_solve_spd(n, M, rhs, 0.0, q, work, qdd2, NULL) != MODEL_PD_OK) fail_msg("solve failed");
        model_rnea(m, q, qd, qdd2, tau2);
        for (size_t i = 0; i < n; ++i)
            w.inverse = fmax(w.inverse, fabs(tau2[i] - (tau[i] + 3.0 * (double)i)) / ts);
    }
    return w;
}

/* d/dt (K + P) = qd^T tau without friction, along the motion qdd = M^-1 (tau - N) */
static double energy_balance(model *m, int states, unsigned long long seed)
{
    const size_t n = model_dof(m);
    fx_rng r = {seed};
    double worst = 0;
    for (int s = 0; s < states; ++s) {
        double q[N], qd[N], tau[N], M[N * N], Nl[N], rhs[N], qdd[N], work[N * N];
        fx_random_state(m, &r, q, qd, tau);
        for (size_t i = 0; i < n; ++i) tau[i] *= 5.0;
        model_mass_matrix(m, q, M);
        model_nonlinear(m, q, qd, Nl);
        for (size_t i = 0; i < n; ++i) rhs[i] = tau[i] - Nl[i];
        if (model_solve_spd(n, M, rhs, 0.0, q, work, qdd, NULL) != MODEL_PD_OK) fail_msg("solve failed");
        /* central difference of E along q(t +- h) = q +- h qd + h^2/2 qdd, qd(t +- h) = qd +- h qdd,
         * at h and h/2, Richardson-extrapolated to cancel the O(h^2) error */
        double dEh[2];
        for (int r = 0; r < 2; ++r) {
            const double h = r ? 2e-6 : 4e-6;
            double E[2];
            for (int k = 0; k < 2; ++k) {
                const double sg = k ? 1.0 : -1.0;
                double qq[N], qqd[N], T, P;
                for (size_t i = 0; i < n; ++i) {
                    qq[i] = q[i] + sg * h * qd[i] + 0.5 * h * h * qdd[i];
                    qqd[i] = qd[i] + sg * h * qdd[i];
                }
                model_energy(m, qq, qqd, &T, &P);
                E[k] = T + P;
            }
            dEh[r] = (E[1] - E[0]) / (2 * h);
        }
        const double dE = (4.0 * dEh[1] - dEh[0]) / 3.0;
        double power = 0, scale = 1.0;
        for (size_t i = 0; i < n; ++i) { power += qd[i] * tau[i]; scale += fabs(qd[i] * tau[i]); }
        worst = fmax(worst, fabs(dE - power) / scale);
    }
    return worst;
}

static void test_properties_all_robots(void **state)
{
    (void)state;
    for (const char *const *name = fx_models; *name; ++name) {
        model *m = fx_build(*name, 0);
        props w = check_properties(m, STATES, 11);
        model_free(m);
        m = fx_build(*name, 1);
        w.energy = energy_balance(m, STATES, 12);
        print_message("%-24s n=%zu base params %3zu/%3zu  sym %.1e  min pivot/|M| %.1e  skew %.1e  "
                      "Ytheta %.1e  Ybase %.1e  energy %.1e  inverse %.1e\n",
                      *name, model_dof(m), model_base_param_count(m), model_param_count(m), w.sym,
                      w.pd_min_rel, w.skew, w.ytheta, w.ybase, w.energy, w.inverse);
        if (w.sym > 1e-14) fail_msg("%s: M not symmetric (%g)", *name, w.sym);
        if (!(w.pd_min_rel > 0)) fail_msg("%s: M not positive definite", *name);
        if (w.skew > 1e-6) fail_msg("%s: Mdot - 2C not skew-symmetric (%g)", *name, w.skew);
        if (w.ytheta > 1e-10) fail_msg("%s: Y theta != RNEA (%g)", *name, w.ytheta);
        if (w.ybase > 1e-8) fail_msg("%s: Y_b theta_b != RNEA (%g)", *name, w.ybase);
        if (w.energy > 1e-7) fail_msg("%s: energy balance off (%g)", *name, w.energy);
        if (w.inverse > 1e-10) fail_msg("%s: RNEA(M^-1(tau - N)) != tau (%g)", *name, w.inverse);
        model_free(m);
    }
}

static void test_base_parameters_two_link(void **state)
{
    (void)state;
    /* Planar 2R in a vertical plane: 6 inertial base parameters (ZZ1R with joint-1's rotor,
     * MX1R, MY1, ZZ2, MX2, MY2), joint-2's rotor inertia, and 4 friction parameters = 11 */
    model *m = fx_build("two_link_planar", 0);
    print_message("two_link_planar: %zu base parameters of %zu\n", model_base_param_count(m), model_param_count(m));
    assert_int_equal(model_base_param_count(m), 11);
    model_free(m);
}

/* ------------------------------------------------------------------------------------------ */
/* Kinematics                                                                                */

static void test_fk_and_jacobian(void **state)
{
    (void)state;
    model *m = fx_build("two_link_planar", 0);
    const int tool = model_frame_index(m, "tool");
    assert_true(tool >= 0);
    double q[2] = {0.4, -1.1}, p[3], R[9];
    model_fk(m, q, tool, p, R);
    /* A.2-2: x = a1 c1 + a2 c12, z = a1 s1 + a2 s12 (y of the book is our z) */
    const double x = cos(0.4) + cos(0.4 - 1.1), z = sin(0.4) + sin(0.4 - 1.1);
    if (fabs(p[0] - x) > 1e-14 || fabs(p[2] - z) > 1e-14 || fabs(p[1]) > 1e-14)
        fail_msg("tool at (%g %g %g), want (%g 0 %g)", p[0], p[1], p[2], x, z);
    model_free(m);

    /* the geometric Jacobian is the derivative of FK, on every robot and every frame */
    for (const char *const *name = fx_models; *name; ++name) {
        m = fx_build(*name, 0);
        const size_t n = model_dof(m);
        fx_rng r = {13};
        double worst = 0;
        for (int s = 0; s < 20; ++s) {
            double qq[N], J[6 * N];
            fx_random_state(m, &r, qq, NULL, NULL);
            for (size_t f = 0; f < model_frame_count(m); ++f) {
                model_jacobian(m, qq, (int)f, J);
                for (size_t j = 0; j < n; ++j) {
                    double a[N], b[N], pa[3], pb[3], Ra[9], Rb[9], R0[9], p0[3];
                    const double h = 1e-6;
                    memcpy(a, qq, n * sizeof *a);
                    memcpy(b, qq, n * sizeof *b);
                    a[j] += h;
                    b[j] -= h;
                    model_fk(m, a, (int)f, pa, Ra);
                    model_fk(m, b, (int)f, pb, Rb);
                    model_fk(m, qq, (int)f, p0, R0);
                    for (int k = 0; k < 3; ++k) worst = fmax(worst, fabs((pa[k] - pb[k]) / (2 * h) - J[k * n + j]));
                    /* [w]x = dR/dq R^T */
                    double W[9];
                    for (int u = 0; u < 3; ++u)
                        for (int v = 0; v < 3; ++v) {
                            W[3 * u + v] = 0;
                            for (int k = 0; k < 3; ++k) W[3 * u + v] += (Ra[3 * u + k] - Rb[3 * u + k]) / (2 * h) * R0[3 * v + k];
                        }
                    const double w[3] = {W[7], W[2], W[3]};
                    for (int k = 0; k < 3; ++k) worst = fmax(worst, fabs(w[k] - J[(3 + k) * n + j]));
                }
            }
        }
        if (worst > 1e-7) fail_msg("%s: Jacobian differs from d FK / dq by %g", *name, worst);
        model_free(m);
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Positive-definiteness guard                                                               */

static void test_pd_guard(void **state)
{
    (void)state;
    /* SPD: solves */
    const double A[9] = {4, 1, 0, 1, 3, 1, 0, 1, 2}, b[3] = {1, 2, 3};
    double work[9], x[3], q[3] = {0.1, 0.2, 0.3};
    model_pd_report rep;
    assert_int_equal(model_solve_spd(3, A, b, 1e-3, q, work, x, &rep), MODEL_PD_OK);
    for (int i = 0; i < 3; ++i) {
        const double r = A[3 * i] * x[0] + A[3 * i + 1] * x[1] + A[3 * i + 2] * x[2] - b[i];
        if (fabs(r) > 1e-14) fail_msg("residual %g", r);
    }
    /* indefinite (the Tang & Tourassis situation): refused, not inverted, configuration kept */
    const double B[9] = {1, 2, 0, 2, 1, 0, 0, 0, 1};
    x[0] = x[1] = x[2] = 42;
    assert_int_equal(model_solve_spd(3, B, b, 0.0, q, work, x, &rep), MODEL_PD_NOT_PD);
    assert_int_equal(rep.pivot_index, 1);
    if (fabs(rep.min_pivot + 3.0) > 1e-14) fail_msg("pivot %g, want -3", rep.min_pivot);
    assert_true(x[0] == 42 && x[1] == 42 && x[2] == 42);
    assert_int_equal(rep.n, 3);
    assert_true(rep.q_rad[2] == 0.3);
    /* positive definite but a pivot below the margin: refused too */
    const double Cm[4] = {1, 0, 0, 1e-9};
    assert_int_equal(model_solve_spd(2, Cm, b, 1e-6, q, work, x, &rep), MODEL_PD_BELOW_MARGIN);
    assert_int_equal(rep.pivot_index, 1);
    /* not finite */
    const double D[4] = {1, 0, 0, NAN};
    assert_int_equal(model_solve_spd(2, D, b, 0, NULL, work, x, &rep), MODEL_PD_NOT_PD);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_refuses_malformed_and_unsupported),
        cmocka_unit_test(test_refuses_more_joints_than_capacity),
        cmocka_unit_test(test_joint_order_from_extras),
        cmocka_unit_test(test_closed_form_planar_elbow),
        cmocka_unit_test(test_closed_form_polar_and_cylindrical),
        cmocka_unit_test(test_closed_form_scara),
        cmocka_unit_test(test_closed_form_lai_two_link),
        cmocka_unit_test(test_closed_form_puma560),
        cmocka_unit_test(test_closed_form_stanford),
        cmocka_unit_test(test_properties_all_robots),
        cmocka_unit_test(test_base_parameters_two_link),
        cmocka_unit_test(test_fk_and_jacobian),
        cmocka_unit_test(test_pd_guard),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
