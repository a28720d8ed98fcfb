/* armctl-candecode: decodes a `candump -L` log with the project's own MIT codec (hal/mit.c)
 * and the robot's configuration, one line per frame, tab-separated:
 *
 *   cmd     <t_s> <id_hex> <joint> <p_des_rad> <v_des_rad_s> <kp_Nm_rad> <kd_Nm_s_rad> <t_ff_Nm>
 *   special <t_s> <id_hex> <joint> enter|exit|zero
 *   reply   <t_s> <id_hex> <joint> <drive_id> <p_rad> <v_rad_s> <t_Nm>
 *   foreign <t_s> <id_hex> <len>            (an ID that no configured drive uses)
 * IDs print as in candump: 29-bit ones with 8 digits, so an 11-bit and a 29-bit ID never
 * look alike.
 *   bad     <t_s> <id_hex> <len> <why>      (a configured ID whose payload does not decode)
 *
 * Usage: armctl-candecode --config <robot.yaml> [--info] [candump.log | -]
 *   --info  print instead, per joint: index, name, can_id, reply_id (hex), t_ff quantum [Nm]
 *           (2 t_max / 4095, one step of the 12-bit field) and t_max [Nm], then exit.
 * Exit status: 0, or 1 on a usage, config or parse error (with the line number). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "mit.h"

static armctl_config g_cfg; /* large; static keeps it off the stack (a tool, not the loop) */

