/* The non-RT side of the controller: drains the RT rings and publishes LCM; receives LCM
 * commands, validates them, and posts them into the RT mailbox. Runs in its own thread. */
#ifndef ARMCTL_TELEMETRY_H
#define ARMCTL_TELEMETRY_H

#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>

#include "ctl.h"

#define CH_STATE   "ARMCTL_STATE"
#define CH_STATS   "ARMCTL_STATS"
#define CH_STATUS  "ARMCTL_STATUS"
#define CH_EVENT   "ARMCTL_EVENT"
#define CH_COMMAND "ARMCTL_COMMAND"

typedef struct telem telem;

/* lcm_url NULL: the config's. Returns NULL with err when LCM cannot start. */
telem *telem_start(ctl *c, const char *lcm_url, char *err, size_t errlen);
/* Drains what is left, publishes a last status, joins the thread. */
void   telem_stop(telem *t);
/* Messages published so far (all channels). */
long   telem_published(const telem *t);

#endif
