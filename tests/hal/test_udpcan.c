/* Tests of hal/udpcan_codec.c: the python-can udp_multicast wire format. The reference is
 * libmsgpack-c (an independent msgpack implementation): our datagrams must unpack there to
 * exactly the 11 keys python-can's pack_message writes, and maps packed there (other integer
 * widths, str8 keys, float32 timestamps, unknown keys, any order) must decode with ours.
 * Malformed input must be refused without reading out of bounds (ASan watches). */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <msgpack.h>

#include "udpcan_codec.h"

/* ------------------------------------------------------------------------------------------ */
/* Fixture                                                                                    */

static bus_frame mkframe(uint32_t id, bool ext, bool fd, uint8_t len, uint8_t seed)
{
    bus_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.extended = ext;
    f.fd = fd;
    f.len = len;
    for (uint8_t i = 0; i < len; i++) f.data[i] = (uint8_t)(seed + 37u * i);
    return f;
}

static void expect_same_frame(const bus_frame *a, const bus_frame *b, const char *what)
{
    if (a->id != b->id || a->len != b->len || a->extended != b->extended || a->fd != b->fd ||
        a->error != b->error || memcmp(a->data, b->data, a->len) != 0)
        fail_msg("%s: decoded id 0x%X len %u ext %d fd %d err %d, sent id 0x%X len %u ext %d fd %d err %d", what,
                 b->id, b->len, b->extended, b->fd, b->error, a->id, a->len, a->extended, a->fd, a->error);
}

/* A heap-free sbuffer wrapper: pack into msgpack's sbuffer, hand out bytes. */
typedef struct { msgpack_sbuffer sb; msgpack_packer pk; } mp;
static void mp_init(mp *m) { msgpack_sbuffer_init(&m->sb); msgpack_packer_init(&m->pk, &m->sb, msgpack_sbuffer_write); }
static void mp_free(mp *m) { msgpack_sbuffer_destroy(&m->sb); }
static void mp_key(mp *m, const char *k)            /* fixstr key */
{
    msgpack_pack_str(&m->pk, strlen(k));
    msgpack_pack_str_body(&m->pk, k, strlen(k));
}
static void mp_key_str8(mp *m, const char *k)       /* the same key as str8 (0xd9 len ...) */
{
    const uint8_t hdr[2] = { 0xd9, (uint8_t)strlen(k) };
    msgpack_sbuffer_write(&m->sb, (const char *)hdr, 2);
    msgpack_sbuffer_write(&m->sb, k, strlen(k));
}
static void mp_bin(mp *m, const uint8_t *d, size_t n)
{
    msgpack_pack_bin(&m->pk, n);
    msgpack_pack_bin_body(&m->pk, d, n);
}

