/* Every shipped robot's controller config (robots/<arm>/<arm>.yaml, loaded by firmware/config.c)
 * and its URDF build one model: the config's joints, in the config's order, are the URDF's
 * movable joints, and M is positive definite with margin at every waypoint. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "config.h"
#include "model.h"
#include "model_fixtures.h"

static void test_configs_build_models(void **state)
{
    (void)state;
    static armctl_config c;
    for (const char *const *name = fx_robots; *name; ++name) {
        char path[512], err[512];
        snprintf(path, sizeof path, "%s/robots/%s/%s.yaml", ARMCTL_SRC_DIR, *name, *name);
        if (config_load(path, &c, err, sizeof err) != 0) fail_msg("%s", err);
        model_extras ex;
        memset(&ex, 0, sizeof ex);
        ex.n_joints = c.n_joints;
        for (size_t i = 0; i < c.n_joints; ++i) {
            snprintf(ex.joint[i].name, ARMCTL_NAME_LEN, "%s", c.joints[i].name);
            ex.joint[i].gear_ratio = 1.0;
        }
        ex.gravity_set = 1;
        ex.gravity_m_s2[2] = -c.gravity_m_s2;
        model *m = model_build(c.urdf_path, &ex, err, sizeof err);
        if (!m) fail_msg("%s: config and URDF disagree: %s", *name, err);
        const size_t n = model_dof(m);
        assert_int_equal(n, c.n_joints);
        double worst = INFINITY;
        for (size_t w = 0; w < c.n_waypoints; ++w) {
            double M[ARMCTL_MAX_JOINTS * ARMCTL_MAX_JOINTS], work[ARMCTL_MAX_JOINTS * ARMCTL_MAX_JOINTS];
            double b[ARMCTL_MAX_JOINTS] = {0}, x[ARMCTL_MAX_JOINTS];
            model_pd_report rep;
            model_mass_matrix(m, c.waypoints[w].q_rad, M);
            if (model_solve_spd(n, M, b, 1e-6, c.waypoints[w].q_rad, work, x, &rep) != MODEL_PD_OK)
                fail_msg("%s: M at waypoint %zu not positive definite with margin 1e-6 (pivot %zu = %g)", *name, w,
                         rep.pivot_index, rep.min_pivot);
            worst = fmin(worst, rep.min_pivot);
        }
        print_message("%-24s %zu joints, %zu waypoints, smallest pivot of M %.3g\n", *name, n, c.n_waypoints, worst);
        model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_configs_build_models)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
