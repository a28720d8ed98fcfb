/* Bus dispatch: the URL picks the implementation at open time; storage is a static pool. */
#include "bus_impl.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

static struct bus g_buses[BUS_MAX_OPEN];

uint64_t bus_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

bool bus_filter_accepts(const bus_filter *flt, uint32_t id, bool extended)
{
    if (flt->n_ids == 0) return true;
    if (extended != (id > 0x7FF)) return false;     /* the frame format is part of the ID */
    for (size_t i = 0; i < flt->n_ids; i++) {
        if (flt->ids[i] == id) return true;
    }
    return false;
}

bus *bus_open(const char *url, const bus_filter *filter, char *err, size_t errlen)
{
    if (url == NULL || url[0] == '\0') {
        snprintf(err, errlen, "bus: empty bus URL (expected socketcan:<if> or udp:<group>:<port>)");
        return NULL;
    }
    if (strlen(url) >= ARMCTL_URL_LEN) {
        snprintf(err, errlen, "bus '%.40s...': URL longer than %d characters", url, ARMCTL_URL_LEN - 1);
        return NULL;
    }
    if (filter != NULL && filter->n_ids > ARMCTL_MAX_FILTER_IDS) {
        snprintf(err, errlen, "bus '%s': %zu filter IDs, at most %d", url, filter->n_ids,
                 ARMCTL_MAX_FILTER_IDS);
        return NULL;
    }
    struct bus *b = NULL;
    for (int i = 0; i < BUS_MAX_OPEN; i++) {
        if (!g_buses[i].in_use) { b = &g_buses[i]; break; }
    }
    if (b == NULL) {
        snprintf(err, errlen, "bus '%s': more than %d buses open in this process", url, BUS_MAX_OPEN);
        return NULL;
    }
    memset(b, 0, sizeof *b);
    b->fd = -1;
    snprintf(b->url, sizeof b->url, "%s", url);
    if (filter != NULL) b->filter = *filter;

    int rc;
    if (strncmp(url, "socketcan:", 10) == 0) {
        rc = bus_socketcan_open(b, url + 10, err, errlen);
    } else if (strncmp(url, "udp:", 4) == 0 || strcmp(url, "udp") == 0) {
        rc = bus_udp_open(b, url[3] == ':' ? url + 4 : "", err, errlen);
    } else {
        snprintf(err, errlen, "bus '%s': unknown bus type (expected socketcan:<if>, e.g. "
                 "socketcan:can0, or udp:<group>:<port>, e.g. udp:%s:%d)", url,
                 BUS_UDP_DEFAULT_GROUP, BUS_UDP_DEFAULT_PORT);
        return NULL;
    }
    if (rc != 0) return NULL;
    b->in_use = true;
    return b;
}

void bus_close(bus *b)
{
    if (b == NULL || !b->in_use) return;
    b->ops->close(b);
    b->in_use = false;
}

int bus_recv(bus *b, bus_frame *f, uint64_t deadline_ns) { return b->ops->recv(b, f, deadline_ns); }
int bus_send(bus *b, const bus_frame *f) { return b->ops->send(b, f); }
const bus_stats *bus_get_stats(const bus *b) { return &b->stats; }
bus_kind bus_get_kind(const bus *b) { return b->kind; }
const char *bus_url(const bus *b) { return b->url; }