static int decode(const void *buf, size_t n, bus_frame *f, double *ts, const char **why)
{
    /* decode from an exact-size heap copy so ASan catches any read past the end */
    uint8_t *copy = malloc(n ? n : 1);
    assert_non_null(copy);
    memcpy(copy, buf, n);
    *why = NULL;
    const int rc = udpcan_decode(copy, n, f, ts, why);
    free(copy);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: round trip                                                                           */

static void test_round_trip(void **state)
{
    (void)state;
    const bus_frame cases[] = {
        mkframe(0x001, false, false, 8, 1), mkframe(0x7FF, false, false, 0, 2),
        mkframe(0x101, false, false, 6, 3), mkframe(0x1ABCDEF0, true, false, 3, 4),
        mkframe(0x1FFFFFFF, true, false, 8, 5), mkframe(0x000, true, false, 1, 6),
        mkframe(0x123, false, true, 64, 7), mkframe(0x18DAF110, true, true, 64, 8),
        mkframe(0x080, false, true, 12, 9), mkframe(0x7F, false, false, 8, 10),   /* fixint ID */
        mkframe(0xFF, false, false, 8, 11), mkframe(0xFFFF, true, false, 8, 12),  /* uint8/16 edges */
        mkframe(0x10000, true, false, 8, 13),
    };
    const double ts_in[] = { 0.0, 1765700000.123456789, 1e-9, 12345.5 };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        uint8_t buf[UDPCAN_MAX_DATAGRAM];
        const double ts = ts_in[k % 4];
        const size_t n = udpcan_encode(&cases[k], ts, buf, sizeof buf);
        if (n == 0) fail_msg("case %zu: encode failed", k);
        bus_frame f;
        double ts_out = -1.0;
        const char *why;
        if (decode(buf, n, &f, &ts_out, &why) != 0) fail_msg("case %zu: own encoding refused: %s", k, why);
        expect_same_frame(&cases[k], &f, "round trip");
        if (ts_out != ts) fail_msg("case %zu: timestamp %.17g, sent %.17g (float64 must be exact)", k, ts_out, ts);
    }
    /* an FD frame of 64 bytes fits in well under the datagram maximum, and a short buffer is refused */
    const bus_frame big = mkframe(0x1FFFFFFF, true, true, 64, 1);
    uint8_t buf[UDPCAN_MAX_DATAGRAM];
    const size_t n = udpcan_encode(&big, 1.0, buf, sizeof buf);
    printf("64-byte FD frame with 29-bit ID: %zu bytes\n", n);
    if (n == 0 || n > 300) fail_msg("64-byte FD frame encodes to %zu bytes", n);
    for (size_t cap = 0; cap < n; cap += 7) {
        if (udpcan_encode(&big, 1.0, buf, cap) != 0) fail_msg("encode into %zu of %zu bytes did not fail", cap, n);
    }
    if (udpcan_encode(&big, 1.0, buf, n) != n) fail_msg("encode into exactly %zu bytes failed", n);
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: against libmsgpack-c                                                                */

static const msgpack_object *map_get(const msgpack_object *m, const char *key)
{
    for (uint32_t i = 0; i < m->via.map.size; i++) {
        const msgpack_object *k = &m->via.map.ptr[i].key;
        if (k->type == MSGPACK_OBJECT_STR && k->via.str.size == strlen(key) &&
            memcmp(k->via.str.ptr, key, k->via.str.size) == 0)
            return &m->via.map.ptr[i].val;
    }
    return NULL;
}

static void expect_bool(const msgpack_object *m, const char *key, bool want)
{
    const msgpack_object *v = map_get(m, key);
    if (v == NULL) fail_msg("key '%s' missing", key);
    if (v->type != MSGPACK_OBJECT_BOOLEAN) fail_msg("key '%s' has msgpack type %d, python-can writes a bool", key, v->type);
    if (v->via.boolean != want) fail_msg("key '%s' = %d, expected %d", key, v->via.boolean, want);
}
static void expect_uint(const msgpack_object *m, const char *key, uint64_t want)
{
    const msgpack_object *v = map_get(m, key);
    if (v == NULL) fail_msg("key '%s' missing", key);
    if (v->type != MSGPACK_OBJECT_POSITIVE_INTEGER) fail_msg("key '%s' has msgpack type %d, expected an integer", key, v->type);
    if (v->via.u64 != want) fail_msg("key '%s' = %llu, expected %llu", key, (unsigned long long)v->via.u64, (unsigned long long)want);
}

static void test_our_encoding_unpacks_in_libmsgpack(void **state)
{
    (void)state;
    const bus_frame cases[] = { mkframe(0x101, false, false, 6, 3), mkframe(0x1ABCDEF0, true, false, 8, 4),
                                mkframe(0x7E5, false, true, 64, 9), mkframe(0x02, false, false, 0, 0) };
    const char *keys[11] = { "timestamp", "arbitration_id", "is_extended_id", "is_remote_frame", "is_error_frame",
                             "channel", "dlc", "data", "is_fd", "bitrate_switch", "error_state_indicator" };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        uint8_t buf[UDPCAN_MAX_DATAGRAM];
        const double ts = 1765700000.25 + (double)k;
        const size_t n = udpcan_encode(&cases[k], ts, buf, sizeof buf);
        msgpack_unpacked u;
        msgpack_unpacked_init(&u);
        size_t off = 0;
        const msgpack_unpack_return rc = msgpack_unpack_next(&u, (const char *)buf, n, &off);
        if (rc != MSGPACK_UNPACK_SUCCESS) fail_msg("case %zu: libmsgpack cannot unpack our datagram (%d)", k, rc);
        if (off != n) fail_msg("case %zu: libmsgpack used %zu of %zu bytes", k, off, n);
        const msgpack_object *m = &u.data;
        if (m->type != MSGPACK_OBJECT_MAP || m->via.map.size != 11)
            fail_msg("case %zu: top level type %d size %u, expected a map of 11", k, m->type, m->via.map.size);
        /* the keys in python-can's order (a dict literal keeps insertion order) */
        for (int i = 0; i < 11; i++) {
            const msgpack_object *key = &m->via.map.ptr[i].key;
            if (key->type != MSGPACK_OBJECT_STR || key->via.str.size != strlen(keys[i]) ||
                memcmp(key->via.str.ptr, keys[i], key->via.str.size) != 0)
                fail_msg("case %zu: key %d is not '%s'", k, i, keys[i]);
        }
        const msgpack_object *t = map_get(m, "timestamp");
        if (t->type != MSGPACK_OBJECT_FLOAT64 || t->via.f64 != ts)
            fail_msg("case %zu: timestamp type %d value %.17g, expected float64 %.17g", k, t->type, t->via.f64, ts);
        expect_uint(m, "arbitration_id", cases[k].id);
        expect_bool(m, "is_extended_id", cases[k].extended);
        expect_bool(m, "is_remote_frame", false);
        expect_bool(m, "is_error_frame", false);
        if (map_get(m, "channel")->type != MSGPACK_OBJECT_NIL) fail_msg("case %zu: channel is not nil", k);
        expect_uint(m, "dlc", cases[k].len);
        const msgpack_object *d = map_get(m, "data");
        if (d->type != MSGPACK_OBJECT_BIN) fail_msg("case %zu: data type %d, python-can (use_bin_type) writes bin", k, d->type);
        if (d->via.bin.size != cases[k].len || memcmp(d->via.bin.ptr, cases[k].data, cases[k].len) != 0)
            fail_msg("case %zu: data differs (%u bytes, sent %u)", k, d->via.bin.size, cases[k].len);
        expect_bool(m, "is_fd", cases[k].fd);
        expect_bool(m, "bitrate_switch", false);
        expect_bool(m, "error_state_indicator", false);
        msgpack_unpacked_destroy(&u);

        /* byte-exact against libmsgpack packing the same dict the way python msgpack does
         * (shortest forms; float64 for a Python float; bin for bytes) */
        mp ref;
        mp_init(&ref);
        msgpack_pack_map(&ref.pk, 11);
        mp_key(&ref, "timestamp"); msgpack_pack_double(&ref.pk, ts);
        mp_key(&ref, "arbitration_id"); msgpack_pack_uint32(&ref.pk, cases[k].id);
        mp_key(&ref, "is_extended_id"); if (cases[k].extended) msgpack_pack_true(&ref.pk); else msgpack_pack_false(&ref.pk);
        mp_key(&ref, "is_remote_frame"); msgpack_pack_false(&ref.pk);
        mp_key(&ref, "is_error_frame"); msgpack_pack_false(&ref.pk);
        mp_key(&ref, "channel"); msgpack_pack_nil(&ref.pk);
        mp_key(&ref, "dlc"); msgpack_pack_uint8(&ref.pk, cases[k].len);
        mp_key(&ref, "data"); mp_bin(&ref, cases[k].data, cases[k].len);
        mp_key(&ref, "is_fd"); if (cases[k].fd) msgpack_pack_true(&ref.pk); else msgpack_pack_false(&ref.pk);
        mp_key(&ref, "bitrate_switch"); msgpack_pack_false(&ref.pk);
        mp_key(&ref, "error_state_indicator"); msgpack_pack_false(&ref.pk);
        if (ref.sb.size != n || memcmp(ref.sb.data, buf, n) != 0) {
            size_t at = 0;
            while (at < n && at < ref.sb.size && (uint8_t)ref.sb.data[at] == buf[at]) at++;
            fail_msg("case %zu: %zu bytes vs libmsgpack's %zu, first difference at byte %zu", k, n, ref.sb.size, at);
        }
        mp_free(&ref);
    }
}

