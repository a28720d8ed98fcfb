/* Tests of firmware/estimator.c: the filtered derivative (4.5.7) is unbiased on a ramp, and
 * its noise reduction against raw differencing matches the filter's noise gain: for white
 * noise on the raw derivative the RMS ratio is sqrt((1-nu)/(1+nu)); for white *position*
 * noise (a dithered quantised encoder) the raw derivative's noise is differenced, and the
 * ratio is (1-nu)/sqrt(1+nu) (derivation in test_noise_reduction_quantised_ramp). The
 * "drive" estimator passes the drive's velocity through. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "estimator.h"

/* ------------------------------------------------------------------------------------------ */
/* Fixture                                                                                    */

#define DT_S 1e-3
#define ENC_RAD (2.0 * M_PI / 16384.0)     /* a 14-bit encoder quantum */

static const estimator_ops *fd(void)
{
    const estimator_ops *e = estimator_find("filtered_derivative");
    if (e == NULL) fail_msg("no 'filtered_derivative' estimator");
    return e;
}

static uint64_t g_rng = 0x9E3779B97F4A7C15ull;
static double uniform(void)                  /* [-0.5, 0.5), xorshift64* */
{
    g_rng ^= g_rng >> 12; g_rng ^= g_rng << 25; g_rng ^= g_rng >> 27;
    return (double)((g_rng * 2685821657736338717ull) >> 11) * 0x1.0p-53 - 0.5;
}

typedef struct { double rms_raw, rms_filt; } rms_pair;

/* Runs the estimator over positions q(k) from gen; RMS errors of raw differencing and of the
 * estimate against the true slope, skipping the first `skip` samples (filter start-up). */
static rms_pair run(double nu, double slope, int n, int skip, double (*gen)(int k, double slope))
{
    const estimator_ops *e = fd();
    est_cfg c = { nu };
    est_state s;
    memset(&s, 0, sizeof s);
    double q_prev = gen(0, slope), s_raw = 0.0, s_filt = 0.0;
    (void)e->step(&c, &s, q_prev, NAN, DT_S);
    int m = 0;
    for (int k = 1; k < n; k++) {
        const double q = gen(k, slope);
        const double v = e->step(&c, &s, q, NAN, DT_S);
        const double raw = (q - q_prev) / DT_S;
        q_prev = q;
        if (k < skip) continue;
        s_raw += (raw - slope) * (raw - slope);
        s_filt += (v - slope) * (v - slope);
        m++;
    }
    return (rms_pair){ sqrt(s_raw / m), sqrt(s_filt / m) };
}

static double gen_quantised(int k, double slope) { return ENC_RAD * round(slope * k * DT_S / ENC_RAD); }
static double gen_dithered(int k, double slope) { return ENC_RAD * round(slope * k * DT_S / ENC_RAD + uniform()); }
/* a random walk whose increments are (slope + white noise) dt: white noise on the raw derivative */
static double g_walk_q;
static double gen_walk(int k, double slope)
{
    if (k == 0) g_walk_q = 0.0;
    else g_walk_q += (slope + 0.5 * uniform()) * DT_S;
    return g_walk_q;
}

/* ------------------------------------------------------------------------------------------ */
/* Tests                                                                                       */

static void test_ramp_unbiased(void **state)
{
    (void)state;
    const double nus[] = { 0.0, 0.5, 0.8, 0.95, 0.99 };
    const double slope = 0.7;                       /* rad/s */
    for (size_t i = 0; i < sizeof nus / sizeof nus[0]; i++) {
        est_cfg c = { nus[i] };
        est_state s;
        memset(&s, 0, sizeof s);
        const estimator_ops *e = fd();
        double v = 0.0;
        /* enough steps for nu^k to vanish: 0.99^5000 = 1.5e-22 */
        for (int k = 0; k <= 5000; k++) v = e->step(&c, &s, 0.3 + slope * (double)k * DT_S, NAN, DT_S);
        printf("nu %.2f: estimate %.15f rad/s for a %.1f rad/s ramp\n", nus[i], v, slope);
        if (fabs(v - slope) > 1e-9)
            fail_msg("nu %.2f: estimate %.12g rad/s, ramp slope %.12g rad/s (bias %.3g; the book's form would read %.6g)",
                     nus[i], v, slope, v - slope, slope / (1.0 - nus[i]));
    }
    /* first step after reset: no jump from a stale previous position */
    est_cfg c = { 0.8 };
    est_state s;
    estimator_reset(&s, 1.0);
    const double v = fd()->step(&c, &s, 1.0 + 1e-3 * 0.7, NAN, DT_S);
    if (fabs(v - 0.2 * 0.7) > 1e-12) fail_msg("first step after reset %.12g, expected (1-nu) * 0.7 = 0.14", v);
}

