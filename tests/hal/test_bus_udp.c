/* Tests of hal/bus.c + hal/bus_udp.c: two buses in one process on a private group/port, the
 * receive filter and its counters, own-echo suppression, malformed datagrams, the receive
 * deadline, URL errors, the SocketCAN refusal on a kernel without AF_CAN, and interop with
 * python-can's udp_multicast interface in both directions.
 * Run inside tools/netns-run.sh (tests/run.sh does): multicast stays on loopback, TTL 0. */
#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "bus.h"

#define GROUP "239.74.163.9"
#define PORT 43999
#define URL "udp:" GROUP ":43999"
#define PY_PORT 43998
#define PY_URL "udp:" GROUP ":43998"

/* ------------------------------------------------------------------------------------------ */
/* Fixture                                                                                    */

static bus *g_opened[16];          /* closed by the teardown when a test fails half-way */
static size_t g_n_opened;

static int close_all(void **state)
{
    (void)state;
    for (size_t i = 0; i < g_n_opened; i++) bus_close(g_opened[i]);
    g_n_opened = 0;
    return 0;
}

static bus *open_or_fail(const char *url, const uint32_t *ids, size_t n, bool own)
{
    bus_filter flt = { .n_ids = n, .recv_own = own };
    for (size_t i = 0; i < n; i++) flt.ids[i] = ids[i];
    char err[512] = "";
    bus *b = bus_open(url, &flt, err, sizeof err);
    if (b == NULL) fail_msg("bus_open(%s): %s", url, err);
    if (g_n_opened < 16) g_opened[g_n_opened++] = b;
    return b;
}

static bus_frame frame(uint32_t id, bool ext, uint8_t len, uint8_t seed)
{
    bus_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.extended = ext;
    f.len = len;
    f.fd = len > 8;
    for (uint8_t i = 0; i < len; i++) f.data[i] = (uint8_t)(seed ^ (i * 11u));
    return f;
}

static void send_or_fail(bus *b, const bus_frame *f)
{
    if (bus_send(b, f) != 0) fail_msg("bus_send id 0x%X failed: %s", f->id, strerror(errno));
}

/* next frame within timeout_ms, or fail */
static bus_frame recv_or_fail(bus *b, int timeout_ms, const char *what)
{
    bus_frame f;
    const int rc = bus_recv(b, &f, bus_now_ns() + (uint64_t)timeout_ms * 1000000ull);
    if (rc != 1) fail_msg("%s: bus_recv returned %d within %d ms, expected a frame", what, rc, timeout_ms);
    return f;
}

static void expect_frame(const bus_frame *got, const bus_frame *want, const char *what)
{
    if (got->id != want->id || got->len != want->len || got->extended != want->extended ||
        memcmp(got->data, want->data, want->len) != 0)
        fail_msg("%s: got id 0x%X len %u ext %d, expected id 0x%X len %u ext %d", what, got->id, got->len,
                 got->extended, want->id, want->len, want->extended);
}

static void expect_nothing(bus *b, int timeout_ms, const char *what)
{
    bus_frame f;
    const int rc = bus_recv(b, &f, bus_now_ns() + (uint64_t)timeout_ms * 1000000ull);
    if (rc != 0) fail_msg("%s: bus_recv returned %d (id 0x%X), expected nothing", what, rc, rc == 1 ? f.id : 0);
}

/* ------------------------------------------------------------------------------------------ */
/* Tests                                                                                       */

