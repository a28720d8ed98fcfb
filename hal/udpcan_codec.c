/* msgpack encoding of CAN frames, byte-compatible with python-can's udp_multicast interface. */
#include "udpcan_codec.h"

#include <math.h>
#include <string.h>

typedef struct { uint8_t *p; size_t n, cap; } wbuf;

static void w_bytes(wbuf *w, const void *src, size_t n)
{
    if (w->n + n > w->cap) { w->cap = 0; return; }   /* cap 0 marks overflow */
    memcpy(w->p + w->n, src, n);
    w->n += n;
}
static void w_u8(wbuf *w, uint8_t v) { w_bytes(w, &v, 1); }
static void w_str(wbuf *w, const char *s)        /* keys are all < 32 bytes: fixstr */
{
    size_t n = strlen(s);
    w_u8(w, (uint8_t)(0xa0 | n));
    w_bytes(w, s, n);
}
static void w_bool(wbuf *w, bool v) { w_u8(w, v ? 0xc3 : 0xc2); }
static void w_uint(wbuf *w, uint32_t v)         /* msgpack's shortest unsigned form */
{
    if (v < 128) { w_u8(w, (uint8_t)v); }
    else if (v <= 0xFF) { w_u8(w, 0xcc); w_u8(w, (uint8_t)v); }
    else if (v <= 0xFFFF) { w_u8(w, 0xcd); w_u8(w, (uint8_t)(v >> 8)); w_u8(w, (uint8_t)v); }
    else {
        uint8_t b[5] = { 0xce, (uint8_t)(v >> 24), (uint8_t)(v >> 16), (uint8_t)(v >> 8), (uint8_t)v };
        w_bytes(w, b, 5);
    }
}
static void w_f64(wbuf *w, double d)
{
    uint64_t u;
    memcpy(&u, &d, 8);
    uint8_t b[9] = { 0xcb };
    for (int i = 0; i < 8; i++) b[1 + i] = (uint8_t)(u >> (56 - 8 * i));
    w_bytes(w, b, 9);
}

size_t udpcan_encode(const bus_frame *f, double timestamp_s, uint8_t *buf, size_t cap)
{
    wbuf w = { buf, 0, cap };
    w_u8(&w, 0x80 | 11);
    w_str(&w, "timestamp");             w_f64(&w, timestamp_s);
    w_str(&w, "arbitration_id");        w_uint(&w, f->id);
    w_str(&w, "is_extended_id");        w_bool(&w, f->extended);
    w_str(&w, "is_remote_frame");       w_bool(&w, false);
    w_str(&w, "is_error_frame");        w_bool(&w, f->error);
    w_str(&w, "channel");               w_u8(&w, 0xc0);
    w_str(&w, "dlc");                   w_uint(&w, f->len);
    w_str(&w, "data");                  w_u8(&w, 0xc4); w_u8(&w, f->len); w_bytes(&w, f->data, f->len);
    w_str(&w, "is_fd");                 w_bool(&w, f->fd);
    w_str(&w, "bitrate_switch");        w_bool(&w, false);
    w_str(&w, "error_state_indicator"); w_bool(&w, false);
    return w.cap == 0 ? 0 : w.n;
}

/* ---- reader ---- */
typedef struct { const uint8_t *p; size_t n, i; } rbuf;

static bool r_need(const rbuf *r, size_t k) { return r->i + k <= r->n; }
static uint64_t r_be(rbuf *r, size_t k)
{
    uint64_t v = 0;
    for (size_t j = 0; j < k; j++) v = (v << 8) | r->p[r->i + j];
    r->i += k;
    return v;
}

typedef enum { V_NIL, V_BOOL, V_INT, V_FLOAT, V_STR, V_BIN, V_ARRAY, V_MAP, V_BAD } vkind;
typedef struct { vkind k; bool b; int64_t i; double d; const uint8_t *s; size_t len; } val;

/* Reads one value header; for str/bin, s/len point at the payload (skipped); for array/map,
 * len is the element count (elements not consumed). */
