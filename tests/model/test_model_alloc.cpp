/* No model function allocates after model_build(): every heap request made while the functions
 * run is counted by two hooks, and must be zero.
 *   1. malloc, calloc, realloc and free are wrapped at link time (-Wl,--wrap=...) for every
 *      object of this binary (the model and this test), and operator new/delete are replaced
 *      for the whole process (libstdc++ included);
 *   2. Eigen's own check (EIGEN_RUNTIME_NO_MALLOC): set_is_malloc_allowed(false) makes any
 *      Eigen heap allocation inside the model abort the test with an assertion. */
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

#include <Eigen/Core>

extern "C" {
#include <setjmp.h>
#include <stdarg.h>
#include <cmocka.h>
}

#include "model.h"

static volatile int g_counting = 0;
static volatile long g_allocs = 0;

extern "C" {
void *__real_malloc(size_t n);
void *__real_calloc(size_t a, size_t b);
void *__real_realloc(void *p, size_t n);
void __real_free(void *p);
void *__wrap_malloc(size_t n)
{
    if (g_counting) ++g_allocs;
    return __real_malloc(n);
}
void *__wrap_calloc(size_t a, size_t b)
{
    if (g_counting) ++g_allocs;
    return __real_calloc(a, b);
}
void *__wrap_realloc(void *p, size_t n)
{
    if (g_counting) ++g_allocs;
    return __real_realloc(p, n);
}
void __wrap_free(void *p)
{
    if (g_counting && p) ++g_allocs;
    __real_free(p);
}
}

void *operator new(size_t n)
{
    if (g_counting) ++g_allocs;
    void *p = __real_malloc(n ? n : 1);
    if (!p) throw std::bad_alloc();
    return p;
}
void *operator new[](size_t n) { return operator new(n); }
void operator delete(void *p) noexcept
{
    if (g_counting && p) ++g_allocs;
    __real_free(p);
}
void operator delete[](void *p) noexcept { operator delete(p); }
void operator delete(void *p, size_t) noexcept { operator delete(p); }
void operator delete[](void *p, size_t) noexcept { operator delete(p); }

static void start_counting()
{
    g_allocs = 0;
    Eigen::internal::set_is_malloc_allowed(false);
    g_counting = 1;
}

static long stop_counting()
{
    g_counting = 0;
    Eigen::internal::set_is_malloc_allowed(true);
    return g_allocs;
}

static void test_hooks_count(void **state)
{
    (void)state;
    /* the hooks see what they must: a malloc in this binary and a new anywhere */
    start_counting();
    void *volatile p = malloc(16);
    free(p);
    int *volatile q = new int(3);
    delete q;
    const long n = stop_counting();
    if (n != 4) fail_msg("hooks counted %ld heap calls, expected 4 (malloc, free, new, delete)", n);
}

static const char *const robots[] = {"two_link_planar", "puma560", "seven_dof_arm", "stanford", "scara", NULL};

static void test_no_model_function_allocates(void **state)
{
    (void)state;
    for (const char *const *name = robots; *name; ++name) {
        char path[512], err[512];
        snprintf(path, sizeof path, "%s/robots/%s/%s.urdf", ARMCTL_SRC_DIR, *name, *name);
        model *m = model_build(path, NULL, err, sizeof err);   /* build: allocation allowed */
        if (!m) fail_msg("%s", err);
        const size_t n = model_dof(m), np = model_param_count(m), nb = model_base_param_count(m);
        static double Y[ARMCTL_MAX_JOINTS * MODEL_MAX_PARAMS], theta[MODEL_MAX_PARAMS], thb[MODEL_MAX_PARAMS];
        double q[ARMCTL_MAX_JOINTS], qd[ARMCTL_MAX_JOINTS], qdd[ARMCTL_MAX_JOINTS], tau[ARMCTL_MAX_JOINTS];
        double M[ARMCTL_MAX_JOINTS * ARMCTL_MAX_JOINTS], C[ARMCTL_MAX_JOINTS * ARMCTL_MAX_JOINTS];
        double work[ARMCTL_MAX_JOINTS * ARMCTL_MAX_JOINTS], x[ARMCTL_MAX_JOINTS], J[6 * ARMCTL_MAX_JOINTS];
        double p[3], R[9], T, P;
        model_pd_report rep;
        start_counting();
        for (int s = 0; s < 100; ++s) {
            for (size_t i = 0; i < n; ++i) {
                q[i] = 0.01 * s * (double)(i + 1) + (model_joint_is_prismatic(m, i) ? 0.5 : 0.0);
                qd[i] = 0.3 - 0.1 * (double)i;
                qdd[i] = 0.2 * (double)i;
            }
            model_rnea(m, q, qd, qdd, tau);
            model_gravity(m, q, tau);
            model_nonlinear(m, q, qd, tau);
            model_mass_matrix(m, q, M);
            model_coriolis_matrix(m, q, qd, C);
            model_slotine_li(m, q, qd, qdd, qd, tau);
            model_params(m, theta);
            model_regressor(m, q, qd, qdd, qd, Y);
            model_base_params(m, theta, thb);
            model_base_regressor(m, q, qd, qdd, qd, Y);
            model_energy(m, q, qd, &T, &P);
            for (size_t f = 0; f < model_frame_count(m); ++f) {
                model_fk(m, q, (int)f, p, R);
                model_jacobian(m, q, (int)f, J);
            }
            model_solve_spd(n, M, tau, 1e-9, q, work, x, &rep);
            (void)model_frame_index(m, "tool");
        }
        const long allocs = stop_counting();
        print_message("%-16s n=%zu np=%zu nb=%zu: %ld heap calls in 100 rounds of every model function\n", *name,
                      n, np, nb, allocs);
        if (allocs != 0) fail_msg("%s: %ld heap calls after build", *name, allocs);
        model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hooks_count),
        cmocka_unit_test(test_no_model_function_allocates),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