static void test_filter_delivers_exact_ids(void **state)
{
    (void)state;
    /* Fixture: A sends (accepts all), B accepts exactly 0x101 and 0x18ABCDEF */
    bus *a = open_or_fail(URL, NULL, 0, false);
    const uint32_t ids[] = { 0x101, 0x18ABCDEF };
    bus *b = open_or_fail(URL, ids, 2, false);
    assert_int_equal(bus_get_kind(a), BUS_KIND_UDP);
    assert_string_equal(bus_url(b), URL);
    const bus_frame f1 = frame(0x101, false, 6, 1), fx = frame(0x555, false, 8, 2),
                    f2 = frame(0x18ABCDEF, true, 8, 3), fy = frame(0x102, false, 6, 4),
                    fd = frame(0x101, false, 64, 5);
    /* Test */
    send_or_fail(a, &f1);
    send_or_fail(a, &fx);
    send_or_fail(a, &f2);
    send_or_fail(a, &fy);
    send_or_fail(a, &fd);
    /* Assert: the accepted ones arrive in order, the others are counted, not delivered */
    bus_frame g = recv_or_fail(b, 1000, "first accepted frame");
    expect_frame(&g, &f1, "0x101");
    if (g.t_rx_ns == 0) fail_msg("no receive time stamped");
    g = recv_or_fail(b, 1000, "second accepted frame");
    expect_frame(&g, &f2, "0x18ABCDEF");
    g = recv_or_fail(b, 1000, "FD frame");
    expect_frame(&g, &fd, "FD 0x101");
    if (!g.fd) fail_msg("64-byte frame arrived without the fd flag");
    expect_nothing(b, 50, "after the accepted frames");
    const bus_stats *sb = bus_get_stats(b), *sa = bus_get_stats(a);
    printf("B: rx %llu filtered %llu malformed %llu; A: tx %llu\n", (unsigned long long)sb->rx_frames,
           (unsigned long long)sb->rx_filtered, (unsigned long long)sb->rx_malformed, (unsigned long long)sa->tx_frames);
    if (sb->rx_frames != 3 || sb->rx_filtered != 2 || sb->rx_malformed != 0)
        fail_msg("B counted rx %llu filtered %llu malformed %llu, expected 3 / 2 / 0", (unsigned long long)sb->rx_frames,
                 (unsigned long long)sb->rx_filtered, (unsigned long long)sb->rx_malformed);
    if (sa->tx_frames != 5 || sa->tx_errors != 0) fail_msg("A counted tx %llu errors %llu, expected 5 / 0",
                                                           (unsigned long long)sa->tx_frames, (unsigned long long)sa->tx_errors);
    bus_close(a);
    bus_close(b);
}

/* The filter's IDs name a frame format too, as on SocketCAN (bus_socketcan.c sets
 * CAN_EFF_FLAG in the mask: IDs above 0x7FF match extended frames only, the others standard
 * frames only): an extended frame 0x00000101 is not the standard 0x101 a drive replies on. */
static void test_filter_matches_frame_format(void **state)
{
    (void)state;
    bus *a = open_or_fail(URL, NULL, 0, false);
    const uint32_t ids[] = { 0x101, 0x18ABCDEF };
    bus *b = open_or_fail(URL, ids, 2, false);
    const bus_frame ext_small = frame(0x101, true, 6, 1), std_ok = frame(0x101, false, 6, 2);
    send_or_fail(a, &ext_small);
    send_or_fail(a, &std_ok);
    bus_frame g = recv_or_fail(b, 1000, "the standard 0x101");
    if (g.extended) fail_msg("extended frame 0x%08X delivered through a filter for standard ID 0x101", g.id);
    expect_frame(&g, &std_ok, "standard 0x101");
    expect_nothing(b, 50, "after the standard frame");
    if (bus_get_stats(b)->rx_filtered != 1)
        fail_msg("rx_filtered %llu, expected 1 (the extended 0x00000101)", (unsigned long long)bus_get_stats(b)->rx_filtered);
    /* an empty filter still accepts both formats */
    bus *c = open_or_fail(URL, NULL, 0, false);
    send_or_fail(a, &ext_small);
    g = recv_or_fail(c, 1000, "extended frame, empty filter");
    expect_frame(&g, &ext_small, "extended 0x101, empty filter");
    bus_close(a);
    bus_close(b);
    bus_close(c);
}

static void test_own_echo(void **state)
{
    (void)state;
    bus *a = open_or_fail(URL, NULL, 0, false);
    bus *b = open_or_fail(URL, NULL, 0, false);
    const bus_frame f = frame(0x201, false, 8, 7);
    send_or_fail(a, &f);
    bus_frame g = recv_or_fail(b, 1000, "B hears A");
    expect_frame(&g, &f, "A -> B");
    expect_nothing(a, 100, "A must not hear its own frame");
    const bus_frame h = frame(0x202, false, 3, 8);
    send_or_fail(b, &h);                        /* but A does hear B */
    g = recv_or_fail(a, 1000, "A hears B");
    expect_frame(&g, &h, "B -> A");
    expect_nothing(b, 50, "B must not hear its own frame");
    if (bus_get_stats(a)->rx_filtered != 0) fail_msg("own echo was counted as filtered");
    bus_close(a);
    bus_close(b);

    /* with recv_own, the echo comes back */
    bus *c = open_or_fail(URL, NULL, 0, true);
    const bus_frame k = frame(0x1234567, true, 5, 9);
    send_or_fail(c, &k);
    g = recv_or_fail(c, 1000, "recv_own echo");
    expect_frame(&g, &k, "own echo");
    bus_close(c);
}

