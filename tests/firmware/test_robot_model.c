/* firmware/robot_model.c: the shipped config and URDF give the textbook's arm (Example 3.2-2),
 * in the config's joint order, with the config's gravity and motor data; a config the URDF
 * does not fit is refused, naming the joint. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "config.h"
#include "robot_model.h"

#define SHIPPED_DIR ARMCTL_SRC_DIR "/robots/two_link_planar"
#define SHIPPED SHIPPED_DIR "/two_link_planar.yaml"

static armctl_config g_cfg;

/* Fixture: a copy of the shipped config with one line replaced, next to a copy of the URDF. */
static const char *write_variant(const char *from, const char *to)
{
    static char path[256];
    char cmd[1024];
    snprintf(path, sizeof path, "/tmp/armctl_test_robot_model_%d", (int)getpid());
    snprintf(cmd, sizeof cmd, "mkdir -p %s && cp %s/two_link_planar.urdf %s/ && sed 's/%s/%s/' %s > %s/v.yaml",
             path, SHIPPED_DIR, path, from, to, SHIPPED, path);
    assert_int_equal(system(cmd), 0);
    strcat(path, "/v.yaml");
    return path;
}

/* Example 3.2-2 (15)-(16), m1 = m2 = 1 kg, a1 = a2 = 1 m, g = 9.8 */
static void book_G(const double *q, double *G)
{
    G[0] = 2.0 * 9.8 * cos(q[0]) + 9.8 * cos(q[0] + q[1]);
    G[1] = 9.8 * cos(q[0] + q[1]);
}
static void book_M(const double *q, double M[4])
{
    M[0] = 2.0 + 1.0 + 2.0 * cos(q[1]);
    M[1] = M[2] = 1.0 + cos(q[1]);
    M[3] = 1.0;
}

static void test_shipped_is_the_books_arm(void **state)
{
    (void)state;
    char err[512];
    /* Fixture */
    if (config_load(SHIPPED, &g_cfg, err, sizeof err) != 0) fail_msg("%s", err);
    model *m = robot_model_build(&g_cfg, err, sizeof err);
    if (!m) fail_msg("%s", err);
    assert_int_equal(model_dof(m), 2);
    /* Test: gravity and inertia at every waypoint and at random poses */
    double worst_g = 0.0, worst_m = 0.0;
    srand(7);
    for (int k = 0; k < 200; k++) {
        double q[2];
        if ((size_t)k < g_cfg.n_waypoints) memcpy(q, g_cfg.waypoints[k].q_rad, sizeof q);
        else for (int j = 0; j < 2; j++) q[j] = -3.0 + 6.0 * rand() / (double)RAND_MAX;
        double G[2], Gb[2], M[4], Mb[4];
        model_gravity(m, q, G);
        book_G(q, Gb);
        model_mass_matrix(m, q, M);
        book_M(q, Mb);
        for (int j = 0; j < 2; j++) worst_g = fmax(worst_g, fabs(G[j] - Gb[j]));
        for (int j = 0; j < 4; j++) worst_m = fmax(worst_m, fabs(M[j] - Mb[j]));
    }
    /* Assert: the URDF's 1e-6 kg m^2 point-mass inertias are the only difference in M */
    print_message("robot_model: max |G - G_book| = %.3g N m, max |M - M_book| = %.3g kg m^2\n", worst_g, worst_m);
    if (worst_g > 1e-9) fail_msg("gravity differs from Example 3.2-2 by %g N m (joint order or axis sign?)", worst_g);
    if (worst_m > 3e-6) fail_msg("mass matrix differs from (16) by %g kg m^2", worst_m);
    model_free(m);
}

static void test_motor_block_reflects_rotor_inertia(void **state)
{
    (void)state;
    char err[512];
    /* Fixture: shoulder with gear 10 and rotor 1e-3 kg m^2: G^2 J = 0.1 kg m^2 on M11 */
    const char *p = write_variant("    tau_max_Nm: 60.0 .*", "    tau_max_Nm: 60.0\\n    motor: { gear_ratio: 10.0, rotor_inertia_kg_m2: 1.0e-3 }");
    if (config_load(p, &g_cfg, err, sizeof err) != 0) fail_msg("%s", err);
    assert_true(fabs(g_cfg.joints[0].gear_ratio - 10.0) < 1e-12);
    assert_true(fabs(g_cfg.joints[1].gear_ratio - 1.0) < 1e-12);   /* absent block: direct drive */
    model *m = robot_model_build(&g_cfg, err, sizeof err);
    if (!m) fail_msg("%s", err);
    const double q[2] = { 0.3, -0.4 };
    double M[4], Mb[4];
    model_mass_matrix(m, q, M);
    book_M(q, Mb);
    /* Assert */
    if (fabs(M[0] - Mb[0] - 0.1) > 1e-5) fail_msg("M11 %g, expected book %g + G^2 J 0.1", M[0], Mb[0]);
    if (fabs(M[3] - Mb[3]) > 1e-5) fail_msg("M22 %g changed without a motor block (book %g)", M[3], Mb[3]);
    model_free(m);
}

static void test_config_the_urdf_does_not_fit(void **state)
{
    (void)state;
    char err[512];
    const char *p = write_variant("- name: elbow", "- name: wrist");
    if (config_load(p, &g_cfg, err, sizeof err) != 0) fail_msg("%s", err);
    model *m = robot_model_build(&g_cfg, err, sizeof err);
    assert_null(m);
    print_message("robot_model: %s\n", err);
    assert_non_null(strstr(err, "'wrist'"));
    assert_non_null(strstr(err, "two_link_planar.urdf"));
}

static void test_motor_out_of_range(void **state)
{
    (void)state;
    char err[512];
    const char *p = write_variant("    tau_max_Nm: 60.0 .*", "    tau_max_Nm: 60.0\\n    motor: { gear_ratio: -2.0, rotor_inertia_kg_m2: 0.0 }");
    assert_int_equal(config_load(p, &g_cfg, err, sizeof err), -1);
    print_message("robot_model: %s\n", err);
    assert_non_null(strstr(err, "joints[0].motor.gear_ratio"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shipped_is_the_books_arm),
        cmocka_unit_test(test_motor_block_reflects_rotor_inertia),
        cmocka_unit_test(test_config_the_urdf_does_not_fit),
        cmocka_unit_test(test_motor_out_of_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
