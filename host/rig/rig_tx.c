/* rig_tx: see rig_tx.h. */
#include "rig/rig_tx.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct tx_msg {
    uint8_t type;
    uint16_t len;
    uint8_t payload[RIG_TX_MSG_MAX];
} tx_msg;

struct rig_tx {
    link_t *link;
    int async;
    pthread_mutex_t link_mu;   /* the link: sender vs the loop's receive */
    pthread_mutex_t mu;        /* the ring */
    pthread_cond_t cv;
    tx_msg ring[RIG_TX_RING];
    unsigned head, count;
    int stop;
    int started;
    pthread_t th;
    uint64_t dropped, errors;
};

static void *sender(void *arg)
{
    rig_tx *t = arg;
    static tx_msg m; /* one sender thread per process */
    pthread_mutex_lock(&t->mu);
    for (;;) {
        while (!t->count && !t->stop) pthread_cond_wait(&t->cv, &t->mu);
        if (!t->count && t->stop) break;
        m = t->ring[t->head];
        t->head = (t->head + 1) % RIG_TX_RING;
        t->count--;
        pthread_cond_broadcast(&t->cv);
        pthread_mutex_unlock(&t->mu);
        pthread_mutex_lock(&t->link_mu);
        const gt_status st = link_send(t->link, m.type, m.payload, m.len);
        pthread_mutex_unlock(&t->link_mu);
        pthread_mutex_lock(&t->mu);
        if (st != GT_OK) t->errors++;
    }
    pthread_mutex_unlock(&t->mu);
    return NULL;
}

rig_tx *rig_tx_create(link_t *l, int async)
{
    rig_tx *t = calloc(1, sizeof *t);
    if (!t) return NULL;
    t->link = l;
    t->async = async;
    pthread_mutex_init(&t->link_mu, NULL);
    pthread_mutex_init(&t->mu, NULL);
    pthread_cond_init(&t->cv, NULL);
    if (async) {
        if (pthread_create(&t->th, NULL, sender, t) != 0) {
            free(t);
            return NULL;
        }
        t->started = 1;
    }
    return t;
}

int rig_tx_put(rig_tx *t, uint8_t type, const uint8_t *payload, size_t len)
{
    if (!t->async) {
        if (link_send(t->link, type, payload, len) == GT_OK) return 0;
        t->errors++;
        return -1;
    }
    if (len > RIG_TX_MSG_MAX) {
        t->dropped++;
        return -1;
    }
    pthread_mutex_lock(&t->mu);
    int rc = 0;
    if (t->count == RIG_TX_RING) {
        t->dropped++;
        rc = -1;
    } else {
        tx_msg *m = &t->ring[(t->head + t->count) % RIG_TX_RING];
        m->type = type;
        m->len = (uint16_t)len;
        memcpy(m->payload, payload, len);
        t->count++;
        pthread_cond_signal(&t->cv);
    }
    pthread_mutex_unlock(&t->mu);
    return rc;
}

int rig_tx_try_lock(rig_tx *t) { return pthread_mutex_trylock(&t->link_mu) == 0; }
void rig_tx_unlock(rig_tx *t) { pthread_mutex_unlock(&t->link_mu); }

void rig_tx_destroy(rig_tx *t, int timeout_ms)
{
    if (!t) return;
    if (t->started) {
        struct timespec dl;
        clock_gettime(CLOCK_REALTIME, &dl);
        dl.tv_sec += timeout_ms / 1000;
        dl.tv_nsec += (long)(timeout_ms % 1000) * 1000000L;
        if (dl.tv_nsec >= 1000000000L) {
            dl.tv_sec++;
            dl.tv_nsec -= 1000000000L;
        }
        pthread_mutex_lock(&t->mu);
        while (t->count && pthread_cond_timedwait(&t->cv, &t->mu, &dl) == 0) {
        }
        t->dropped += t->count;
        t->count = 0;
        t->stop = 1;
        pthread_cond_broadcast(&t->cv);
        pthread_mutex_unlock(&t->mu);
        pthread_join(t->th, NULL);
    }
    pthread_cond_destroy(&t->cv);
    pthread_mutex_destroy(&t->mu);
    pthread_mutex_destroy(&t->link_mu);
    free(t);
}

uint64_t rig_tx_dropped(const rig_tx *t) { return t->dropped; }
uint64_t rig_tx_send_errors(const rig_tx *t) { return t->errors; }
