/* Real-time thread helpers: memory locking, stack prefaulting, SCHED_FIFO, CPU pinning and
 * the absolute-deadline sleep of the tick. Called at start-up (all but rt_sleep_until). */
#ifndef ARMCTL_RT_H
#define ARMCTL_RT_H

#include <stddef.h>
#include <stdint.h>

/* mlockall(MCL_CURRENT | MCL_FUTURE); 0 or -errno. */
int  rt_lock_memory(void);
/* Touch stack_bytes of the calling thread's stack so no page fault happens later. */
void rt_prefault_stack(size_t stack_bytes);
/* SCHED_FIFO at priority for the calling thread; 0 or -errno. */
int  rt_set_fifo(int priority);
/* Pin the calling thread to cpu; 0 or -errno. */
int  rt_pin_cpu(int cpu);
/* clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) until t_ns, restarting on EINTR. */
void rt_sleep_until(uint64_t t_ns);

#endif