static void test_malformed_datagram_counted(void **state)
{
    (void)state;
    bus *b = open_or_fail(URL, NULL, 0, false);
    /* a raw UDP sender on loopback, TTL 0 */
    int s = socket(AF_INET, SOCK_DGRAM, 0);
    assert_true(s >= 0);
    const unsigned char ttl = 0;
    struct in_addr lo = { htonl(INADDR_LOOPBACK) };
    assert_int_equal(setsockopt(s, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl), 0);
    assert_int_equal(setsockopt(s, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo), 0);
    struct sockaddr_in dst = { .sin_family = AF_INET, .sin_port = htons(PORT) };
    inet_pton(AF_INET, GROUP, &dst.sin_addr);
    const char garbage[] = "\x8b\xa9timestampGARBAGE\xff\xc1";
    if (sendto(s, garbage, sizeof garbage - 1, 0, (struct sockaddr *)&dst, sizeof dst) != (ssize_t)(sizeof garbage - 1))
        fail_msg("sendto: %s", strerror(errno));
    const uint8_t not_map[3] = { 0x93, 0x01, 0x02 };
    assert_int_equal(sendto(s, not_map, 3, 0, (struct sockaddr *)&dst, sizeof dst), 3);
    /* and then a good frame from a bus, which must still come through */
    bus *a = open_or_fail(URL, NULL, 0, false);
    const bus_frame f = frame(0x301, false, 2, 1);
    send_or_fail(a, &f);
    bus_frame g = recv_or_fail(b, 1000, "good frame after garbage");
    expect_frame(&g, &f, "after garbage");
    if (bus_get_stats(b)->rx_malformed != 2)
        fail_msg("rx_malformed %llu, expected 2 (two garbage datagrams)", (unsigned long long)bus_get_stats(b)->rx_malformed);
    close(s);
    bus_close(a);
    bus_close(b);
}

static void test_recv_deadline(void **state)
{
    (void)state;
    bus *b = open_or_fail(URL, NULL, 0, false);
    bus_frame f;
    /* deadline 0: do not wait */
    uint64_t t0 = bus_now_ns();
    int rc = bus_recv(b, &f, 0);
    double dt_ms = (double)(bus_now_ns() - t0) * 1e-6;
    if (rc != 0 || dt_ms > 5.0) fail_msg("deadline 0: rc %d after %.3f ms, expected 0 at once", rc, dt_ms);
    const double waits_ms[] = { 1.0, 30.0, 120.0 };
    for (int k = 0; k < 3; k++) {
        t0 = bus_now_ns();
        const uint64_t dl = t0 + (uint64_t)(waits_ms[k] * 1e6);
        rc = bus_recv(b, &f, dl);
        const uint64_t t1 = bus_now_ns();
        dt_ms = (double)(t1 - t0) * 1e-6;
        printf("deadline %.0f ms: returned %d after %.3f ms\n", waits_ms[k], rc, dt_ms);
        if (rc != 0) fail_msg("deadline %.0f ms: rc %d, expected 0", waits_ms[k], rc);
        if (t1 < dl) fail_msg("deadline %.0f ms: returned %.3f ms early", waits_ms[k], (double)(dl - t1) * 1e-6);
        if (dt_ms > waits_ms[k] + 50.0) fail_msg("deadline %.0f ms: returned after %.3f ms (> +50 ms)", waits_ms[k], dt_ms);
    }
    /* a deadline in the past: no wait either */
    t0 = bus_now_ns();
    rc = bus_recv(b, &f, t0 - 1000000);
    dt_ms = (double)(bus_now_ns() - t0) * 1e-6;
    if (rc != 0 || dt_ms > 5.0) fail_msg("past deadline: rc %d after %.3f ms", rc, dt_ms);
    bus_close(b);
}

static void expect_refusal(const char *url, const char *must1, const char *must2)
{
    char err[512] = "";
    bus *b = bus_open(url, NULL, err, sizeof err);
    if (b != NULL) { bus_close(b); fail_msg("bus_open('%s') succeeded; expected a refusal", url); }
    printf("%-28s -> %s\n", url, err);
    if (url[0] && strstr(err, url) == NULL) fail_msg("message for '%s' does not name the URL: %s", url, err);
    if (must1 && strstr(err, must1) == NULL) fail_msg("message for '%s' lacks '%s': %s", url, must1, err);
    if (must2 && strstr(err, must2) == NULL) fail_msg("message for '%s' lacks '%s': %s", url, must2, err);
}