static void test_libmsgpack_maps_decode(void **state)
{
    (void)state;
    const uint8_t data[5] = { 0xDE, 0xAD, 0xBE, 0xEF, 0x01 };
    /* shuffled keys, fixed-width ints (uint16 ID, uint64 dlc), str8 keys, a float32 timestamp,
     * unknown keys holding nested containers, channel as a string */
    mp m;
    mp_init(&m);
    msgpack_pack_map(&m.pk, 14);
    mp_key(&m, "unknown_nested");
    msgpack_pack_array(&m.pk, 3);
    msgpack_pack_int(&m.pk, -5);
    msgpack_pack_map(&m.pk, 1); mp_key(&m, "x"); msgpack_pack_double(&m.pk, 2.5);
    mp_key(&m, "deep"); 
    mp_key_str8(&m, "data"); mp_bin(&m, data, 5);
    mp_key(&m, "is_fd"); msgpack_pack_false(&m.pk);
    mp_key_str8(&m, "arbitration_id"); msgpack_pack_fix_uint16(&m.pk, 0x123);
    mp_key(&m, "channel"); mp_key(&m, "vcan0");
    mp_key(&m, "dlc"); msgpack_pack_fix_uint64(&m.pk, 5);
    mp_key(&m, "timestamp"); msgpack_pack_float(&m.pk, 1.5f);
    mp_key(&m, "is_extended_id"); msgpack_pack_false(&m.pk);
    mp_key(&m, "is_error_frame"); msgpack_pack_false(&m.pk);
    mp_key(&m, "is_remote_frame"); msgpack_pack_false(&m.pk);
    mp_key(&m, "bitrate_switch"); msgpack_pack_true(&m.pk);
    mp_key(&m, "error_state_indicator"); msgpack_pack_false(&m.pk);
    mp_key(&m, "extra_bin"); mp_bin(&m, data, 3);
    mp_key(&m, "extra_neg"); msgpack_pack_fix_int32(&m.pk, -70000);
    bus_frame f;
    double ts;
    const char *why;
    if (decode(m.sb.data, m.sb.size, &f, &ts, &why) != 0) fail_msg("libmsgpack map refused: %s", why);
    if (f.id != 0x123 || f.len != 5 || f.extended || f.fd || memcmp(f.data, data, 5) != 0)
        fail_msg("decoded id 0x%X len %u ext %d fd %d", f.id, f.len, f.extended, f.fd);
    if (ts != 1.5) fail_msg("float32 timestamp decoded as %.17g, expected 1.5", ts);
    mp_free(&m);

    /* extended ID as uint32 (0xce) and as a positive int64 (0xd3), FD with 64 bytes */
    uint8_t d64[64];
    for (int i = 0; i < 64; i++) d64[i] = (uint8_t)(255 - i);
    for (int form = 0; form < 2; form++) {
        mp_init(&m);
        msgpack_pack_map(&m.pk, 5);
        mp_key(&m, "is_fd"); msgpack_pack_true(&m.pk);
        mp_key(&m, "data"); mp_bin(&m, d64, 64);
        mp_key(&m, "arbitration_id");
        if (form == 0) msgpack_pack_fix_uint32(&m.pk, 0x1ABCDEF0); else msgpack_pack_fix_int64(&m.pk, 0x1ABCDEF0);
        mp_key(&m, "is_extended_id"); msgpack_pack_true(&m.pk);
        mp_key(&m, "timestamp"); msgpack_pack_fix_uint32(&m.pk, 7);        /* an integer timestamp */
        if (decode(m.sb.data, m.sb.size, &f, &ts, &why) != 0) fail_msg("form %d refused: %s", form, why);
        if (f.id != 0x1ABCDEF0 || !f.extended || !f.fd || f.len != 64 || memcmp(f.data, d64, 64) != 0 || ts != 7.0)
            fail_msg("form %d: id 0x%X ext %d fd %d len %u ts %g", form, f.id, f.extended, f.fd, f.len, ts);
        mp_free(&m);
    }
}

