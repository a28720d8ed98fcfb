/* udp:<group>:<port> host bus: python-can udp_multicast framing, loopback only, TTL 0.
 * Receive socket: bound to <port>, joined to <group> on the loopback interface.
 * Send socket: a second socket on an ephemeral port, so the receive side can recognise (by
 * source port) and skip the multicast echo of our own frames. */
#include "bus_impl.h"
#include "udpcan_codec.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

/* second socket per bus; index = pool slot (bus pointers are stable) */
static struct { struct bus *b; int tx_fd; uint16_t tx_port_be; } g_udp[BUS_MAX_OPEN];

static int slot_of(struct bus *b)
{
    for (int i = 0; i < BUS_MAX_OPEN; i++) if (g_udp[i].b == b) return i;
    return -1;
}

static double realtime_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int udp_recv(struct bus *b, bus_frame *f, uint64_t deadline_ns)
{
    const int s = slot_of(b);
    for (;;) {
        uint8_t buf[UDPCAN_MAX_DATAGRAM];
        struct sockaddr_in src;
        socklen_t sl = sizeof src;
        ssize_t n = recvfrom(b->fd, buf, sizeof buf, MSG_DONTWAIT, (struct sockaddr *)&src, &sl);
        if (n < 0) {
            if (errno == EINTR) continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK) return -1;
            const uint64_t now = bus_now_ns();
            if (deadline_ns == 0 || now >= deadline_ns) return 0;
            const uint64_t left = deadline_ns - now;
            struct timespec to = { (time_t)(left / 1000000000ull), (long)(left % 1000000000ull) };
            struct pollfd p = { .fd = b->fd, .events = POLLIN };
            int pr = ppoll(&p, 1, &to, NULL);
            if (pr < 0 && errno != EINTR) return -1;
            continue;
        }
        /* only from this host: 127.0.0.0/8, or 0.0.0.0, which a local sender without
         * IP_MULTICAST_IF (python-can) gets on a loopback-only namespace */
        const uint32_t sa = ntohl(src.sin_addr.s_addr);
        if ((sa >> 24) != 127 && sa != 0) { b->stats.rx_filtered++; continue; }
        if (s >= 0 && src.sin_port == g_udp[s].tx_port_be && !b->filter.recv_own) continue;
        const char *why = NULL;
        double ts;
        if (udpcan_decode(buf, (size_t)n, f, &ts, &why) != 0) {
            b->stats.rx_malformed++;
            continue;
        }
        if (f->error) { b->stats.rx_error_frames++; continue; }
        if (!bus_filter_accepts(&b->filter, f->id, f->extended)) { b->stats.rx_filtered++; continue; }
        f->t_rx_ns = bus_now_ns();
        b->stats.rx_frames++;
        return 1;
    }
}

static int udp_send(struct bus *b, const bus_frame *f)
{
    const int s = slot_of(b);
    uint8_t buf[UDPCAN_MAX_DATAGRAM];
    const size_t n = udpcan_encode(f, realtime_s(), buf, sizeof buf);
    struct sockaddr_in dst = { .sin_family = AF_INET, .sin_port = htons(b->udp.port) };
    dst.sin_addr.s_addr = b->udp.group_be;
    ssize_t w = n ? sendto(g_udp[s].tx_fd, buf, n, 0, (struct sockaddr *)&dst, sizeof dst) : -1;
    if (w != (ssize_t)n || n == 0) { b->stats.tx_errors++; return -1; }
    b->stats.tx_frames++;
    return 0;
}

static void udp_close(struct bus *b)
{
    const int s = slot_of(b);
    if (b->fd >= 0) close(b->fd);
    if (s >= 0) { if (g_udp[s].tx_fd >= 0) close(g_udp[s].tx_fd); g_udp[s].b = NULL; }
    b->fd = -1;
}

static const struct bus_ops udp_ops = { .recv = udp_recv, .send = udp_send, .close = udp_close };

static int fail(char *err, size_t errlen, const char *url, const char *step, int fd1, int fd2)
{
    snprintf(err, errlen, "bus '%s': %s failed: %s", url, step, strerror(errno));
    if (fd1 >= 0) close(fd1);
    if (fd2 >= 0) close(fd2);
    return -1;
}

