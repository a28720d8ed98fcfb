/* One CAN bus interface, two implementations chosen by URL at open time:
 *   socketcan:<ifname>        raw SocketCAN (bus_socketcan.c)
 *   udp:[<group>[:<port>]]    host bus, python-can udp_multicast encoding (bus_udp.c)
 * Both apply the same receive filter (exact IDs) and count what they drop. After bus_open()
 * no function here allocates; bus_recv/bus_send make one syscall each (plus poll on wait). */
#ifndef ARMCTL_BUS_H
#define ARMCTL_BUS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "armctl_limits.h"

#define BUS_FRAME_MAX_LEN 64          /* CAN FD payload; classic CAN uses up to 8 */
#define BUS_UDP_DEFAULT_GROUP "239.74.163.2"
#define BUS_UDP_DEFAULT_PORT  43113

typedef struct {
    uint32_t id;                      /* 11- or 29-bit identifier (no flag bits) */
    uint8_t  len;                     /* payload bytes, 0..8 (0..64 with fd) */
    bool     extended;                /* 29-bit identifier */
    bool     fd;                      /* CAN FD frame */
    bool     error;                   /* error frame (id holds CAN_ERR_* class bits) */
    uint64_t t_rx_ns;                 /* receive time, CLOCK_MONOTONIC [ns]; 0 on send */
    uint8_t  data[BUS_FRAME_MAX_LEN];
} bus_frame;

typedef struct {
    uint64_t rx_frames;               /* frames accepted by the filter */
    uint64_t tx_frames;               /* frames sent in full */
    uint64_t rx_filtered;             /* frames dropped in user space: ID not in the filter */
    uint64_t rx_malformed;            /* datagrams or frames that did not decode */
    uint64_t rx_error_frames;         /* CAN error frames seen */
    uint64_t tx_errors;               /* sends that failed or were short */
    uint64_t kernel_drops;            /* SO_RXQ_OVFL count (socketcan) */
} bus_stats;

typedef enum { BUS_KIND_SOCKETCAN, BUS_KIND_UDP, BUS_KIND_FAKE } bus_kind;

typedef struct bus bus;               /* opaque; storage is static in the implementation */

typedef struct {
    uint32_t ids[ARMCTL_MAX_FILTER_IDS]; /* exact IDs to accept; n_ids == 0 accepts all */
    size_t   n_ids;
    bool     recv_own;                /* also receive our own frames (udp: loopback echo) */
} bus_filter;

/* Opens the bus named by url. On failure returns NULL and writes a message naming the URL,
 * the failing step and the alternatives into err (errlen bytes). */
bus *bus_open(const char *url, const bus_filter *filter, char *err, size_t errlen);
void bus_close(bus *b);

/* Waits until a frame is available or the absolute CLOCK_MONOTONIC deadline passes.
 * Returns 1 with *f filled, 0 on deadline, -1 on a hard error (errno set).
 * deadline_ns == 0 means do not wait. Frames outside the filter are counted and skipped. */
int  bus_recv(bus *b, bus_frame *f, uint64_t deadline_ns);

/* Sends one frame; returns 0 when the whole frame went out, -1 otherwise (counted). */
int  bus_send(bus *b, const bus_frame *f);

const bus_stats *bus_get_stats(const bus *b);
bus_kind bus_get_kind(const bus *b);
const char *bus_url(const bus *b);

/* CLOCK_MONOTONIC now [ns]. */
uint64_t bus_now_ns(void);

#endif
