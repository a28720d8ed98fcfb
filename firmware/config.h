/* Controller configuration: one YAML file per robot (robots/<name>/<name>.yaml), loaded with
 * libcyaml against a schema. Unknown keys, missing fields, wrong types and out-of-range values
 * are refused with "file:line: field: what is wrong". Loaded once at start-up; the loop only
 * reads the resulting plain struct. Shared by armctl (controller) and armsim (plant). */
#ifndef ARMCTL_CONFIG_H
#define ARMCTL_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "armctl_limits.h"
#include "mit.h"

typedef enum { ANTIWINDUP_CLAMPING = 0, ANTIWINDUP_BACK_CALCULATION = 1 } antiwindup_kind;
typedef enum { CLOCK_MODE_REALTIME = 0, CLOCK_MODE_FREE = 1 } clock_mode;

typedef struct {
    double kp_Nm_rad;          /* proportional gain */
    double ki_Nm_rad_s;        /* integral gain [Nm/(rad s)] */
    double kd_Nm_s_rad;        /* derivative gain, on the error rate qd_des - qd_est (the quintic's
                                  qd_des is continuous, so there is no setpoint kick) */
    double i_limit_Nm;         /* clamp of the integral term's torque */
    antiwindup_kind antiwindup;
    double kaw_1_s;            /* back-calculation tracking gain [1/s] (Astrom: ~ ki/kp .. 1/Td) */
} joint_pid_cfg;

typedef struct {
    char     protocol[ARMCTL_NAME_LEN];   /* "mit" */
    uint32_t can_id;                      /* ID the drive listens on */
    uint32_t reply_id;                    /* ID the drive answers on */
    mit_range range;                      /* MIT field ranges */
} joint_drive_cfg;

typedef struct {
    char   name[ARMCTL_NAME_LEN];         /* must match the URDF joint name */
    double q_min_rad, q_max_rad;          /* soft position limits (trajectory is checked) */
    double tau_max_Nm;                    /* controller saturation (<= drive t_max) */
    joint_drive_cfg drive;
    joint_pid_cfg pid;
    double gear_ratio;                    /* motor turns per joint turn (optional motor block; 1) */
    double rotor_inertia_kg_m2;           /* motor-side rotor inertia (optional; 0) */
} joint_cfg;

typedef struct {
    double t_s;                           /* time of arrival after trajectory start [s] */
    double q_rad[ARMCTL_MAX_JOINTS];
} waypoint_cfg;

typedef struct {
    char   path[ARMCTL_PATH_LEN];         /* the YAML file (as given) */
    char   dir[ARMCTL_PATH_LEN];          /* its folder: relative paths resolve from here */

    char   robot_name[ARMCTL_NAME_LEN];
    char   urdf_path[ARMCTL_PATH_LEN];    /* resolved against dir */
    double gravity_m_s2;                  /* plant gravity magnitude, along -z of the base */

    char   bus_url[ARMCTL_URL_LEN];
    uint32_t feedback_timeout_us;         /* realtime clock: wait this long for replies */
    uint32_t free_feedback_timeout_ms;    /* free clock: a tick waits up to this for replies */
    uint32_t max_missed_ticks;            /* consecutive ticks without a joint's reply before fault */

    uint32_t rate_hz;                     /* base tick */
    int    rt_priority;                   /* SCHED_FIFO priority, 1..99; 0 = do not ask */
    int    cpu;                           /* pin the RT thread to this CPU; -1 = no pinning */
    clock_mode clock;

    char   lcm_url[ARMCTL_URL_LEN];
    uint32_t state_decimation;            /* publish joint state every n-th tick */
    uint32_t stats_period_ms;             /* loop statistics period */

    char   law[ARMCTL_NAME_LEN];          /* control law by name ("pid") */
    char   estimator[ARMCTL_NAME_LEN];    /* velocity estimator by name */
    double estimator_nu;                  /* filtered-derivative pole nu, 0 <= nu < 1 (4.5.7) */

    double traj_start_delay_s;            /* hold the initial position this long before moving */
    size_t n_waypoints;
    waypoint_cfg waypoints[ARMCTL_MAX_WAYPOINTS];

    size_t n_joints;
    joint_cfg joints[ARMCTL_MAX_JOINTS];
} armctl_config;

/* Loads and validates path into *out. Returns 0, or -1 with err holding
 * "<file>:<line>: <field>: <what is wrong>" (as far as the position is known). */
int config_load(const char *path, armctl_config *out, char *err, size_t errlen);

/* Line (1-based) of a field path such as "joints[1].pid.kp" in a YAML file, 0 if not found:
 * for checks done after loading (a law's own checks) to point at the line. */
unsigned config_line_of(const char *path, const char *field);

/* True when an LCM URL keeps its traffic on this host: memq:// and file://, or udpm:// with
 * the parameter ttl=0 exactly (ttl=05, ttl=1 or no ttl are refused). */
bool lcm_url_is_local(const char *url);

/* Index of the joint whose drive replies on (reply_id, drive byte), or -1. */
int config_joint_by_reply(const armctl_config *c, uint32_t reply_id, uint8_t drive_id);
/* Index of the joint whose drive listens on can_id, or -1. */
int config_joint_by_can_id(const armctl_config *c, uint32_t can_id);

#endif