/* Byte-exact against python-can itself: its pack_message (msgpack.packb of the dict) for the
 * same frames and timestamp, run through the project's venv. */
static void test_bytes_equal_python_can(void **state)
{
    (void)state;
    const char *py = ARMCTL_SRC_DIR "/.venv/bin/python";
    const bus_frame cases[3] = { mkframe(0x101, false, false, 6, 3), mkframe(0x1ABCDEF0, true, false, 8, 4),
                                 mkframe(0x123, false, true, 64, 9) };
    const double ts = 1765700000.25;
    for (int k = 0; k < 3; k++) {
        char hex[2 * 64 + 1] = "";
        for (int i = 0; i < cases[k].len; i++) snprintf(hex + 2 * i, 3, "%02x", cases[k].data[i]);
        char cmd[1024];
        snprintf(cmd, sizeof cmd,
                 "'%s' -c \"import can; from can.interfaces.udp_multicast.utils import pack_message; "
                 "m = can.Message(timestamp=%.17g, arbitration_id=%u, is_extended_id=%s, is_fd=%s, "
                 "data=bytes.fromhex('%s')); print(pack_message(m).hex())\"",
                 py, ts, cases[k].id, cases[k].extended ? "True" : "False", cases[k].fd ? "True" : "False", hex);
        FILE *p = popen(cmd, "r");
        if (p == NULL) fail_msg("cannot run %s", py);
        char out[1024] = "";
        const bool got = fgets(out, sizeof out, p) != NULL;
        const int st = pclose(p);
        if (!got || st != 0) fail_msg("python-can failed (status %d): %s", st, cmd);
        out[strcspn(out, "\n")] = '\0';
        uint8_t buf[UDPCAN_MAX_DATAGRAM];
        const size_t n = udpcan_encode(&cases[k], ts, buf, sizeof buf);
        char ours[2 * UDPCAN_MAX_DATAGRAM + 1] = "";
        for (size_t i = 0; i < n; i++) snprintf(ours + 2 * i, 3, "%02x", buf[i]);
        if (strcmp(ours, out) != 0) fail_msg("frame %d: ours %s\npython-can %s", k, ours, out);
        printf("frame %d: %zu bytes, identical to python-can's pack_message\n", k, n);
    }
}

