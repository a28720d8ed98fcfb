/* MIT-mode drive protocol, both sides (see mit.h for the frame layout). */
#include "mit.h"

#include <math.h>
#include <string.h>

bool mit_range_valid(const mit_range *r)
{
    const double v[] = { r->p_max_rad, r->v_max_rad_s, r->t_max_Nm, r->kp_max, r->kd_max };
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        if (!isfinite(v[i]) || v[i] <= 0.0) return false;
    }
    return true;
}

/* The drive firmware's float_to_uint, with rounding to nearest instead of truncation: the
 * drive decodes with the same linear map, so rounding halves the worst quantisation error
 * (t_max 18 Nm, 12 bit: 4.4 mNm instead of 8.8 mNm) and encodes 0 as close to 0 as it gets. */
uint32_t mit_float_to_uint(double x, double lo, double hi, unsigned bits)
{
    const double top = (double)((1u << bits) - 1u);
    if (!isfinite(x)) x = 0.0;
    if (x < lo) x = lo;
    if (x > hi) x = hi;
    double u = floor((x - lo) * top / (hi - lo) + 0.5);
    if (u > top) u = top;
    return (uint32_t)u;
}

double mit_uint_to_float(uint32_t u, double lo, double hi, unsigned bits)
{
    const double top = (double)((1u << bits) - 1u);
    return (double)u * (hi - lo) / top + lo;
}

void mit_encode_cmd(const mit_range *r, const mit_cmd *c, uint8_t out[MIT_CMD_LEN])
{
    const uint32_t p  = mit_float_to_uint(c->p_des_rad, -r->p_max_rad, r->p_max_rad, 16);
    const uint32_t v  = mit_float_to_uint(c->v_des_rad_s, -r->v_max_rad_s, r->v_max_rad_s, 12);
    const uint32_t kp = mit_float_to_uint(c->kp_Nm_rad, 0.0, r->kp_max, 12);
    const uint32_t kd = mit_float_to_uint(c->kd_Nm_s_rad, 0.0, r->kd_max, 12);
    const uint32_t t  = mit_float_to_uint(c->t_ff_Nm, -r->t_max_Nm, r->t_max_Nm, 12);
    out[0] = (uint8_t)(p >> 8);
    out[1] = (uint8_t)(p & 0xFF);
    out[2] = (uint8_t)(v >> 4);
    out[3] = (uint8_t)(((v & 0xF) << 4) | (kp >> 8));
    out[4] = (uint8_t)(kp & 0xFF);
    out[5] = (uint8_t)(kd >> 4);
    out[6] = (uint8_t)(((kd & 0xF) << 4) | (t >> 8));
    out[7] = (uint8_t)(t & 0xFF);
}

void mit_encode_special(mit_special s, uint8_t out[MIT_CMD_LEN])
{
    memset(out, 0xFF, MIT_CMD_LEN);
    switch (s) {
    case MIT_SPECIAL_ENTER: out[7] = 0xFC; break;
    case MIT_SPECIAL_EXIT:  out[7] = 0xFD; break;
    case MIT_SPECIAL_ZERO:  out[7] = 0xFE; break;
    case MIT_SPECIAL_NONE:  break;
    }
}

bool mit_decode_reply(const mit_range *r, const uint8_t *d, uint8_t len, mit_reply *out)
{
    if (len != MIT_REPLY_LEN) return false;
    const uint32_t p = ((uint32_t)d[1] << 8) | d[2];
    const uint32_t v = ((uint32_t)d[3] << 4) | (d[4] >> 4);
    const uint32_t t = ((uint32_t)(d[4] & 0xF) << 8) | d[5];
    out->drive_id = d[0];
    out->p_rad   = mit_uint_to_float(p, -r->p_max_rad, r->p_max_rad, 16);
    out->v_rad_s = mit_uint_to_float(v, -r->v_max_rad_s, r->v_max_rad_s, 12);
    out->t_Nm    = mit_uint_to_float(t, -r->t_max_Nm, r->t_max_Nm, 12);
    return true;
}

int mit_decode_cmd(const mit_range *r, const uint8_t *d, uint8_t len, mit_cmd *c,
                   mit_special *special)
{
    if (len != MIT_CMD_LEN) return -1;
    *special = MIT_SPECIAL_NONE;
    bool all_ff = true;
    for (int i = 0; i < 7; i++) all_ff = all_ff && d[i] == 0xFF;
    if (all_ff && d[7] >= 0xFC && d[7] <= 0xFE) {
        *special = d[7] == 0xFC ? MIT_SPECIAL_ENTER : d[7] == 0xFD ? MIT_SPECIAL_EXIT
                                                                   : MIT_SPECIAL_ZERO;
        return (int)*special;
    }
    const uint32_t p  = ((uint32_t)d[0] << 8) | d[1];
    const uint32_t v  = ((uint32_t)d[2] << 4) | (d[3] >> 4);
    const uint32_t kp = ((uint32_t)(d[3] & 0xF) << 8) | d[4];
    const uint32_t kd = ((uint32_t)d[5] << 4) | (d[6] >> 4);
    const uint32_t t  = ((uint32_t)(d[6] & 0xF) << 8) | d[7];
    c->p_des_rad   = mit_uint_to_float(p, -r->p_max_rad, r->p_max_rad, 16);
    c->v_des_rad_s = mit_uint_to_float(v, -r->v_max_rad_s, r->v_max_rad_s, 12);
    c->kp_Nm_rad   = mit_uint_to_float(kp, 0.0, r->kp_max, 12);
    c->kd_Nm_s_rad = mit_uint_to_float(kd, 0.0, r->kd_max, 12);
    c->t_ff_Nm     = mit_uint_to_float(t, -r->t_max_Nm, r->t_max_Nm, 12);
    return (int)MIT_SPECIAL_NONE;
}

void mit_encode_reply(const mit_range *r, const mit_reply *rep, uint8_t out[MIT_REPLY_LEN])
{
    const uint32_t p = mit_float_to_uint(rep->p_rad, -r->p_max_rad, r->p_max_rad, 16);
    const uint32_t v = mit_float_to_uint(rep->v_rad_s, -r->v_max_rad_s, r->v_max_rad_s, 12);
    const uint32_t t = mit_float_to_uint(rep->t_Nm, -r->t_max_Nm, r->t_max_Nm, 12);
    out[0] = rep->drive_id;
    out[1] = (uint8_t)(p >> 8);
    out[2] = (uint8_t)(p & 0xFF);
    out[3] = (uint8_t)(v >> 4);
    out[4] = (uint8_t)(((v & 0xF) << 4) | (t >> 8));
    out[5] = (uint8_t)(t & 0xFF);
}

double mit_drive_torque(const mit_range *r, const mit_cmd *c, double p_rad, double v_rad_s)
{
    double tau = c->kp_Nm_rad * (c->p_des_rad - p_rad) + c->kd_Nm_s_rad * (c->v_des_rad_s - v_rad_s)
               + c->t_ff_Nm;
    if (!isfinite(tau)) return 0.0;
    if (tau > r->t_max_Nm) tau = r->t_max_Nm;
    if (tau < -r->t_max_Nm) tau = -r->t_max_Nm;
    return tau;
}