static void test_bad_urls(void **state)
{
    (void)state;
    expect_refusal("tcp:239.1.2.3:5000", "unknown bus type", "udp:");
    expect_refusal("can0", "unknown bus type", "socketcan:");
    expect_refusal("udp:10.1.2.3:43999", "10.1.2.3", "multicast");
    expect_refusal("udp:not-an-ip:43999", "not-an-ip", "multicast");
    expect_refusal("udp:239.1.2.3:99999", "port", "99999");
    expect_refusal("udp:239.1.2.3:0", "port", "1..65535");
    expect_refusal("udp:239.1.2.3:12ab", "port", "12ab");
    expect_refusal("udp:239.1.2.3:", "port", NULL);
    expect_refusal("", "empty", NULL);
    expect_refusal("socketcan:", "interface name", NULL);
    /* the static pool holds 4 buses: the fifth is refused, naming its URL */
    bus *pool[4];
    for (int i = 0; i < 4; i++) pool[i] = open_or_fail(URL, NULL, 0, false);
    char perr[256] = "";
    bus *fifth = bus_open("udp:239.74.163.9:43996", NULL, perr, sizeof perr);
    if (fifth != NULL) { bus_close(fifth); fail_msg("a fifth bus opened"); }
    printf("fifth bus -> %s\n", perr);
    if (strstr(perr, "udp:239.74.163.9:43996") == NULL || strstr(perr, "4") == NULL)
        fail_msg("pool refusal '%s' does not name the URL and the limit", perr);
    for (int i = 0; i < 4; i++) bus_close(pool[i]);
    /* and closing frees the slots */
    bus *again = open_or_fail(URL, NULL, 0, false);
    bus_close(again);
    /* a filter with too many IDs is refused too */
    bus_filter big = { .n_ids = ARMCTL_MAX_FILTER_IDS + 1 };
    char err[256] = "";
    if (bus_open(URL, &big, err, sizeof err) != NULL) fail_msg("%zu filter IDs accepted", big.n_ids);
    if (strstr(err, URL) == NULL) fail_msg("filter refusal does not name the URL: %s", err);
}

static void test_socketcan_refusal(void **state)
{
    (void)state;
    int probe = socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
    if (probe >= 0) {
        close(probe);
        printf("socket(PF_CAN) works on this kernel: the 'no SocketCAN' message cannot be checked here "
               "(the refusal is then about the missing interface)\n");
        char err[512] = "";
        bus *b = bus_open("socketcan:armctl_nosuch0", NULL, err, sizeof err);
        if (b) { bus_close(b); fail_msg("socketcan:armctl_nosuch0 opened"); }
        if (strstr(err, "socketcan:armctl_nosuch0") == NULL) fail_msg("message does not name the URL: %s", err);
        skip();
    }
    printf("socket(PF_CAN) fails here (%s), as expected on this kernel\n", strerror(errno));
    expect_refusal("socketcan:can0", "no SocketCAN", "udp:");
}

/* ------------------------------------------------------------------------------------------ */
/* python-can interop                                                                          */

static const char *PY =
    "import sys, time, can\n"
    "group, port = sys.argv[1], int(sys.argv[2])\n"
    "bus = can.Bus(interface='udp_multicast', channel=group, port=port, hop_limit=0)\n"
    "print('READY', flush=True)\n"
    "want = {0x201, 0x1BCDEF02, 0x203}\n"
    "got = set()\n"
    "t_end = time.time() + 10\n"
    "while len(got) < 3 and time.time() < t_end:\n"
    "    m = bus.recv(timeout=0.5)\n"
    "    if m is None or m.arbitration_id not in want or m.arbitration_id in got: continue\n"
    "    got.add(m.arbitration_id)\n"
    "    print('RX %x %d %d %s' % (m.arbitration_id, m.is_extended_id, m.is_fd, m.data.hex()), flush=True)\n"
    "for aid, ext, data in [(0x301, False, b'\\x01\\x02\\x03'), (0x1ABCDE01, True, bytes(range(8))), (0x303, False, b'')]:\n"
    "    bus.send(can.Message(arbitration_id=aid, is_extended_id=ext, data=data))\n"
    "print('SENT', flush=True)\n"
    "time.sleep(0.3)\n"
    "bus.shutdown()\n";

/* reads one line from fd within timeout_ms into line; false on timeout/EOF */
static bool read_line(int fd, char *line, size_t n, int timeout_ms)
{
    size_t k = 0;
    const uint64_t end = bus_now_ns() + (uint64_t)timeout_ms * 1000000ull;
    while (k + 1 < n) {
        const uint64_t now = bus_now_ns();
        if (now >= end) break;
        struct pollfd p = { .fd = fd, .events = POLLIN };
        if (poll(&p, 1, (int)((end - now) / 1000000ull) + 1) <= 0) continue;
        char ch;
        if (read(fd, &ch, 1) != 1) break;
        if (ch == '\n') { line[k] = '\0'; return true; }
        line[k++] = ch;
    }
    line[k] = '\0';
    return false;
}