static int hexval(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* Parses "(<sec>.<usec>) <if> <ID>#<hex>" (classic) or "<ID>##<flags><hex>" (FD).
 * Returns 0, or -1 when the line is not a frame. */
static int parse_line(const char *line, double *t_s, uint32_t *id, int *ext, uint8_t *data,
                      uint8_t *len, int *remote)
{
    char ifname[32], frame[300];
    if (sscanf(line, " (%lf) %31s %299s", t_s, ifname, frame) != 3) return -1;
    char *hash = strchr(frame, '#');
    if (!hash || hash == frame || hash - frame > 8) return -1;
    *ext = hash - frame == 8;                /* candump prints 29-bit IDs with 8 digits */
    *id = 0;
    for (const char *p = frame; p < hash; p++) {
        const int v = hexval(*p);
        if (v < 0) return -1;
        *id = (*id << 4) | (uint32_t)v;
    }
    const char *p = hash + 1;
    *remote = 0;
    if (*p == '#') { p += 2; }               /* CAN FD: "##<flags nibble>" */
    else if (*p == 'R' || *p == 'r') { *remote = 1; *len = 0; return 0; }
    size_t n = 0;
    while (p[0] && p[1] && n < BUS_FRAME_MAX_LEN) {
        if (p[0] == '.') { p++; continue; }
        const int hi = hexval(p[0]), lo = hexval(p[1]);
        if (hi < 0 || lo < 0) return -1;
        data[n++] = (uint8_t)(hi << 4 | lo);
        p += 2;
    }
    if (*p && *p != '\n') return -1;
    *len = (uint8_t)n;
    return 0;
}

static int joint_by_reply_id(uint32_t id)
{
    for (size_t j = 0; j < g_cfg.n_joints; j++)
        if (g_cfg.joints[j].drive.reply_id == id) return (int)j;
    return -1;
}

int main(int argc, char **argv)
{
    const char *cfg_path = NULL, *log_path = "-";
    int info = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--config") && i + 1 < argc) cfg_path = argv[++i];
        else if (!strcmp(argv[i], "--info")) info = 1;
        else if (argv[i][0] != '-' || !strcmp(argv[i], "-")) log_path = argv[i];
        else {
            fprintf(stderr, "usage: armctl-candecode --config <robot.yaml> [--info] [candump.log|-]\n");
            return 1;
        }
    }
    if (!cfg_path) {
        fprintf(stderr, "armctl-candecode: --config <robot.yaml> is required\n");
        return 1;
    }
    char err[512];
    if (config_load(cfg_path, &g_cfg, err, sizeof err) != 0) {
        fprintf(stderr, "armctl-candecode: %s\n", err);
        return 1;
    }
    if (info) {
        for (size_t j = 0; j < g_cfg.n_joints; j++) {
            const joint_drive_cfg *d = &g_cfg.joints[j].drive;
            printf("%zu\t%s\t%x\t%x\t%.9g\t%.9g\n", j, g_cfg.joints[j].name, (unsigned)d->can_id,
                   (unsigned)d->reply_id, 2.0 * d->range.t_max_Nm / 4095.0, d->range.t_max_Nm);
        }
        return 0;
    }
    FILE *in = strcmp(log_path, "-") ? fopen(log_path, "r") : stdin;
    if (!in) {
        fprintf(stderr, "armctl-candecode: %s: %s\n", log_path, strerror(errno));
        return 1;
    }
    char line[512];
    long lineno = 0;
    while (fgets(line, sizeof line, in)) {
        lineno++;
        if (line[0] == '\n' || line[0] == '#') continue;
        double t_s;
        uint32_t id;
        uint8_t data[BUS_FRAME_MAX_LEN], len;
        int remote, ext;
        if (parse_line(line, &t_s, &id, &ext, data, &len, &remote) != 0) {
            fprintf(stderr, "armctl-candecode: %s:%ld: not a candump -L frame: %s", log_path, lineno, line);
            return 1;
        }
        /* flags above the 29-bit identifier (error frames) mean it is not a drive's frame, and
         * a 29-bit frame never matches an 11-bit drive ID (the kernel filter keeps them apart) */
        const int drive_frame = id <= 0x1FFFFFFFu && (!ext || id > 0x7FFu);
        const int jc = drive_frame ? config_joint_by_can_id(&g_cfg, id) : -1;
        const int jr = drive_frame ? joint_by_reply_id(id) : -1;
        char ids[16];
        snprintf(ids, sizeof ids, ext ? "%08x" : "%x", (unsigned)id);
        if (jc >= 0) {
            const mit_range *r = &g_cfg.joints[jc].drive.range;
            mit_cmd c;
            mit_special sp = MIT_SPECIAL_NONE;
            const int k = remote ? -1 : mit_decode_cmd(r, data, len, &c, &sp);
            if (k < 0) printf("bad\t%.6f\t%s\t%u\tcmd length\n", t_s, ids, (unsigned)len);
            else if (sp != MIT_SPECIAL_NONE)
                printf("special\t%.6f\t%s\t%d\t%s\n", t_s, ids, jc,
                       sp == MIT_SPECIAL_ENTER ? "enter" : sp == MIT_SPECIAL_EXIT ? "exit" : "zero");
            else
                printf("cmd\t%.6f\t%s\t%d\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\n", t_s, ids, jc,
                       c.p_des_rad, c.v_des_rad_s, c.kp_Nm_rad, c.kd_Nm_s_rad, c.t_ff_Nm);
        } else if (jr >= 0) {
            /* several drives may answer on one ID: byte 0 (drive id) picks the joint */
            const int jd = (!remote && len > 0) ? config_joint_by_reply(&g_cfg, id, data[0]) : -1;
            const mit_range *r = &g_cfg.joints[jd >= 0 ? jd : jr].drive.range;
            mit_reply rep;
            if (jd < 0)
                printf("bad\t%.6f\t%s\t%u\treply drive id\n", t_s, ids, (unsigned)len);
            else if (!mit_decode_reply(r, data, len, &rep))
                printf("bad\t%.6f\t%s\t%u\treply length\n", t_s, ids, (unsigned)len);
            else
                printf("reply\t%.6f\t%s\t%d\t%u\t%.9g\t%.9g\t%.9g\n", t_s, ids, jd,
                       (unsigned)rep.drive_id, rep.p_rad, rep.v_rad_s, rep.t_Nm);
        } else {
            printf("foreign\t%.6f\t%s\t%u\n", t_s, ids, (unsigned)len);
        }
    }
    if (in != stdin) fclose(in);
    return 0;
}
