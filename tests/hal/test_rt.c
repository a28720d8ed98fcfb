/* Tests of hal/rt.c: the absolute-deadline sleep of the tick (never early, not much late, a
 * past deadline returns at once), stack prefaulting, and the error returns of the scheduling
 * helpers (negative errno, never a crash). Privileged calls are only checked for their
 * contract: 0 or -errno. */
#include <errno.h>
#include <sched.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "rt.h"

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static void test_sleep_until_absolute(void **state)
{
    (void)state;
    const double waits_ms[] = { 0.2, 1.0, 7.5, 40.0 };
    for (size_t i = 0; i < 4; i++) {
        const uint64_t t0 = mono_ns(), dl = t0 + (uint64_t)(waits_ms[i] * 1e6);
        rt_sleep_until(dl);
        const uint64_t t1 = mono_ns();
        const double late_ms = ((double)t1 - (double)dl) * 1e-6;
        printf("sleep until +%.1f ms: woke %.3f ms after the deadline\n", waits_ms[i], late_ms);
        if (t1 < dl) fail_msg("woke %.3f ms before the deadline +%.1f ms", -late_ms, waits_ms[i]);
        if (late_ms > 50.0) fail_msg("woke %.3f ms after the deadline +%.1f ms (> 50 ms)", late_ms, waits_ms[i]);
    }
    /* a deadline in the past (an overrun) returns at once: no catching up by sleeping */
    const uint64_t t0 = mono_ns();
    rt_sleep_until(t0 - 5000000ull);
    rt_sleep_until(0);
    const double dt_ms = (double)(mono_ns() - t0) * 1e-6;
    if (dt_ms > 5.0) fail_msg("past deadlines took %.3f ms", dt_ms);
}

static void test_prefault_stack(void **state)
{
    (void)state;
    rt_prefault_stack(64 * 1024);        /* what armctl's RT thread asks for */
    rt_prefault_stack(4096);
    rt_prefault_stack(1);
}

static void test_scheduling_errors(void **state)
{
    (void)state;
    /* SCHED_FIFO priorities are 1..99: 0 and 100 are invalid whoever asks */
    int r = rt_set_fifo(100);
    if (r != -EINVAL) fail_msg("rt_set_fifo(100) = %d, expected -EINVAL (%d)", r, -EINVAL);
    r = rt_set_fifo(0);
    if (r != -EINVAL) fail_msg("rt_set_fifo(0) = %d, expected -EINVAL (%d)", r, -EINVAL);
    /* a valid priority: 0, or -EPERM without the capability */
    r = rt_set_fifo(10);
    printf("rt_set_fifo(10) = %d (%s)\n", r, r ? strerror(-r) : "ok");
    if (r != 0 && r != -EPERM) fail_msg("rt_set_fifo(10) = %d, expected 0 or -EPERM", r);
    if (r == 0) {
        struct sched_param sp = { .sched_priority = 0 };
        (void)sched_setscheduler(0, SCHED_OTHER, &sp);   /* back to normal for the other tests */
    }
    /* pinning: an allowed CPU works, a CPU that is not there is refused */
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    assert_int_equal(sched_getaffinity(0, sizeof allowed, &allowed), 0);
    int first = -1;
    for (int c = 0; c < CPU_SETSIZE; c++) if (CPU_ISSET(c, &allowed)) { first = c; break; }
    assert_true(first >= 0);
    r = rt_pin_cpu(first);
    if (r != 0) fail_msg("rt_pin_cpu(%d) (an allowed CPU) = %d", first, r);
    r = rt_pin_cpu(CPU_SETSIZE - 1);
    if (CPU_COUNT(&allowed) < CPU_SETSIZE && !CPU_ISSET(CPU_SETSIZE - 1, &allowed) && r != -EINVAL)
        fail_msg("rt_pin_cpu(%d) (no such CPU) = %d, expected -EINVAL", CPU_SETSIZE - 1, r);
    assert_int_equal(sched_setaffinity(0, sizeof allowed, &allowed), 0);
    /* rt_lock_memory is not called here: under ASan, mlockall(MCL_FUTURE) would try to pin
     * the sanitizer's shadow memory */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sleep_until_absolute),
        cmocka_unit_test(test_prefault_stack),
        cmocka_unit_test(test_scheduling_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
