/* A small team of threads for the time step: see team.h. */
#include "team.h"

#include <pthread.h>
#include <sched.h>
#include <stdalign.h>
#include <stdatomic.h>
#include <stdlib.h>

#include "error.h"

/* Spins a waiting worker makes before it sleeps: about a millisecond. */
#define RH_TEAM_SPINS 20000
/* Spins in a barrier before each further one yields the processor: a partner that was
 * descheduled (a busy machine) gets it back sooner. */
#define RH_TEAM_YIELD 2000

static inline void relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

/* One turn of a wait loop; *spins counts the turns. */
static inline void wait_turn(int *spins)
{
    if (++*spins < RH_TEAM_YIELD)
        relax();
    else
        sched_yield();
}

typedef struct {
    struct rh_team *t;
    int tid;
} worker_t;

struct rh_team {
    int n;
    pthread_t *th;
    worker_t *w;
    void (*fn)(void *arg, int tid, int nth);
    void *arg;
    /* each on its own cache line: the work's generation, the workers done with it, the
     * barrier, the sleepers */
    alignas(64) atomic_ulong gen;
    alignas(64) atomic_int done;
    alignas(64) atomic_int bcount;
    atomic_ulong bgen;
    alignas(64) atomic_int sleepers;
    atomic_int quit;
    pthread_mutex_t mu;
    pthread_cond_t cv;
};

static void *work(void *p)
{
    const worker_t *w = p;
    struct rh_team *t = w->t;
    unsigned long seen = 0;
    for (;;) {
        unsigned long g;
        int spins = 0;
        while ((g = atomic_load(&t->gen)) == seen) {
            if (++spins < RH_TEAM_SPINS) {
                relax();
                continue;
            }
            /* sleep until the next piece of work; rh_team_run() wakes the sleepers after it
             * has published the work (both sides are sequentially consistent) */
            pthread_mutex_lock(&t->mu);
            atomic_fetch_add(&t->sleepers, 1);
            while (atomic_load(&t->gen) == seen)
                pthread_cond_wait(&t->cv, &t->mu);
            atomic_fetch_sub(&t->sleepers, 1);
            pthread_mutex_unlock(&t->mu);
            spins = 0;
        }
        seen = g;
        if (atomic_load(&t->quit)) return NULL;
        t->fn(t->arg, w->tid, t->n);
        atomic_fetch_add_explicit(&t->done, 1, memory_order_release);
    }
}

static void wake(struct rh_team *t)
{
    if (atomic_load(&t->sleepers) == 0) return;
    pthread_mutex_lock(&t->mu);
    pthread_cond_broadcast(&t->cv);
    pthread_mutex_unlock(&t->mu);
}

int rh_team_new(rh_team **out, int nthreads)
{
    struct rh_team *t = calloc(1, sizeof *t);
    if (!t) return RH_ENOMEM;
    t->n = nthreads;
    t->th = calloc((size_t)nthreads, sizeof *t->th);
    t->w = calloc((size_t)nthreads, sizeof *t->w);
    if (!t->th || !t->w || pthread_mutex_init(&t->mu, NULL) != 0) {
        free(t->th), free(t->w), free(t);
        return RH_ENOMEM;
    }
    pthread_cond_init(&t->cv, NULL);
    for (int k = 1; k < nthreads; k++) {
        t->w[k] = (worker_t){t, k};
        if (pthread_create(&t->th[k], NULL, work, &t->w[k]) != 0) {
            t->n = k; /* the ones that run are stopped again */
            rh_team_free(t);
            return RH_ENOMEM;
        }
    }
    *out = t;
    return 0;
}

void rh_team_free(rh_team *t)
{
    if (!t) return;
    atomic_store(&t->quit, 1);
    atomic_fetch_add(&t->gen, 1);
    pthread_mutex_lock(&t->mu);
    pthread_cond_broadcast(&t->cv);
    pthread_mutex_unlock(&t->mu);
    for (int k = 1; k < t->n; k++)
        pthread_join(t->th[k], NULL);
    pthread_cond_destroy(&t->cv);
    pthread_mutex_destroy(&t->mu);
    free(t->th), free(t->w), free(t);
}

int rh_team_size(const rh_team *t)
{
    return t ? t->n : 1;
}

void rh_team_run(rh_team *t, void (*fn)(void *arg, int tid, int nth), void *arg)
{
    t->fn = fn, t->arg = arg;
    atomic_store_explicit(&t->done, 0, memory_order_relaxed);
    atomic_fetch_add(&t->gen, 1); /* publishes fn, arg and done */
    wake(t);
    fn(arg, 0, t->n);
    int spins = 0;
    while (atomic_load_explicit(&t->done, memory_order_acquire) < t->n - 1)
        wait_turn(&spins);
}

void rh_team_barrier(rh_team *t)
{
    const unsigned long g = atomic_load_explicit(&t->bgen, memory_order_acquire);
    if (atomic_fetch_add_explicit(&t->bcount, 1, memory_order_acq_rel) == t->n - 1) {
        atomic_store_explicit(&t->bcount, 0, memory_order_relaxed);
        atomic_fetch_add_explicit(&t->bgen, 1, memory_order_release);
    } else {
        int spins = 0;
        while (atomic_load_explicit(&t->bgen, memory_order_acquire) == g)
            wait_turn(&spins);
    }
}