int bus_udp_open(struct bus *b, const char *spec, char *err, size_t errlen)
{
    char group[64] = BUS_UDP_DEFAULT_GROUP;
    long port = BUS_UDP_DEFAULT_PORT;
    if (spec[0] != '\0') {
        const char *colon = strrchr(spec, ':');
        size_t glen = colon ? (size_t)(colon - spec) : strlen(spec);
        if (glen >= sizeof group) { snprintf(err, errlen, "bus '%s': group address too long", b->url); return -1; }
        if (glen > 0) { memcpy(group, spec, glen); group[glen] = '\0'; }
        if (colon) {
            char *end;
            port = strtol(colon + 1, &end, 10);
            if (*end != '\0' || port < 1 || port > 65535) {
                snprintf(err, errlen, "bus '%s': port '%s' is not a number in 1..65535", b->url, colon + 1);
                return -1;
            }
        }
    }
    struct in_addr ga;
    if (inet_pton(AF_INET, group, &ga) != 1 || (ntohl(ga.s_addr) >> 28) != 0xE) {
        snprintf(err, errlen, "bus '%s': '%s' is not an IPv4 multicast group (224.0.0.0/4)", b->url, group);
        return -1;
    }
    int s = -1;
    for (int i = 0; i < BUS_MAX_OPEN; i++) if (g_udp[i].b == NULL) { s = i; break; }
    if (s < 0) { snprintf(err, errlen, "bus '%s': too many udp buses", b->url); return -1; }

    const int one = 1, zero = 0;
    const unsigned char ttl = 0, loop = 1;
    struct in_addr lo = { htonl(INADDR_LOOPBACK) };

    int rx = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (rx < 0) return fail(err, errlen, b->url, "socket(AF_INET, SOCK_DGRAM)", -1, -1);
    if (setsockopt(rx, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0 ||
        setsockopt(rx, SOL_SOCKET, SO_REUSEPORT, &one, sizeof one) < 0)
        return fail(err, errlen, b->url, "setsockopt(SO_REUSEADDR/SO_REUSEPORT)", rx, -1);
    struct sockaddr_in addr = { .sin_family = AF_INET, .sin_port = htons((uint16_t)port) };
    addr.sin_addr = ga;           /* the group, not INADDR_ANY: no unicast datagrams from anywhere */
    if (bind(rx, (struct sockaddr *)&addr, sizeof addr) < 0)
        return fail(err, errlen, b->url, "bind", rx, -1);
    struct ip_mreq mreq = { .imr_multiaddr = ga, .imr_interface = lo };
    if (setsockopt(rx, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) < 0)
        return fail(err, errlen, b->url, "joining the group on loopback (IP_ADD_MEMBERSHIP; is lo up "
                    "with multicast? ip link set lo up multicast on)", rx, -1);
    /* only this group's datagrams, not every group bound to the port */
    (void)setsockopt(rx, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero);
    const int rcvbuf = 1 << 20;
    (void)setsockopt(rx, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);

    int tx = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (tx < 0) return fail(err, errlen, b->url, "socket (send side)", rx, -1);
    if (setsockopt(tx, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) < 0 ||
        setsockopt(tx, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) < 0 ||
        setsockopt(tx, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo) < 0)
        return fail(err, errlen, b->url, "setsockopt(IP_MULTICAST_TTL=0/LOOP/IF=lo)", rx, tx);
    struct sockaddr_in txa = { .sin_family = AF_INET, .sin_port = 0 };
    txa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(tx, (struct sockaddr *)&txa, sizeof txa) < 0)
        return fail(err, errlen, b->url, "bind (send side, 127.0.0.1)", rx, tx);
    socklen_t tl = sizeof txa;
    if (getsockname(tx, (struct sockaddr *)&txa, &tl) < 0)
        return fail(err, errlen, b->url, "getsockname", rx, tx);

    b->kind = BUS_KIND_UDP;
    b->ops = &udp_ops;
    b->fd = rx;
    b->udp.group_be = ga.s_addr;
    b->udp.port = (uint16_t)port;
    g_udp[s].b = b;
    g_udp[s].tx_fd = tx;
    g_udp[s].tx_port_be = txa.sin_port;
    return 0;
}
