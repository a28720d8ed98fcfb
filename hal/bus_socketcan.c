/* socketcan:<ifname>: raw CAN the way can-utils does it (candump.c, cansend.c):
 * CAN_RAW_FILTER on exactly the configured IDs, CAN_RAW_ERR_FILTER for bus errors,
 * SO_RXQ_OVFL for kernel drops, SO_TIMESTAMPNS for receive times, CAN FD enabled, and a
 * write() that must take the whole frame. */
#include "bus_impl.h"

#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

static uint64_t ts_to_mono_ns(const struct timespec *rt)
{
    /* the kernel stamps with CLOCK_REALTIME; shift it onto CLOCK_MONOTONIC */
    struct timespec now_rt;
    clock_gettime(CLOCK_REALTIME, &now_rt);
    const int64_t age_ns = ((int64_t)now_rt.tv_sec - rt->tv_sec) * 1000000000ll + (now_rt.tv_nsec - rt->tv_nsec);
    const uint64_t mono = bus_now_ns();
    return age_ns > 0 && (uint64_t)age_ns < mono ? mono - (uint64_t)age_ns : mono;
}

static int sc_recv(struct bus *b, bus_frame *f, uint64_t deadline_ns)
{
    for (;;) {
        struct canfd_frame cf;
        char ctrl[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t))];
        struct iovec iov = { .iov_base = &cf, .iov_len = sizeof cf };
        struct msghdr msg = { .msg_iov = &iov, .msg_iovlen = 1, .msg_control = ctrl,
                              .msg_controllen = sizeof ctrl };
        ssize_t n = recvmsg(b->fd, &msg, MSG_DONTWAIT);
        if (n < 0) {
            if (errno == EINTR) continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK) return -1;
            const uint64_t now = bus_now_ns();
            if (deadline_ns == 0 || now >= deadline_ns) return 0;
            const uint64_t left = deadline_ns - now;
            struct timespec to = { (time_t)(left / 1000000000ull), (long)(left % 1000000000ull) };
            struct pollfd p = { .fd = b->fd, .events = POLLIN };
            if (ppoll(&p, 1, &to, NULL) < 0 && errno != EINTR) return -1;
            continue;
        }
        uint64_t t_ns = 0;
        for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
            if (c->cmsg_level != SOL_SOCKET) continue;
            if (c->cmsg_type == SO_TIMESTAMPNS) {
                struct timespec ts; memcpy(&ts, CMSG_DATA(c), sizeof ts);
                t_ns = ts_to_mono_ns(&ts);
            } else if (c->cmsg_type == SO_RXQ_OVFL) {
                uint32_t d; memcpy(&d, CMSG_DATA(c), sizeof d);
                b->stats.kernel_drops = d;
            }
        }
        if (n != CAN_MTU && n != CANFD_MTU) { b->stats.rx_malformed++; continue; }
        memset(f, 0, sizeof *f);
        if (cf.can_id & CAN_ERR_FLAG) {
            b->stats.rx_error_frames++;
            continue;
        }
        if (cf.can_id & CAN_RTR_FLAG) { b->stats.rx_malformed++; continue; }
        f->extended = (cf.can_id & CAN_EFF_FLAG) != 0;
        f->id = cf.can_id & (f->extended ? CAN_EFF_MASK : CAN_SFF_MASK);
        f->fd = n == CANFD_MTU;
        if (cf.len > (f->fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)) { b->stats.rx_malformed++; continue; }
        f->len = cf.len;
        memcpy(f->data, cf.data, cf.len);
        /* the kernel filter already did this; kept for frames from before setsockopt */
        if (!bus_filter_accepts(&b->filter, f->id, f->extended)) { b->stats.rx_filtered++; continue; }
        f->t_rx_ns = t_ns ? t_ns : bus_now_ns();
        b->stats.rx_frames++;
        return 1;
    }
}

static int sc_send(struct bus *b, const bus_frame *f)
{
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id | (f->extended ? CAN_EFF_FLAG : 0);
    cf.len = f->len;
    memcpy(cf.data, f->data, f->len);
    const size_t mtu = f->fd ? CANFD_MTU : CAN_MTU;
    ssize_t w = write(b->fd, &cf, mtu);
    if (w != (ssize_t)mtu) { b->stats.tx_errors++; return -1; }
    b->stats.tx_frames++;
    return 0;
}

static void sc_close(struct bus *b)
{
    if (b->fd >= 0) close(b->fd);
    b->fd = -1;
}

static const struct bus_ops sc_ops = { .recv = sc_recv, .send = sc_send, .close = sc_close };

int bus_socketcan_open(struct bus *b, const char *ifname, char *err, size_t errlen)
{
    if (ifname[0] == '\0' || strlen(ifname) >= IFNAMSIZ) {
        snprintf(err, errlen, "bus '%s': interface name must be 1..%d characters", b->url, IFNAMSIZ - 1);
        return -1;
    }
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        if (errno == EAFNOSUPPORT || errno == EPROTONOSUPPORT) {
            snprintf(err, errlen, "bus '%s': this kernel has no SocketCAN (socket(PF_CAN, SOCK_RAW, "
                     "CAN_RAW): %s; try 'modprobe can-raw'). Alternatives: the host bus "
                     "--bus udp:%s:%d, or 'make hil' to run on vcan inside a VM",
                     b->url, strerror(errno), BUS_UDP_DEFAULT_GROUP, BUS_UDP_DEFAULT_PORT);
        } else {
            snprintf(err, errlen, "bus '%s': socket(PF_CAN) failed: %s", b->url, strerror(errno));
        }
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        snprintf(err, errlen, "bus '%s': no CAN interface '%s' (%s); bring it up first, e.g. "
                 "'ip link set %s up type can bitrate 1000000' or for tests "
                 "'ip link add dev %s type vcan && ip link set up %s'",
                 b->url, ifname, strerror(errno), ifname, ifname, ifname);
        close(fd);
        return -1;
    }
    struct can_filter flt[ARMCTL_MAX_FILTER_IDS];
    for (size_t i = 0; i < b->filter.n_ids; i++) {
        const bool eff = b->filter.ids[i] > CAN_SFF_MASK;
        flt[i].can_id = b->filter.ids[i] | (eff ? CAN_EFF_FLAG : 0);
        flt[i].can_mask = (eff ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    const int one = 1;
    const int own = b->filter.recv_own ? 1 : 0;
    if ((b->filter.n_ids > 0 &&
         setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, (socklen_t)(b->filter.n_ids * sizeof flt[0])) < 0) ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof one) < 0) {
        snprintf(err, errlen, "bus '%s': setsockopt(SOL_CAN_RAW filter/error/fd) failed: %s", b->url, strerror(errno));
        close(fd);
        return -1;
    }
    (void)setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
    (void)setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        snprintf(err, errlen, "bus '%s': bind to '%s' failed: %s", b->url, ifname, strerror(errno));
        close(fd);
        return -1;
    }
    b->kind = BUS_KIND_SOCKETCAN;
    b->ops = &sc_ops;
    b->fd = fd;
    return 0;
}
