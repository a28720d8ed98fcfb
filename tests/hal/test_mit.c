/* Tests of hal/mit.c: the MIT-mode drive protocol. Expected bytes are derived here from the
 * frame layout in mit.h (big-endian bit fields, [min, max] -> [0, 2^bits - 1] rounded to
 * nearest), never from the code under test. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "mit.h"

/* ------------------------------------------------------------------------------------------ */
/* Fixture                                                                                    */

/* AK80-9-like ranges: p +-12.5 rad, v +-50 rad/s, t +-18 Nm, kp 0..500, kd 0..5 */
static const mit_range R = { 12.5, 50.0, 18.0, 500.0, 5.0 };

typedef struct { const char *name; double lo, hi; unsigned bits; } field;

/* the five command fields in frame order, with their spans from mit.h */
static field cmd_field(int i)
{
    switch (i) {
    case 0: return (field){ "p_des", -R.p_max_rad, R.p_max_rad, 16 };
    case 1: return (field){ "v_des", -R.v_max_rad_s, R.v_max_rad_s, 12 };
    case 2: return (field){ "kp", 0.0, R.kp_max, 12 };
    case 3: return (field){ "kd", 0.0, R.kd_max, 12 };
    default: return (field){ "t_ff", -R.t_max_Nm, R.t_max_Nm, 12 };
    }
}
static double quantum(const field *f) { return (f->hi - f->lo) / (double)((1u << f->bits) - 1u); }

static double *cmd_slot(mit_cmd *c, int i)
{
    switch (i) {
    case 0: return &c->p_des_rad;
    case 1: return &c->v_des_rad_s;
    case 2: return &c->kp_Nm_rad;
    case 3: return &c->kd_Nm_s_rad;
    default: return &c->t_ff_Nm;
    }
}

/* Reference quantiser from the spec (independent of mit_float_to_uint): clamp, map, round. */
static uint32_t ref_code(double x, const field *f)
{
    if (!isfinite(x)) x = 0.0;
    if (x < f->lo) x = f->lo;
    if (x > f->hi) x = f->hi;
    const double top = (double)((1u << f->bits) - 1u);
    return (uint32_t)lround((x - f->lo) / (f->hi - f->lo) * top);
}

/* Reference packer: p16 v12 kp12 kd12 t12 as one 64-bit big-endian word. */
static void ref_pack_cmd(const uint32_t code[5], uint8_t out[8])
{
    const uint64_t w = ((uint64_t)code[0] << 48) | ((uint64_t)code[1] << 36) | ((uint64_t)code[2] << 24) |
                       ((uint64_t)code[3] << 12) | (uint64_t)code[4];
    for (int i = 0; i < 8; i++) out[i] = (uint8_t)(w >> (56 - 8 * i));
}

