#include "rt.h"

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

int rt_lock_memory(void)
{
    return mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : -errno;
}

void rt_prefault_stack(size_t stack_bytes)
{
    /* volatile so the compiler keeps the writes; one per page is enough */
    unsigned char buf[stack_bytes];
    volatile unsigned char *p = buf;
    for (size_t i = 0; i < stack_bytes; i += 4096) p[i] = 0;
    p[stack_bytes - 1] = 0;
}

int rt_set_fifo(int priority)
{
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = priority;
    return -pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
}

int rt_pin_cpu(int cpu)
{
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    return -pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

void rt_sleep_until(uint64_t t_ns)
{
    const struct timespec ts = { (time_t)(t_ns / 1000000000ull), (long)(t_ns % 1000000000ull) };
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}