static void test_noise_reduction_white_rate_noise(void **state)
{
    (void)state;
    const double nus[] = { 0.5, 0.8, 0.9 };
    for (size_t i = 0; i < 3; i++) {
        const double nu = nus[i];
        const rms_pair r = run(nu, 0.7, 200000, 1000, gen_walk);
        const double ratio = r.rms_filt / r.rms_raw, want = sqrt((1.0 - nu) / (1.0 + nu));
        printf("white rate noise, nu %.1f: RMS raw %.4g, filtered %.4g rad/s, ratio %.4f, sqrt((1-nu)/(1+nu)) %.4f\n",
               nu, r.rms_raw, r.rms_filt, ratio, want);
        if (fabs(ratio / want - 1.0) > 0.03)
            fail_msg("nu %.1f: RMS ratio %.4f differs from sqrt((1-nu)/(1+nu)) = %.4f by more than 3 %%", nu, ratio, want);
    }
}

static void test_noise_reduction_quantised_ramp(void **state)
{
    (void)state;
    /* Position noise n_k white (variance s^2): raw = (n_k - n_{k-1})/T has variance 2 s^2/T^2.
     * The filter (1-nu)/(1 - nu z^-1) after (1 - z^-1) has impulse response h_0 = 1,
     * h_k = -(1-nu) nu^(k-1): sum h^2 = 1 + (1-nu)^2/(1-nu^2) = 2/(1+nu); times (1-nu)^2.
     * Variance ratio (1-nu)^2/(1+nu), RMS ratio (1-nu)/sqrt(1+nu): 0.149 at nu = 0.8. */
    const double nus[] = { 0.5, 0.8, 0.9 };
    for (size_t i = 0; i < 3; i++) {
        const double nu = nus[i];
        const double want = (1.0 - nu) / sqrt(1.0 + nu), white = sqrt((1.0 - nu) / (1.0 + nu));
        /* dithered encoder: white quantisation error */
        rms_pair r = run(nu, 0.7, 200000, 1000, gen_dithered);
        double ratio = r.rms_filt / r.rms_raw;
        printf("dithered quantised ramp, nu %.1f: RMS raw %.4g, filtered %.4g rad/s, ratio %.4f, (1-nu)/sqrt(1+nu) %.4f\n",
               nu, r.rms_raw, r.rms_filt, ratio, want);
        if (fabs(ratio / want - 1.0) > 0.03)
            fail_msg("nu %.1f: RMS ratio %.4f differs from (1-nu)/sqrt(1+nu) = %.4f by more than 3 %%", nu, ratio, want);
        /* plain quantised ramps: the error sequence is deterministic (not white), the ratio
         * depends on the slope; it stays near the same value and well below the white-noise one */
        const double slopes[] = { 0.7, 3.3, 50.0, 137.1 };
        for (size_t k = 0; k < 4; k++) {
            r = run(nu, slopes[k], 100000, 1000, gen_quantised);
            ratio = r.rms_filt / r.rms_raw;
            printf("  plain quantised ramp %.1f rad/s: ratio %.4f\n", slopes[k], ratio);
            if (!(ratio > 0.6 * want && ratio < 1.3 * want && ratio < white))
                fail_msg("nu %.1f, ramp %.1f rad/s: RMS ratio %.4f outside [0.6, 1.3] x %.4f", nu, slopes[k], ratio, want);
        }
    }
}

static void test_drive_estimator(void **state)
{
    (void)state;
    const estimator_ops *e = estimator_find("drive");
    if (e == NULL) fail_msg("no 'drive' estimator");
    est_cfg c = { 0.8 };
    est_state s;
    memset(&s, 0, sizeof s);
    const double vd[] = { 1.25, -3.5, 0.0, 29.9 };
    for (int k = 0; k < 4; k++) {
        /* positions that would give a very different derivative */
        const double v = e->step(&c, &s, 100.0 * k, vd[k], DT_S);
        if (v != vd[k]) fail_msg("drive estimator returned %g, the drive said %g", v, vd[k]);
    }
    const double v = e->step(&c, &s, 0.0, NAN, DT_S);
    if (v != 0.0) fail_msg("drive estimator with no drive velocity (NaN) returned %g, expected 0", v);
}

static void test_find(void **state)
{
    (void)state;
    const estimator_ops *a = estimator_find("filtered_derivative"), *b = estimator_find("drive");
    assert_non_null(a);
    assert_non_null(b);
    assert_string_equal(a->name, "filtered_derivative");
    assert_string_equal(b->name, "drive");
    assert_non_null(a->what);
    assert_null(estimator_find("kalman"));
    assert_null(estimator_find(""));
    assert_null(estimator_find("Drive"));
    int n = 0;
    for (const estimator_ops *e = estimator_table; e->name; e++) n++;
    if (n != 2) fail_msg("estimator table lists %d entries, expected 2", n);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ramp_unbiased),
        cmocka_unit_test(test_noise_reduction_white_rate_noise),
        cmocka_unit_test(test_noise_reduction_quantised_ramp),
        cmocka_unit_test(test_drive_estimator),
        cmocka_unit_test(test_find),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
