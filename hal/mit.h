/* MIT-mode drive protocol (Mini Cheetah / CubeMars AK "MIT mode"), both sides.
 *
 * Command, master -> drive, on the drive's CAN ID, 8 bytes, big-endian bit fields:
 *   p_des 16 bit | v_des 12 bit | kp 12 bit | kd 12 bit | t_ff 12 bit
 * Reply, drive -> master, on the reply ID, 6 bytes:
 *   drive id 8 bit | p 16 bit | v 12 bit | t (or current) 12 bit
 * Each field maps [min, max] linearly onto [0, 2^bits - 1] (float_to_uint of the Mini
 * Cheetah firmware, rounded to nearest); p, v and t ranges are symmetric (+-p_max ...), kp and kd start at 0.
 * Special frames: FF FF FF FF FF FF FF FC enter motor mode, ...FD exit, ...FE set zero. */
#ifndef ARMCTL_MIT_H
#define ARMCTL_MIT_H

#include <stdbool.h>
#include <stdint.h>

#include "bus.h"

#define MIT_CMD_LEN   8
#define MIT_REPLY_LEN 6

typedef struct {
    double p_max_rad;     /* position range +-p_max [rad] (AK80-9: 12.5) */
    double v_max_rad_s;   /* velocity range +-v_max [rad/s] */
    double t_max_Nm;      /* torque range +-t_max [Nm]; also the drive's output clamp */
    double kp_max;        /* kp range [0, kp_max] [Nm/rad] */
    double kd_max;        /* kd range [0, kd_max] [Nm s/rad] */
} mit_range;

typedef struct {
    double p_des_rad, v_des_rad_s, kp_Nm_rad, kd_Nm_s_rad, t_ff_Nm;
} mit_cmd;

typedef struct {
    uint8_t drive_id;     /* first byte of the reply: which drive answered */
    double  p_rad, v_rad_s, t_Nm;
} mit_reply;

typedef enum { MIT_SPECIAL_NONE = 0, MIT_SPECIAL_ENTER, MIT_SPECIAL_EXIT, MIT_SPECIAL_ZERO } mit_special;

/* False when a range is not finite or not positive. */
bool mit_range_valid(const mit_range *r);

/* Field quantisation, exactly the drive firmware's: x clamped to [lo, hi]. */
uint32_t mit_float_to_uint(double x, double lo, double hi, unsigned bits);
double   mit_uint_to_float(uint32_t u, double lo, double hi, unsigned bits);

/* Master side. mit_encode_cmd clamps each field into its range (a non-finite field encodes
 * as 0 torque/gain: the caller must have validated it already; see law outputs). */
void mit_encode_cmd(const mit_range *r, const mit_cmd *c, uint8_t out[MIT_CMD_LEN]);
void mit_encode_special(mit_special s, uint8_t out[MIT_CMD_LEN]);
/* Returns false when len != MIT_REPLY_LEN. */
bool mit_decode_reply(const mit_range *r, const uint8_t *data, uint8_t len, mit_reply *out);

/* Drive side (used by the plant). mit_decode_cmd returns the special frame kind, or NONE and
 * fills *c; returns -1 when len != MIT_CMD_LEN. */
int  mit_decode_cmd(const mit_range *r, const uint8_t *data, uint8_t len, mit_cmd *c,
                    mit_special *special);
void mit_encode_reply(const mit_range *r, const mit_reply *rep, uint8_t out[MIT_REPLY_LEN]);
/* The drive's torque law: tau = kp (p_des - p) + kd (v_des - v) + t_ff, clamped to +-t_max. */
double mit_drive_torque(const mit_range *r, const mit_cmd *c, double p_rad, double v_rad_s);

#endif