static void test_python_can_interop(void **state)
{
    (void)state;
    const char *py = ARMCTL_SRC_DIR "/.venv/bin/python";
    if (access(py, X_OK) != 0) fail_msg("%s not found (make deps)", py);
    const uint32_t ids[] = { 0x301, 0x1ABCDE01, 0x303 };
    bus *b = open_or_fail(PY_URL, ids, 3, false);
    int pfd[2];
    assert_int_equal(pipe(pfd), 0);
    const pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dup2(pfd[1], 1);
        close(pfd[0]);
        close(pfd[1]);
        char port[16];
        snprintf(port, sizeof port, "%d", PY_PORT);
        execl(py, py, "-c", PY, GROUP, port, (char *)NULL);
        _exit(127);
    }
    close(pfd[1]);
    char line[512];
    if (!read_line(pfd[0], line, sizeof line, 20000) || strcmp(line, "READY") != 0) {
        kill(pid, SIGKILL);
        waitpid(pid, NULL, 0);
        fail_msg("python-can did not come up (first line '%s')", line);
    }
    /* C -> python: standard, extended, FD 64 bytes */
    const bus_frame out[3] = { frame(0x201, false, 2, 0xA0), frame(0x1BCDEF02, true, 8, 0x5A), frame(0x203, false, 64, 0x33) };
    for (int i = 0; i < 3; i++) send_or_fail(b, &out[i]);
    char want[3][256];
    for (int i = 0; i < 3; i++) {
        int k = snprintf(want[i], sizeof want[i], "RX %x %d %d ", out[i].id, out[i].extended, out[i].fd);
        for (int j = 0; j < out[i].len; j++) k += snprintf(want[i] + k, sizeof want[i] - (size_t)k, "%02x", out[i].data[j]);
    }
    for (int i = 0; i < 3; i++) {
        if (!read_line(pfd[0], line, sizeof line, 10000)) {
            kill(pid, SIGKILL);
            waitpid(pid, NULL, 0);
            fail_msg("python-can received only %d of our 3 frames", i);
        }
        printf("python: %s\n", line);
        if (strcmp(line, want[i]) != 0) {
            kill(pid, SIGKILL);
            waitpid(pid, NULL, 0);
            fail_msg("python-can decoded '%s', expected '%s'", line, want[i]);
        }
    }
    /* python -> C */
    const uint8_t d8[8] = { 0, 1, 2, 3, 4, 5, 6, 7 }, d3[3] = { 1, 2, 3 };
    bus_frame exp[3] = { frame(0x301, false, 3, 0), frame(0x1ABCDE01, true, 8, 0), frame(0x303, false, 0, 0) };
    memcpy(exp[0].data, d3, 3);
    memcpy(exp[1].data, d8, 8);
    for (int i = 0; i < 3; i++) {
        bus_frame g;
        const int rc = bus_recv(b, &g, bus_now_ns() + 10000000000ull);
        if (rc != 1) { kill(pid, SIGKILL); waitpid(pid, NULL, 0); fail_msg("frame %d from python-can did not arrive (rc %d)", i, rc); }
        printf("C: id 0x%X ext %d len %u\n", g.id, g.extended, g.len);
        expect_frame(&g, &exp[i], "python-can -> armctl");
        if (g.fd) fail_msg("classic frame from python-can decoded as FD");
    }
    if (bus_get_stats(b)->rx_malformed != 0) fail_msg("python-can datagrams counted as malformed");
    read_line(pfd[0], line, sizeof line, 5000);     /* SENT */
    int status = 0;
    waitpid(pid, &status, 0);
    close(pfd[0]);
    bus_close(b);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) fail_msg("python-can side exited with status 0x%x", status);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_filter_delivers_exact_ids, close_all),
        cmocka_unit_test_teardown(test_filter_matches_frame_format, close_all),
        cmocka_unit_test_teardown(test_own_echo, close_all),
        cmocka_unit_test_teardown(test_malformed_datagram_counted, close_all),
        cmocka_unit_test_teardown(test_recv_deadline, close_all),
        cmocka_unit_test_teardown(test_bad_urls, close_all),
        cmocka_unit_test_teardown(test_socketcan_refusal, close_all),
        cmocka_unit_test_teardown(test_python_can_interop, close_all),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