static val r_val(rbuf *r)
{
    val v = { .k = V_BAD };
    if (!r_need(r, 1)) return v;
    const uint8_t t = r->p[r->i++];
    size_t hdr = 0;
    if (t <= 0x7f) { v.k = V_INT; v.i = t; return v; }
    if (t >= 0xe0) { v.k = V_INT; v.i = (int8_t)t; return v; }
    if ((t & 0xf0) == 0x80) { v.k = V_MAP; v.len = t & 0x0f; return v; }
    if ((t & 0xf0) == 0x90) { v.k = V_ARRAY; v.len = t & 0x0f; return v; }
    if ((t & 0xe0) == 0xa0) { v.k = V_STR; v.len = t & 0x1f; goto payload; }
    switch (t) {
    case 0xc0: v.k = V_NIL; return v;
    case 0xc2: case 0xc3: v.k = V_BOOL; v.b = t == 0xc3; return v;
    case 0xcc: case 0xcd: case 0xce: case 0xcf:
        hdr = (size_t)1 << (t - 0xcc);
        if (!r_need(r, hdr)) return v;
        v.k = V_INT; v.i = (int64_t)r_be(r, hdr); return v;
    case 0xd0: case 0xd1: case 0xd2: case 0xd3: {
        hdr = (size_t)1 << (t - 0xd0);
        if (!r_need(r, hdr)) return v;
        uint64_t u = r_be(r, hdr);
        unsigned sh = (unsigned)(64 - 8 * hdr);
        v.k = V_INT; v.i = sh ? (int64_t)(u << sh) >> sh : (int64_t)u; return v;
    }
    case 0xca: {
        if (!r_need(r, 4)) return v;
        uint32_t u = (uint32_t)r_be(r, 4); float x; memcpy(&x, &u, 4);
        v.k = V_FLOAT; v.d = (double)x; return v;
    }
    case 0xcb: {
        if (!r_need(r, 8)) return v;
        uint64_t u = r_be(r, 8); double x; memcpy(&x, &u, 8);
        v.k = V_FLOAT; v.d = x; return v;
    }
    case 0xd9: case 0xda: case 0xdb: hdr = (size_t)1 << (t - 0xd9); v.k = V_STR; break;
    case 0xc4: case 0xc5: case 0xc6: hdr = (size_t)1 << (t - 0xc4); v.k = V_BIN; break;
    case 0xdc: case 0xdd:
        hdr = t == 0xdc ? 2 : 4;
        if (!r_need(r, hdr)) return v;
        v.k = V_ARRAY; v.len = (size_t)r_be(r, hdr); return v;
    case 0xde: case 0xdf:
        hdr = t == 0xde ? 2 : 4;
        if (!r_need(r, hdr)) return v;
        v.k = V_MAP; v.len = (size_t)r_be(r, hdr); return v;
    default: return v;   /* ext types and the reserved 0xc1 are not CAN fields */
    }
    if (!r_need(r, hdr)) { v.k = V_BAD; return v; }
    v.len = (size_t)r_be(r, hdr);
payload:
    if (!r_need(r, v.len)) { v.k = V_BAD; return v; }
    v.s = r->p + r->i;
    r->i += v.len;
    return v;
}

/* Skips a whole value, nested containers included (depth-limited). */
static bool r_skip(rbuf *r, int depth)
{
    if (depth > 8) return false;
    val v = r_val(r);
    if (v.k == V_BAD) return false;
    if (v.k == V_ARRAY || v.k == V_MAP) {
        size_t items = v.k == V_MAP ? 2 * v.len : v.len;
        for (size_t j = 0; j < items; j++) {
            if (!r_skip(r, depth + 1)) return false;
        }
    }
    return true;
}

static bool key_is(const val *k, const char *s)
{
    size_t n = strlen(s);
    return k->k == V_STR && k->len == n && memcmp(k->s, s, n) == 0;
}

int udpcan_decode(const uint8_t *buf, size_t len, bus_frame *f, double *timestamp_s,
                  const char **why)
{
    rbuf r = { buf, len, 0 };
    val m = r_val(&r);
    if (m.k != V_MAP) { *why = "datagram is not a msgpack map"; return -1; }
    memset(f, 0, sizeof *f);
    *timestamp_s = 0.0;
    bool have_id = false, have_data = false, remote = false;
    int64_t dlc = -1;
    for (size_t e = 0; e < m.len; e++) {
        val k = r_val(&r);
        if (k.k != V_STR) { *why = "map key is not a string"; return -1; }
        size_t at = r.i;
        val v = r_val(&r);
        if (v.k == V_BAD) { *why = "truncated or unknown msgpack value"; return -1; }
        if (key_is(&k, "arbitration_id")) {
            if (v.k != V_INT || v.i < 0 || v.i > 0x1FFFFFFF) { *why = "arbitration_id is not a 29-bit integer"; return -1; }
            f->id = (uint32_t)v.i; have_id = true;
        } else if (key_is(&k, "data")) {
            if (v.k != V_BIN) { *why = "data is not a bytes value"; return -1; }
            if (v.len > BUS_FRAME_MAX_LEN) { *why = "data longer than 64 bytes"; return -1; }
            memcpy(f->data, v.s, v.len); f->len = (uint8_t)v.len; have_data = true;
        } else if (key_is(&k, "timestamp")) {
            if (v.k == V_FLOAT) *timestamp_s = v.d;
            else if (v.k == V_INT) *timestamp_s = (double)v.i;
            else { *why = "timestamp is not a number"; return -1; }
        } else if (key_is(&k, "dlc")) {
            if (v.k != V_INT || v.i < 0) { *why = "dlc is not a non-negative integer"; return -1; }
            dlc = v.i;
        } else if (key_is(&k, "is_extended_id") || key_is(&k, "is_remote_frame") ||
                   key_is(&k, "is_error_frame") || key_is(&k, "is_fd") ||
                   key_is(&k, "bitrate_switch") || key_is(&k, "error_state_indicator")) {
            if (v.k != V_BOOL) { *why = "flag is not a boolean"; return -1; }
            if (key_is(&k, "is_extended_id")) f->extended = v.b;
            else if (key_is(&k, "is_remote_frame")) remote = v.b;
            else if (key_is(&k, "is_error_frame")) f->error = v.b;
            else if (key_is(&k, "is_fd")) f->fd = v.b;
        } else {
            r.i = at;                                  /* channel or an unknown key */
            if (!r_skip(&r, 0)) { *why = "truncated or unknown msgpack value"; return -1; }
        }
    }
    if (!have_id) { *why = "no arbitration_id"; return -1; }
    if (!have_data) { *why = "no data"; return -1; }
    if (remote) { *why = "remote frames are not used by any armctl protocol"; return -1; }
    if (!f->extended && f->id > 0x7FF) { *why = "standard ID above 0x7FF"; return -1; }
    if (!f->fd && f->len > 8) { *why = "classic CAN frame with more than 8 data bytes"; return -1; }
    if (dlc >= 0 && dlc != f->len) { *why = "dlc differs from the data length"; return -1; }
    return 0;
}
