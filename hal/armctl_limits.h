/* Build-time capacities. Everything in armctl is sized from these; nothing grows at run time. */
#ifndef ARMCTL_LIMITS_H
#define ARMCTL_LIMITS_H

#define ARMCTL_MAX_JOINTS     12   /* joints (and drives) per controller */
#define ARMCTL_MAX_WAYPOINTS  32   /* trajectory waypoints in the config */
#define ARMCTL_MAX_FILTER_IDS 32   /* CAN IDs a bus accepts (reply IDs of the drives) */
#define ARMCTL_NAME_LEN       32   /* joint, robot, law and estimator names, with NUL */
#define ARMCTL_PATH_LEN       256  /* file paths, with NUL */
#define ARMCTL_URL_LEN        128  /* bus and LCM URLs, with NUL */

#endif