/* The wider container forms: map16 (more than 15 keys), str16 key, bin16 data, and an
 * unknown key holding an array16 and a map16. */
static void test_wide_forms_decode(void **state)
{
    (void)state;
    mp m;
    mp_init(&m);
    msgpack_pack_map(&m.pk, 20);                  /* > 15 entries: libmsgpack writes map16 */
    for (int i = 0; i < 16; i++) {
        char k[16];
        snprintf(k, sizeof k, "pad%02d", i);
        mp_key(&m, k);
        if (i == 3) { msgpack_pack_array(&m.pk, 17); for (int e = 0; e < 17; e++) msgpack_pack_nil(&m.pk); }
        else if (i == 4) { msgpack_pack_map(&m.pk, 16); for (int e = 0; e < 16; e++) { msgpack_pack_int(&m.pk, e); msgpack_pack_int(&m.pk, -e); } }
        else msgpack_pack_int(&m.pk, i * 1000);
    }
    const uint8_t h16[3] = { 0xda, 0x00, 0x0e };             /* str16 "arbitration_id" */
    msgpack_sbuffer_write(&m.sb, (const char *)h16, 3);
    msgpack_sbuffer_write(&m.sb, "arbitration_id", 14);
    msgpack_pack_uint16(&m.pk, 0x7FF);
    mp_key(&m, "data");
    const uint8_t b16[3] = { 0xc5, 0x00, 0x08 };             /* bin16 with 8 bytes */
    msgpack_sbuffer_write(&m.sb, (const char *)b16, 3);
    msgpack_sbuffer_write(&m.sb, "ABCDEFGH", 8);
    mp_key(&m, "dlc"); msgpack_pack_int(&m.pk, 8);
    mp_key(&m, "is_extended_id"); msgpack_pack_false(&m.pk);
    if ((uint8_t)m.sb.data[0] != 0xde) fail_msg("fixture: top level is 0x%02X, expected map16 0xde", (uint8_t)m.sb.data[0]);
    bus_frame f;
    double ts;
    const char *why;
    const int rc = decode(m.sb.data, m.sb.size, &f, &ts, &why);
    const size_t n = m.sb.size;
    char copy[1024];
    memcpy(copy, m.sb.data, n < sizeof copy ? n : sizeof copy);
    mp_free(&m);
    if (rc != 0) fail_msg("wide forms refused: %s", why);
    if (f.id != 0x7FF || f.len != 8 || memcmp(f.data, "ABCDEFGH", 8) != 0 || ts != 0.0)
        fail_msg("wide forms: id 0x%X len %u ts %g", f.id, f.len, ts);
    /* and every truncation of it is refused */
    for (size_t cut = 0; cut < n && cut < sizeof copy; cut++) {
        if (decode(copy, cut, &f, &ts, &why) != -1) fail_msg("wide forms truncated to %zu of %zu bytes accepted", cut, n);
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Tests: malformed datagrams                                                                 */

static void test_truncated_at_every_offset(void **state)
{
    (void)state;
    const bus_frame fr[] = { mkframe(0x1ABCDEF0, true, true, 64, 1), mkframe(0x101, false, false, 6, 2) };
    for (size_t c = 0; c < 2; c++) {
        uint8_t buf[UDPCAN_MAX_DATAGRAM];
        const size_t n = udpcan_encode(&fr[c], 1.0, buf, sizeof buf);
        for (size_t cut = 0; cut < n; cut++) {
            bus_frame f;
            double ts;
            const char *why;
            const int rc = decode(buf, cut, &f, &ts, &why);
            if (rc != -1) fail_msg("frame %zu truncated to %zu of %zu bytes: rc %d, expected -1", c, cut, n, rc);
            if (why == NULL) fail_msg("truncated to %zu bytes: no reason given", cut);
        }
    }
}

/* one map with selected fields overridden; which: what to break */
enum { B_NONE, B_NOT_MAP_ARRAY, B_NOT_MAP_INT, B_NO_ID, B_NO_DATA, B_LONG_CLASSIC, B_STD_ID_BIG, B_DLC_MISMATCH,
       B_REMOTE, B_DATA_65, B_ID_NEG, B_ID_30BIT, B_FLAG_NOT_BOOL, B_KEY_NOT_STR, B_DATA_STR, B_EXT_TYPE, B_DLC_NEG };

static void build_broken(mp *m, int which)
{
    uint8_t d[65];
    for (int i = 0; i < 65; i++) d[i] = (uint8_t)i;
    if (which == B_NOT_MAP_ARRAY) { msgpack_pack_array(&m->pk, 2); msgpack_pack_int(&m->pk, 1); msgpack_pack_int(&m->pk, 2); return; }
    if (which == B_NOT_MAP_INT) { msgpack_pack_int(&m->pk, 42); return; }
    int n = 5 - (which == B_NO_ID) - (which == B_NO_DATA) + (which == B_KEY_NOT_STR) + (which == B_EXT_TYPE);
    msgpack_pack_map(&m->pk, (size_t)n);
    if (which != B_NO_ID) {
        mp_key(m, "arbitration_id");
        if (which == B_STD_ID_BIG) msgpack_pack_uint32(&m->pk, 0x800);
        else if (which == B_ID_NEG) msgpack_pack_int(&m->pk, -1);
        else if (which == B_ID_30BIT) msgpack_pack_uint32(&m->pk, 0x20000000);
        else msgpack_pack_uint32(&m->pk, 0x101);
    }
    if (which != B_NO_DATA) {
        mp_key(m, "data");
        if (which == B_DATA_STR) mp_key(m, "abcdef");
        else mp_bin(m, d, which == B_LONG_CLASSIC ? 12 : which == B_DATA_65 ? 65 : 6);
    }
    mp_key(m, "dlc");
    if (which == B_DLC_NEG) msgpack_pack_int(&m->pk, -1);     /* -1: the decoder's own "no dlc" marker */
    else msgpack_pack_uint8(&m->pk, which == B_DLC_MISMATCH ? 8 : which == B_LONG_CLASSIC ? 12 : which == B_DATA_65 ? 65 : 6);
    mp_key(m, "is_remote_frame"); if (which == B_REMOTE) msgpack_pack_true(&m->pk); else msgpack_pack_false(&m->pk);
    mp_key(m, "is_fd");
    if (which == B_FLAG_NOT_BOOL) msgpack_pack_int(&m->pk, 1);
    else if (which == B_DATA_65) msgpack_pack_true(&m->pk);
    else msgpack_pack_false(&m->pk);
    if (which == B_KEY_NOT_STR) { msgpack_pack_int(&m->pk, 7); msgpack_pack_nil(&m->pk); }
    if (which == B_EXT_TYPE) { mp_key(m, "channel"); msgpack_pack_ext(&m->pk, 1, 1); msgpack_pack_ext_body(&m->pk, "x", 1); }
}

static void test_malformed_refused(void **state)
{
    (void)state;
    const struct { int which; const char *name; const char *why_has; } cases[] = {
        { B_NOT_MAP_ARRAY, "array", "map" }, { B_NOT_MAP_INT, "integer", "map" },
        { B_NO_ID, "no arbitration_id", "arbitration_id" }, { B_NO_DATA, "no data", "data" },
        { B_LONG_CLASSIC, "12 bytes without is_fd", "8" }, { B_STD_ID_BIG, "standard ID 0x800", "0x7FF" },
        { B_DLC_MISMATCH, "dlc 8 for 6 bytes", "dlc" }, { B_REMOTE, "remote frame", "remote" },
        { B_DATA_65, "65 bytes FD", "64" }, { B_ID_NEG, "negative ID", "arbitration_id" },
        { B_ID_30BIT, "30-bit ID", "arbitration_id" }, { B_FLAG_NOT_BOOL, "is_fd = 1", "boolean" },
        { B_KEY_NOT_STR, "integer key", "key" }, { B_DATA_STR, "data as str", "data" },
        { B_EXT_TYPE, "ext value", "msgpack" },
    };
    /* the control: the unbroken map decodes */
    mp m;
    mp_init(&m);
    build_broken(&m, B_NONE);
    bus_frame f;
    double ts;
    const char *why;
    if (decode(m.sb.data, m.sb.size, &f, &ts, &why) != 0 || f.id != 0x101 || f.len != 6)
        fail_msg("control map refused (%s)", why ? why : "-");
    mp_free(&m);
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        mp_init(&m);
        build_broken(&m, cases[k].which);
        const int rc = decode(m.sb.data, m.sb.size, &f, &ts, &why);
        if (rc != -1) fail_msg("%s: accepted (id 0x%X len %u)", cases[k].name, f.id, f.len);
        if (why == NULL || strstr(why, cases[k].why_has) == NULL)
            fail_msg("%s: reason '%s' does not mention '%s'", cases[k].name, why ? why : "(none)", cases[k].why_has);
        printf("refused %-24s: %s\n", cases[k].name, why);
        mp_free(&m);
    }
    /* empty input and random bytes never crash */
    if (decode("", 0, &f, &ts, &why) != -1) fail_msg("empty datagram accepted");
    uint32_t x = 12345;
    for (int it = 0; it < 20000; it++) {
        uint8_t junk[64];
        const size_t n = 1 + (size_t)(it % 64);
        for (size_t i = 0; i < n; i++) { x = x * 1664525u + 1013904223u; junk[i] = (uint8_t)(x >> 24); }
        if (it % 3 == 0) junk[0] = (uint8_t)(0x80 | (junk[0] & 0x0f));   /* a fixmap header */
        (void)decode(junk, n, &f, &ts, &why);
    }
}

/* dlc is a length: a negative one is malformed (and -1 must not pass as "no dlc given") */
static void test_negative_dlc_refused(void **state)
{
    (void)state;
    mp m;
    mp_init(&m);
    build_broken(&m, B_DLC_NEG);
    bus_frame f;
    double ts;
    const char *why;
    const int rc = decode(m.sb.data, m.sb.size, &f, &ts, &why);
    mp_free(&m);
    if (rc != -1) fail_msg("datagram with dlc -1 and 6 data bytes accepted (id 0x%X len %u)", f.id, f.len);
    if (why == NULL || strstr(why, "dlc") == NULL) fail_msg("reason '%s' does not mention dlc", why ? why : "(none)");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_our_encoding_unpacks_in_libmsgpack),
        cmocka_unit_test(test_libmsgpack_maps_decode),
        cmocka_unit_test(test_bytes_equal_python_can),
        cmocka_unit_test(test_wide_forms_decode),
        cmocka_unit_test(test_truncated_at_every_offset),
        cmocka_unit_test(test_malformed_refused),
        cmocka_unit_test(test_negative_dlc_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
