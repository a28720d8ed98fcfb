/* Lock-free single-producer single-consumer ring of fixed-size records (C11 atomics).
 * The RT thread produces samples/events and consumes commands; the telemetry thread does the
 * opposite. Storage is caller-provided and sized at build time; push never blocks (a full ring
 * drops the record and says so). */
#ifndef ARMCTL_SPSC_H
#define ARMCTL_SPSC_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>
#include <string.h>

typedef struct {
    _Alignas(64) atomic_size_t head;    /* next write, owned by the producer */
    _Alignas(64) atomic_size_t tail;    /* next read, owned by the consumer */
    size_t cap;                         /* records; a power of two */
    size_t rec_size;                    /* bytes per record */
    unsigned char *buf;                 /* cap * rec_size bytes */
} spsc;

static inline void spsc_init(spsc *r, void *buf, size_t cap, size_t rec_size)
{
    atomic_store(&r->head, 0);
    atomic_store(&r->tail, 0);
    r->cap = cap;
    r->rec_size = rec_size;
    r->buf = buf;
}

static inline bool spsc_push(spsc *r, const void *rec)
{
    const size_t h = atomic_load_explicit(&r->head, memory_order_relaxed);
    const size_t t = atomic_load_explicit(&r->tail, memory_order_acquire);
    if (h - t >= r->cap) return false;
    memcpy(r->buf + (h & (r->cap - 1)) * r->rec_size, rec, r->rec_size);
    atomic_store_explicit(&r->head, h + 1, memory_order_release);
    return true;
}

static inline bool spsc_pop(spsc *r, void *rec)
{
    const size_t t = atomic_load_explicit(&r->tail, memory_order_relaxed);
    const size_t h = atomic_load_explicit(&r->head, memory_order_acquire);
    if (t == h) return false;
    memcpy(rec, r->buf + (t & (r->cap - 1)) * r->rec_size, r->rec_size);
    atomic_store_explicit(&r->tail, t + 1, memory_order_release);
    return true;
}

#endif
