/* Shared fixtures of the model tests: the shipped robots, random states, comparisons. */
#ifndef ARMCTL_TESTS_MODEL_FIXTURES_H
#define ARMCTL_TESTS_MODEL_FIXTURES_H

#include <stddef.h>

#include "model.h"

#ifndef ARMCTL_SRC_DIR
#define ARMCTL_SRC_DIR "."
#endif

extern const char *const fx_robots[];   /* robots/<name>/<name>.urdf relative names, NULL-terminated */
extern const char *const fx_models[];   /* fx_robots plus test fixtures (paths ending in .urdf) */
/* Builds robots/<name>/<name>.urdf (or the fixture path name); friction-free extras if
 * frictionless. Fails the test if refused. */
model *fx_build(const char *name, int frictionless);

typedef struct { unsigned long long s; } fx_rng;
double fx_uniform(fx_rng *r, double lo, double hi);
/* q inside the joint limits (or [-pi, pi] / [-1, 1] m), qd, qdd in [-2, 2]. */
void fx_random_state(const model *m, fx_rng *r, double *q, double *qd, double *qdd);

/* max_i |a_i - b_i| */
double fx_max_abs_diff(size_t n, const double *a, const double *b);
double fx_max_abs(size_t n, const double *a);

#endif
