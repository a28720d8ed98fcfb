/* Internal to hal/: the bus object shared by the implementations. */
#ifndef ARMCTL_BUS_IMPL_H
#define ARMCTL_BUS_IMPL_H

#include "bus.h"

#define BUS_MAX_OPEN 4   /* buses per process (a controller needs one; tests open two) */

struct bus_ops {
    int  (*recv)(struct bus *b, bus_frame *f, uint64_t deadline_ns);
    int  (*send)(struct bus *b, const bus_frame *f);
    void (*close)(struct bus *b);
};

struct bus {
    bool in_use;
    bus_kind kind;
    const struct bus_ops *ops;
    char url[ARMCTL_URL_LEN];
    bus_filter filter;
    bus_stats stats;
    int fd;
    /* udp */
    struct { uint32_t group_be; uint16_t port; } udp;
};

/* True when the filter accepts the frame: an empty filter accepts everything; otherwise id must
 * be listed, and a listed ID above 0x7FF names an extended frame, one up to 0x7FF a standard
 * frame (as the kernel filter of bus_socketcan.c, which sets CAN_EFF_FLAG in the mask). */
bool bus_filter_accepts(const bus_filter *flt, uint32_t id, bool extended);

int bus_udp_open(struct bus *b, const char *spec, char *err, size_t errlen);
int bus_socketcan_open(struct bus *b, const char *ifname, char *err, size_t errlen);

#endif
