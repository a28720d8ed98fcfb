/* armctl-model URDF: the robot model as a user inspects it.
 *   armctl-model robots/puma560/puma560.urdf                 joints, masses, capacity used
 *   armctl-model URDF --q 0.1,0.2 [--qd ..] [--qdd ..]        M, G, C qd, N and RNEA tau as JSON
 *   armctl-model URDF --check 1000                           properties on random states, worst
 * Options: --gravity G (m/s^2 along -z, default 9.81), --frictionless (ignore URDF <dynamics>).
 * Joint order: the URDF's chain, depth first from the base (as printed). Exit 0, 1 on a failed
 * check, 2 on bad usage or a refused URDF. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define N ARMCTL_MAX_JOINTS

static void usage(void)
{
    fprintf(stderr, "usage: armctl-model URDF [--q a,b,...] [--qd ...] [--qdd ...] [--check N]\n"
                    "                         [--gravity m_s2] [--frictionless]\n");
    exit(2);
}

static size_t parse_list(const char *s, double *v, size_t max)
{
    size_t n = 0;
    while (*s && n < max) {
        char *end;
        v[n++] = strtod(s, &end);
        if (end == s) { fprintf(stderr, "armctl-model: bad number in '%s'\n", s); exit(2); }
        s = (*end == ',') ? end + 1 : end;
        if (*end && *end != ',') { fprintf(stderr, "armctl-model: bad list near '%s'\n", end); exit(2); }
    }
    return n;
}

static void print_vec(const char *key, size_t n, const double *v, int last)
{
    printf("  \"%s\": [", key);
    for (size_t i = 0; i < n; ++i) printf("%s%.17g", i ? ", " : "", v[i]);
    printf("]%s\n", last ? "" : ",");
}

static void print_mat(const char *key, size_t r, size_t c, const double *A, int last)
{
    printf("  \"%s\": [", key);
    for (size_t i = 0; i < r; ++i) {
        printf("%s[", i ? ",\n        " : "");
        for (size_t j = 0; j < c; ++j) printf("%s%.17g", j ? ", " : "", A[i * c + j]);
        printf("]");
    }
    printf("]%s\n", last ? "" : ",");
}

static unsigned long long rng_s = 0x9e3779b97f4a7c15ULL;
static double uni(double lo, double hi)
{
    rng_s = rng_s * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * (double)(rng_s >> 11) * (1.0 / 9007199254740992.0);
}

static void random_state(const model *m, double *q, double *qd, double *qdd)
{
    for (size_t i = 0; i < model_dof(m); ++i) {
        double lo = model_joint_lower(m, i), hi = model_joint_upper(m, i);
        const int pr = model_joint_is_prismatic(m, i);
        if (!isfinite(lo) || !isfinite(hi)) { lo = pr ? -1 : -M_PI; hi = pr ? 1 : M_PI; }
        q[i] = uni(lo, hi);
        qd[i] = uni(-2, 2);
        qdd[i] = uni(-2, 2);
    }
}

/* Properties of section 3.3 on nstates random states; prints the worst of each. */
static int check(const model *m, long nstates)
{
    const size_t n = model_dof(m), np = model_param_count(m);
    static double Y[N * MODEL_MAX_PARAMS];
    double theta[MODEL_MAX_PARAMS];
    model_params(m, theta);
    double w_sym = 0, w_skew = 0, w_y = 0, w_inv = 0, w_pivot = INFINITY;
    double q_worst[N] = {0};
    long not_pd = 0;
    for (long s = 0; s < nstates; ++s) {
        double q[N], qd[N], qdd[N], M[N * N], C[N * N], work[N * N], tau[N], x[N], Nl[N], rhs[N], t2[N];
        random_state(m, q, qd, qdd);
        model_mass_matrix(m, q, M);
        double Ms = 0;
        for (size_t i = 0; i < n * n; ++i) Ms = fmax(Ms, fabs(M[i]));
        for (size_t i = 0; i < n; ++i)
            for (size_t j = 0; j < i; ++j) w_sym = fmax(w_sym, fabs(M[i * n + j] - M[j * n + i]) / Ms);
        model_pd_report rep;
        model_rnea(m, q, qd, qdd, tau);
        model_nonlinear(m, q, qd, Nl);
        for (size_t i = 0; i < n; ++i) rhs[i] = tau[i] - Nl[i];
        if (model_solve_spd(n, M, rhs, 0.0, q, work, x, &rep) != MODEL_PD_OK) {
            ++not_pd;
        } else {
            model_rnea(m, q, qd, x, t2);
            double ts = 1;
            for (size_t i = 0; i < n; ++i) ts = fmax(ts, fabs(tau[i]));
            for (size_t i = 0; i < n; ++i) w_inv = fmax(w_inv, fabs(t2[i] - tau[i]) / ts);
        }
        if (rep.min_pivot / Ms < w_pivot) { w_pivot = rep.min_pivot / Ms; memcpy(q_worst, q, n * sizeof *q); }
        const double h = 1e-6;
        double qp[N], qm[N], Mp[N * N], Mm[N * N];
        for (size_t i = 0; i < n; ++i) { qp[i] = q[i] + h * qd[i]; qm[i] = q[i] - h * qd[i]; }
        model_mass_matrix(m, qp, Mp);
        model_mass_matrix(m, qm, Mm);
        model_coriolis_matrix(m, q, qd, C);
        for (size_t i = 0; i < n; ++i)
            for (size_t j = 0; j <= i; ++j) {
                const double a = (Mp[i * n + j] - Mm[i * n + j]) / (2 * h) - 2 * C[i * n + j];
                const double b = (Mp[j * n + i] - Mm[j * n + i]) / (2 * h) - 2 * C[j * n + i];
                w_skew = fmax(w_skew, fabs(a + b) / Ms);
            }
        model_regressor(m, q, qd, qd, qdd, Y);
        double ts = 1;
        for (size_t i = 0; i < n; ++i) ts = fmax(ts, fabs(tau[i]));
        for (size_t i = 0; i < n; ++i) {
            double a = 0;
            for (size_t k = 0; k < np; ++k) a += Y[i * np + k] * theta[k];
            w_y = fmax(w_y, fabs(a - tau[i]) / ts);
        }
    }
    const int ok = not_pd == 0 && w_sym < 1e-14 && w_skew < 1e-6 && w_y < 1e-10 && w_inv < 1e-10;
    printf("check on %ld random states (worst, relative to max|M| or max|tau|):\n", nstates);
    printf("  M positive definite        %s (%ld not), smallest pivot/max|M| %.3e at q = [", not_pd ? "NO" : "yes",
           not_pd, w_pivot);
    for (size_t i = 0; i < n; ++i) printf("%s%.4f", i ? ", " : "", q_worst[i]);
    printf("]\n");
    printf("  M symmetric                %.2e\n", w_sym);
    printf("  Mdot - 2C skew (FD)        %.2e\n", w_skew);
    printf("  Y theta - RNEA             %.2e\n", w_y);
    printf("  RNEA(M^-1(tau - N)) - tau  %.2e\n", w_inv);
    printf("%s\n", ok ? "all properties hold" : "FAILED");
    return ok ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc < 2 || argv[1][0] == '-') usage();
    const char *urdf = argv[1];
    double q[N] = {0}, qd[N] = {0}, qdd[N] = {0};
    size_t nq = 0, nqd = 0, nqdd = 0;
    int have_q = 0, frictionless = 0;
    long ncheck = 0;
    double g = 9.81;
    for (int i = 2; i < argc; ++i) {
        if (!strcmp(argv[i], "--q") && i + 1 < argc) { nq = parse_list(argv[++i], q, N); have_q = 1; }
        else if (!strcmp(argv[i], "--qd") && i + 1 < argc) nqd = parse_list(argv[++i], qd, N);
        else if (!strcmp(argv[i], "--qdd") && i + 1 < argc) nqdd = parse_list(argv[++i], qdd, N);
        else if (!strcmp(argv[i], "--check") && i + 1 < argc) ncheck = atol(argv[++i]);
        else if (!strcmp(argv[i], "--gravity") && i + 1 < argc) g = atof(argv[++i]);
        else if (!strcmp(argv[i], "--frictionless")) frictionless = 1;
        else usage();
    }
    char err[512];
    model_extras ex;
    memset(&ex, 0, sizeof ex);
    ex.gravity_set = 1;
    ex.gravity_m_s2[2] = -g;
    model *m = model_build(urdf, &ex, err, sizeof err);
    if (!m) { fprintf(stderr, "armctl-model: %s\n", err); return 2; }
    const size_t n = model_dof(m);
    if (frictionless) {
        ex.n_joints = n;
        for (size_t i = 0; i < n; ++i) snprintf(ex.joint[i].name, ARMCTL_NAME_LEN, "%s", model_joint_name(m, i));
        model_free(m);
        m = model_build(urdf, &ex, err, sizeof err);
        if (!m) { fprintf(stderr, "armctl-model: %s\n", err); return 2; }
    }
    if (have_q) {
        if (nq != n || (nqd && nqd != n) || (nqdd && nqdd != n)) {
            fprintf(stderr, "armctl-model: the model has %zu joints; --q has %zu, --qd %zu, --qdd %zu values\n", n, nq,
                    nqd, nqdd);
            return 2;
        }
        double M[N * N], G[N], Nl[N], tau[N], C[N * N], Cqd[N];
        model_mass_matrix(m, q, M);
        model_gravity(m, q, G);
        model_nonlinear(m, q, qd, Nl);
        model_coriolis_matrix(m, q, qd, C);
        model_rnea(m, q, qd, qdd, tau);
        for (size_t i = 0; i < n; ++i) {
            Cqd[i] = 0;
            for (size_t j = 0; j < n; ++j) Cqd[i] += C[i * n + j] * qd[j];
        }
        printf("{\n  \"joints\": [");
        for (size_t i = 0; i < n; ++i) printf("%s\"%s\"", i ? ", " : "", model_joint_name(m, i));
        printf("],\n");
        print_vec("q", n, q, 0);
        print_vec("qd", n, qd, 0);
        print_vec("qdd", n, qdd, 0);
        print_mat("M", n, n, M, 0);
        print_vec("G", n, G, 0);
        print_vec("Cqd", n, Cqd, 0);
        print_vec("N", n, Nl, 0);
        print_vec("tau", n, tau, 1);
        printf("}\n");
    } else if (!ncheck) {
        printf("%s: %zu movable joints (capacity %d), %zu frames (capacity %d), total moving mass %.4g kg\n", urdf, n,
               ARMCTL_MAX_JOINTS, model_frame_count(m), MODEL_MAX_FRAMES, model_total_mass_kg(m));
        printf("  %-3s %-20s %-10s %12s %12s %12s\n", "#", "joint", "type", "lower", "upper", "body kg");
        for (size_t i = 0; i < n; ++i)
            printf("  %-3zu %-20s %-10s %12.4f %12.4f %12.4f\n", i, model_joint_name(m, i),
                   model_joint_is_prismatic(m, i) ? "prismatic" : "revolute", model_joint_lower(m, i),
                   model_joint_upper(m, i), model_body_mass_kg(m, i));
        printf("  inertial parameters %zu (capacity %d), identifiable (base) %zu\n", model_param_count(m),
               MODEL_MAX_PARAMS, model_base_param_count(m));
        printf("  frames:");
        for (size_t k = 0; k < model_frame_count(m); ++k) printf(" %s", model_frame_name(m, k));
        printf("\n");
    }
    int rc = 0;
    if (ncheck > 0) rc = check(m, ncheck);
    model_free(m);
    return rc;
}