static void expect_bytes(const uint8_t *got, const uint8_t *want, size_t n, const char *what)
{
    if (memcmp(got, want, n) != 0) {
        char g[64] = "", w[64] = "";
        for (size_t i = 0; i < n; i++) {
            snprintf(g + 3 * i, sizeof g - 3 * i, "%02X ", got[i]);
            snprintf(w + 3 * i, sizeof w - 3 * i, "%02X ", want[i]);
        }
        fail_msg("%s: bytes %s, expected %s", what, g, w);
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: quantisation and round trips                                                       */

/* Every command field at min, max, 0, just outside the range (clamped), NaN and inf (-> 0). */
static void test_cmd_round_trip_edges(void **state)
{
    (void)state;
    for (int i = 0; i < 5; i++) {
        const field f = cmd_field(i);
        const double q = quantum(&f);
        const double in[] = { f.lo, f.hi, 0.0, f.lo - 1e-3, f.hi + 1e-3, f.lo - 1e6, f.hi + 1e6, NAN, INFINITY, -INFINITY };
        const double want[] = { f.lo, f.hi, 0.0, f.lo, f.hi, f.lo, f.hi, 0.0, 0.0, 0.0 };
        for (size_t k = 0; k < sizeof in / sizeof in[0]; k++) {
            /* Fixture: a mid-range command, one field set to the edge value */
            mit_cmd c = { 1.0, -2.0, 100.0, 1.0, 3.0 };
            *cmd_slot(&c, i) = in[k];
            /* Test */
            uint8_t fr[MIT_CMD_LEN];
            mit_encode_cmd(&R, &c, fr);
            mit_cmd d;
            mit_special sp = MIT_SPECIAL_ENTER;
            const int rc = mit_decode_cmd(&R, fr, MIT_CMD_LEN, &d, &sp);
            /* Assert */
            if (rc != MIT_SPECIAL_NONE || sp != MIT_SPECIAL_NONE)
                fail_msg("%s = %g: decoded as special frame %d", f.name, in[k], rc);
            const double got = *cmd_slot(&d, i);
            /* min and max are exact codes (0 and 2^bits-1); 0 lands within half a quantum */
            const double tol = (want[k] == f.lo || want[k] == f.hi) ? 1e-12 : 0.5 * q + 1e-12;
            if (!(fabs(got - want[k]) <= tol))
                fail_msg("%s: encode(%g) decodes to %.9g, expected %.9g +- %.3g", f.name, in[k], got, want[k], tol);
            /* the other fields are untouched by the edge value */
            const mit_cmd ref = { 1.0, -2.0, 100.0, 1.0, 3.0 };
            for (int o = 0; o < 5; o++) {
                if (o == i) continue;
                const field fo = cmd_field(o);
                const double e = fabs(*cmd_slot(&d, o) - *cmd_slot((mit_cmd *)&ref, o));
                if (e > 0.5 * quantum(&fo) + 1e-12)
                    fail_msg("%s = %g disturbed %s by %g", f.name, in[k], fo.name, e);
            }
        }
    }
}

/* Quantisation error <= half a quantum (rounding), over a dense sweep of every field. */
static void test_quantisation_error_half_quantum(void **state)
{
    (void)state;
    for (int i = 0; i < 5; i++) {
        const field f = cmd_field(i);
        const double q = quantum(&f);
        double worst = 0.0;
        const int N = 20011;                              /* not a divisor of the code count */
        for (int k = 0; k <= N; k++) {
            const double x = f.lo + (f.hi - f.lo) * (double)k / (double)N;
            const uint32_t u = mit_float_to_uint(x, f.lo, f.hi, f.bits);
            if (u > (1u << f.bits) - 1u) fail_msg("%s: code %u exceeds %u bits", f.name, u, f.bits);
            const double e = fabs(mit_uint_to_float(u, f.lo, f.hi, f.bits) - x);
            if (e > worst) worst = e;
        }
        printf("%-6s quantum %.6g, worst error %.6g (%.3f quanta)\n", f.name, q, worst, worst / q);
        if (worst > 0.5 * q * (1.0 + 1e-9))
            fail_msg("%s: worst quantisation error %g > half a quantum %g", f.name, worst, 0.5 * q);
        /* and rounding does reach the bound (a truncating quantiser would show ~1 quantum) */
        if (worst < 0.45 * q) fail_msg("%s: worst error %g suspiciously small vs quantum %g", f.name, worst, q);
    }
}

/* The reply fields round-trip the same way; the drive id byte goes through unchanged. */
static void test_reply_round_trip(void **state)
{
    (void)state;
    const field fp = { "p", -R.p_max_rad, R.p_max_rad, 16 }, fv = { "v", -R.v_max_rad_s, R.v_max_rad_s, 12 },
                ft = { "t", -R.t_max_Nm, R.t_max_Nm, 12 };
    const mit_reply cases[] = {
        { 0x00, 0.0, 0.0, 0.0 }, { 0xFF, R.p_max_rad, R.v_max_rad_s, R.t_max_Nm },
        { 0x7F, -R.p_max_rad, -R.v_max_rad_s, -R.t_max_Nm }, { 0x01, 1.234, -7.5, 3.3 },
        { 0x02, 100.0, -100.0, 1e9 }, { 0x03, NAN, INFINITY, -INFINITY },
    };
    const double want[][3] = { { 0, 0, 0 }, { 12.5, 50, 18 }, { -12.5, -50, -18 }, { 1.234, -7.5, 3.3 },
                               { 12.5, -50, 18 }, { 0, 0, 0 } };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        uint8_t fr[MIT_REPLY_LEN];
        mit_encode_reply(&R, &cases[k], fr);
        mit_reply d;
        if (!mit_decode_reply(&R, fr, MIT_REPLY_LEN, &d)) fail_msg("case %zu: 6-byte reply refused", k);
        if (d.drive_id != cases[k].drive_id) fail_msg("case %zu: drive id %u, sent %u", k, d.drive_id, cases[k].drive_id);
        const double got[3] = { d.p_rad, d.v_rad_s, d.t_Nm };
        const field *fs[3] = { &fp, &fv, &ft };
        for (int i = 0; i < 3; i++) {
            const double tol = 0.5 * quantum(fs[i]) + 1e-12;
            if (!(fabs(got[i] - want[k][i]) <= tol))
                fail_msg("reply case %zu field %s: %.9g, expected %.9g +- %.3g", k, fs[i]->name, got[i], want[k][i], tol);
        }
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: bit layout against hand-derived byte vectors                                        */

static void test_cmd_bit_layout(void **state)
{
    (void)state;
    uint8_t fr[MIT_CMD_LEN];
    /* zero command: p = 0 -> 32767.5 rounds to 32768 = 0x8000; v, t = 0 -> 2047.5 -> 0x800;
     * kp, kd = 0 -> 0x000.  p16 v12 kp12 kd12 t12 = 8000 800 000 000 800 */
    const mit_cmd zero = { 0 };
    const uint8_t want_zero[8] = { 0x80, 0x00, 0x80, 0x00, 0x00, 0x00, 0x08, 0x00 };
    mit_encode_cmd(&R, &zero, fr);
    expect_bytes(fr, want_zero, 8, "zero command");

    /* p = +max (FFFF), v = -max (000), kp = max (FFF), kd = 0 (000), t = +max (FFF):
     * FFFF 000 FFF 000 FFF -> FF FF 00 0F FF 00 0F FF */
    const mit_cmd edges = { R.p_max_rad, -R.v_max_rad_s, R.kp_max, 0.0, R.t_max_Nm };
    const uint8_t want_edges[8] = { 0xFF, 0xFF, 0x00, 0x0F, 0xFF, 0x00, 0x0F, 0xFF };
    mit_encode_cmd(&R, &edges, fr);
    expect_bytes(fr, want_edges, 8, "edge command");

    /* a mixed command, codes from the reference quantiser, packed by the reference packer */
    const mit_cmd mixed = { 1.0, -3.25, 123.0, 0.75, -4.5 };
    uint32_t code[5];
    for (int i = 0; i < 5; i++) { const field f = cmd_field(i); code[i] = ref_code(*cmd_slot((mit_cmd *)&mixed, i), &f); }
    /* p: (1 + 12.5)/25 * 65535 = 35388.9 -> 35389 = 0x8A3D (a hand check of the reference) */
    if (code[0] != 0x8A3D) fail_msg("reference quantiser: p code 0x%X, hand value 0x8A3D", code[0]);
    uint8_t want_mixed[8];
    ref_pack_cmd(code, want_mixed);
    mit_encode_cmd(&R, &mixed, fr);
    expect_bytes(fr, want_mixed, 8, "mixed command");
}

static void test_reply_bit_layout(void **state)
{
    (void)state;
    /* id 0x05, p = 0 (0x8000), v = +max (0xFFF), t = -max (0x000): 05 80 00 FF F0 00 */
    const mit_reply rep = { 0x05, 0.0, R.v_max_rad_s, -R.t_max_Nm };
    const uint8_t want[6] = { 0x05, 0x80, 0x00, 0xFF, 0xF0, 0x00 };
    uint8_t fr[MIT_REPLY_LEN];
    mit_encode_reply(&R, &rep, fr);
    expect_bytes(fr, want, 6, "reply");

    /* decode a hand-built frame: p code 0x4000, v code 0x123, t code 0xABC */
    const uint8_t in[6] = { 0x42, 0x40, 0x00, 0x12, 0x3A, 0xBC };
    mit_reply d;
    assert_true(mit_decode_reply(&R, in, 6, &d));
    const double p = 16384.0 * 25.0 / 65535.0 - 12.5, v = 291.0 * 100.0 / 4095.0 - 50.0, t = 2748.0 * 36.0 / 4095.0 - 18.0;
    if (d.drive_id != 0x42 || fabs(d.p_rad - p) > 1e-12 || fabs(d.v_rad_s - v) > 1e-12 || fabs(d.t_Nm - t) > 1e-12)
        fail_msg("decoded id 0x%02X p %.9g v %.9g t %.9g, expected 0x42 %.9g %.9g %.9g", d.drive_id, d.p_rad,
                 d.v_rad_s, d.t_Nm, p, v, t);
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: special frames and lengths                                                          */

static void test_special_frames(void **state)
{
    (void)state;
    const struct { mit_special s; uint8_t last; } sp[] = {
        { MIT_SPECIAL_ENTER, 0xFC }, { MIT_SPECIAL_EXIT, 0xFD }, { MIT_SPECIAL_ZERO, 0xFE } };
    for (size_t k = 0; k < 3; k++) {
        uint8_t fr[MIT_CMD_LEN];
        mit_encode_special(sp[k].s, fr);
        const uint8_t want[8] = { 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, sp[k].last };
        expect_bytes(fr, want, 8, "special frame");
        mit_cmd c = { 0 };
        mit_special got = MIT_SPECIAL_NONE;
        const int rc = mit_decode_cmd(&R, fr, MIT_CMD_LEN, &c, &got);
        if (rc != (int)sp[k].s || got != sp[k].s)
            fail_msg("special 0x%02X decoded as rc %d kind %d, expected %d", sp[k].last, rc, got, sp[k].s);
    }
    /* not special: last byte FB or FF, or one of the first seven bytes not FF */
    const uint8_t not1[8] = { 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFB };
    const uint8_t not2[8] = { 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF };
    const uint8_t not3[8] = { 0xFF, 0xFF, 0xFF, 0xFE, 0xFF, 0xFF, 0xFF, 0xFC };
    const uint8_t *nots[3] = { not1, not2, not3 };
    for (int k = 0; k < 3; k++) {
        mit_cmd c;
        mit_special got = MIT_SPECIAL_ENTER;
        const int rc = mit_decode_cmd(&R, nots[k], MIT_CMD_LEN, &c, &got);
        if (rc != MIT_SPECIAL_NONE || got != MIT_SPECIAL_NONE)
            fail_msg("frame %d is an ordinary command but decoded as special %d", k, rc);
    }
    /* an all-ones frame is the all-max command */
    mit_cmd c;
    mit_special got;
    mit_decode_cmd(&R, not2, MIT_CMD_LEN, &c, &got);
    if (c.p_des_rad != R.p_max_rad || c.t_ff_Nm != R.t_max_Nm || c.kp_Nm_rad != R.kp_max)
        fail_msg("FF..FF decodes to p %g t %g kp %g, expected the maxima", c.p_des_rad, c.t_ff_Nm, c.kp_Nm_rad);
}

static void test_wrong_lengths_rejected(void **state)
{
    (void)state;
    const uint8_t buf[8] = { 1, 2, 3, 4, 5, 6, 7, 8 };
    mit_reply r;
    const uint8_t bad_reply[] = { 0, 5, 7, 8 };
    for (size_t k = 0; k < sizeof bad_reply; k++) {
        if (mit_decode_reply(&R, buf, bad_reply[k], &r)) fail_msg("decode_reply accepted %u bytes", bad_reply[k]);
    }
    mit_cmd c;
    mit_special s;
    const uint8_t bad_cmd[] = { 0, 6, 7 };
    for (size_t k = 0; k < sizeof bad_cmd; k++) {
        const int rc = mit_decode_cmd(&R, buf, bad_cmd[k], &c, &s);
        if (rc != -1) fail_msg("decode_cmd with %u bytes returned %d, expected -1", bad_cmd[k], rc);
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: the drive's torque law and range validation                                         */

static void test_drive_torque_law(void **state)
{
    (void)state;
    /* tau = kp (p_des - p) + kd (v_des - v) + t_ff: 10 (1 - 0.5) + 0.5 (2 - 4) + 1.5 = 5.5 Nm */
    const mit_cmd c = { 1.0, 2.0, 10.0, 0.5, 1.5 };
    double tau = mit_drive_torque(&R, &c, 0.5, 4.0);
    if (fabs(tau - 5.5) > 1e-12) fail_msg("tau %g Nm, expected 5.5 Nm", tau);
    /* clamp at +-t_max: 100 * 1 = 100 Nm -> 18 Nm, and -100 -> -18 */
    const mit_cmd big = { 1.0, 0.0, 100.0, 0.0, 0.0 };
    tau = mit_drive_torque(&R, &big, 0.0, 0.0);
    if (tau != R.t_max_Nm) fail_msg("tau %g Nm, expected the clamp %g Nm", tau, R.t_max_Nm);
    tau = mit_drive_torque(&R, &big, 2.0, 0.0);
    if (tau != -R.t_max_Nm) fail_msg("tau %g Nm, expected the clamp %g Nm", tau, -R.t_max_Nm);
    /* just inside the clamp passes through */
    const mit_cmd ff = { 0.0, 0.0, 0.0, 0.0, 17.999 };
    tau = mit_drive_torque(&R, &ff, 3.0, -3.0);
    if (fabs(tau - 17.999) > 1e-12) fail_msg("tau %g Nm, expected 17.999 Nm", tau);
    /* a non-finite input gives no torque */
    tau = mit_drive_torque(&R, &c, NAN, 0.0);
    if (tau != 0.0) fail_msg("tau with NaN position %g Nm, expected 0", tau);
}

static void test_range_valid(void **state)
{
    (void)state;
    assert_true(mit_range_valid(&R));
    const double bad[] = { 0.0, -1.0, NAN, INFINITY };
    for (int i = 0; i < 5; i++) {
        for (size_t k = 0; k < 4; k++) {
            mit_range r = R;
            double *f = i == 0 ? &r.p_max_rad : i == 1 ? &r.v_max_rad_s : i == 2 ? &r.t_max_Nm : i == 3 ? &r.kp_max : &r.kd_max;
            *f = bad[k];
            if (mit_range_valid(&r)) fail_msg("range with field %d = %g accepted", i, bad[k]);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cmd_round_trip_edges),
        cmocka_unit_test(test_quantisation_error_half_quantum),
        cmocka_unit_test(test_reply_round_trip),
        cmocka_unit_test(test_cmd_bit_layout),
        cmocka_unit_test(test_reply_bit_layout),
        cmocka_unit_test(test_special_frames),
        cmocka_unit_test(test_wrong_lengths_rejected),
        cmocka_unit_test(test_drive_torque_law),
        cmocka_unit_test(test_range_valid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
