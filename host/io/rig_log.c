#include "rig_log.h"

#include <errno.h>
#include <lcm/eventlog.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fwi_proto.h"
#include "gaintune/gt_sysid.h"

#define EVENT_HEADER_BYTES 28 /* sync, eventnum, timestamp, channel length, data length */

#define LCM_SYNC 0xEDA1DA01u
#define LCM_MAX_CHANNEL 1000 /* lcm_eventlog refuses longer channel names */

static uint32_t be32(const uint8_t *b) {
    return ((uint32_t)b[0] << 24) | ((uint32_t)b[1] << 16) | ((uint32_t)b[2] << 8) | b[3];
}

static int pread_at(FILE *f, long off, uint8_t *buf, size_t n) {
    if (fseek(f, off, SEEK_SET)) return -1;
    return fread(buf, 1, n, f) == n ? 0 : -1;
}

/* Length of the event at `off`, or -1 with err naming the offset. */
static long frame_event(FILE *f, long off, long size, const char *path, char *err, size_t cap) {
    uint8_t h[EVENT_HEADER_BYTES];
    if (off + 4 <= size && (pread_at(f, off, h, 4) || be32(h) != LCM_SYNC)) {
        if (off == 0)
            snprintf(err, cap, "%s: byte 0: not an LCM log (no event sync word 0xEDA1DA01)", path);
        else
            snprintf(err, cap, "%s: byte %ld: not an LCM event (no sync word 0xEDA1DA01)", path, off);
        return -1;
    }
    if (off + EVENT_HEADER_BYTES > size || pread_at(f, off, h, sizeof h)) {
        snprintf(err, cap, "%s: truncated event at byte %ld (header cut short)", path, off);
        return -1;
    }
    int32_t cl = (int32_t)be32(h + 20), dl = (int32_t)be32(h + 24);
    if (cl <= 0 || cl >= LCM_MAX_CHANNEL || dl < 0) {
        snprintf(err, cap, "%s: byte %ld: event with channel length %d, data length %d", path,
                 off, cl, dl);
        return -1;
    }
    long len = EVENT_HEADER_BYTES + (long)cl + (long)dl;
    if (off + len > size) {
        snprintf(err, cap, "%s: truncated event at byte %ld (%ld of %ld bytes present)", path, off,
                 size - off, len);
        return -1;
    }
    return len;
}

static int is_state_channel(const char *ch, int len) {
    const char *want = fwi_channel(FWI_MSG_RIG_STATE);
    int wl = (int)strlen(want);
    return len >= wl && !strncmp(ch + len - wl, want, (size_t)wl);
}

/* The one pass over the file: every used sample to on_sample (new = 1 when it starts an
 * episode segment) and, for rig_log_read, every transition to fn. */
static int read_core(const char *path, int rig_id, int nx, int nu, rig_log_fn fn,
                     rig_log_sample_fn on_sample, void *user, rig_log_stats *stats, char *err,
                     size_t errcap) {
    rig_log_stats st;
    memset(&st, 0, sizeof st);
    struct stat sb;
    if (stat(path, &sb)) {
        snprintf(err, errcap, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    if (!log) {
        snprintf(err, errcap, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    int rc = -1;
    long episode = -1;
    int have_prev = 0;
    int64_t prev_tick = 0, prev_seq = 0;
    double px[FWI_MAX_NX], pu[FWI_MAX_NU];
    long in_episode = 0;
    for (;;) {
        long before = ftell(log->f);
        if (before >= (long)sb.st_size) break;
        /* Frame the event ourselves first, so every fault gets its offset (lcm_eventlog would
         * skip garbage silently or refuse a good event that is followed by garbage). */
        long len = frame_event(log->f, before, (long)sb.st_size, path, err, errcap);
        if (len < 0) goto out;
        long next = before + len;
        if (next < (long)sb.st_size) {
            uint8_t sync[4];
            if (next + 4 > (long)sb.st_size || pread_at(log->f, next, sync, 4) ||
                be32(sync) != LCM_SYNC) {
                if (next + 4 > (long)sb.st_size)
                    snprintf(err, errcap, "%s: truncated event at byte %ld (log cut short)", path, next);
                else
                    snprintf(err, errcap, "%s: byte %ld: not an LCM event (no sync word 0xEDA1DA01)",
                             path, next);
                goto out;
            }
        }
        if (fseek(log->f, before, SEEK_SET)) {
            snprintf(err, errcap, "%s: seek: %s", path, strerror(errno));
            goto out;
        }
        lcm_eventlog_event_t *ev = lcm_eventlog_read_next_event(log);
        if (!ev) {
            snprintf(err, errcap, "%s: byte %ld: unreadable event", path, before);
            goto out;
        }
        long start = before;
        if (fseek(log->f, next, SEEK_SET)) {
            lcm_eventlog_free_event(ev);
            snprintf(err, errcap, "%s: seek: %s", path, strerror(errno));
            goto out;
        }
        st.events++;
        if (!is_state_channel(ev->channel, ev->channellen)) {
            st.other_channel++;
            lcm_eventlog_free_event(ev);
            continue;
        }
        gtmsg_rig_state_t m;
        if (fwi_msg_decode(FWI_MSG_RIG_STATE, ev->data, (size_t)ev->datalen, &m) != FWI_OK) {
            st.bad_fingerprint++;
            lcm_eventlog_free_event(ev);
            continue;
        }
        lcm_eventlog_free_event(ev);
        if (rig_id < 0) rig_id = m.rig_id;
        if (m.rig_id != rig_id) { st.other_rig++; continue; }
        if (m.n_x != nx || m.n_u != nu) {
            snprintf(err, errcap, "%s: byte %ld: rig_state_t has n_x = %d, n_u = %d; the config "
                     "says nx = %d, nu = %d", path, start, m.n_x, m.n_u, nx, nu);
            goto out;
        }
        int finite = 1;
        for (int i = 0; i < nx; ++i) finite &= isfinite(m.x[i]);
        for (int i = 0; i < nu; ++i) finite &= isfinite(m.u[i]);
        if (!finite) {
            int bad = 0;
            while (bad < nx && isfinite(m.x[bad])) ++bad;
            if (bad < nx)
                snprintf(err, errcap, "%s: byte %ld: rig_state_t tick %lld has a non-finite x_%d "
                         "(%g)", path, start, (long long)m.tick, bad + 1, m.x[bad]);
            else {
                bad = 0;
                while (bad < nu && isfinite(m.u[bad])) ++bad;
                snprintf(err, errcap, "%s: byte %ld: rig_state_t tick %lld has a non-finite u_%d "
                         "(%g)", path, start, (long long)m.tick, bad + 1, m.u[bad]);
            }
            goto out;
        }
        st.used++;
        const int cont = have_prev && m.tick == prev_tick + 1 && m.active_seq == prev_seq;
        if (cont) {
            if (in_episode == 0) { ++episode; st.episodes++; }
            ++in_episode;
            st.transitions++;
            if (fn && fn(user, episode, px, pu, m.x)) {
                snprintf(err, errcap, "%s: byte %ld: stopped by the consumer", path, start);
                goto out;
            }
        } else {
            in_episode = 0;
        }
        if (on_sample && on_sample(user, !cont, m.tick, m.t_us, m.x, m.u)) {
            snprintf(err, errcap, "%s: byte %ld: tick %lld: stopped by the consumer", path, start,
                     (long long)m.tick);
            goto out;
        }
        memcpy(px, m.x, sizeof(double) * (size_t)nx);
        memcpy(pu, m.u, sizeof(double) * (size_t)nu);
        prev_tick = m.tick;
        prev_seq = m.active_seq;
        have_prev = 1;
    }
    if (st.used == 0) {
        snprintf(err, errcap, "%s: no gtmsg.rig_state_t events (%ld events: %ld on other channels, "
                 "%ld fingerprint mismatches, %ld of other rigs)", path, st.events,
                 st.other_channel, st.bad_fingerprint, st.other_rig);
        goto out;
    }
    rc = 0;
out:
    lcm_eventlog_destroy(log);
    if (stats) *stats = st;
    return rc;
}

int rig_log_read(const char *path, int rig_id, int nx, int nu, rig_log_fn fn, void *user,
                 rig_log_stats *stats, char *err, size_t errcap) {
    return read_core(path, rig_id, nx, nu, fn, NULL, user, stats, err, errcap);
}

/* ---- the system-ID feeder ---------------------------------------------------------------- */

void rig_log_sysid_opts_default(rig_log_sysid_opts *o, int nx) {
    memset(o, 0, sizeof *o);
    o->rig_id = -1;
    o->reconstruct = RIG_LOG_AUTO;
    o->dt = 0;
    o->kappa_from_data = 1;
    gt_sysid_recon_default(&o->recon, nx, 1.0);
    for (int i = 0; i < GT_MAX_NX; ++i) o->window[i] = INFINITY;
}

typedef struct clock_pass {
    int64_t prev_us, step_us;
    int64_t bad_tick, bad_step;
    int have;
    gt_sysid_kappa_est *kappa;
    const int *velocity_of;
    int nx;
    double prev_x[GT_MAX_NX];
    double step[GT_MAX_NX];  /* smallest non-zero |Δx_j| */
    long off_grid[GT_MAX_NX], moves[GT_MAX_NX];
    double dx[GT_MAX_NX][64]; /* the first non-zero |Δx_j| (the grid check) */
} clock_pass;

static int on_clock(void *user, int new_segment, int64_t tick, int64_t t_us, const double *x,
                    const double *u) {
    clock_pass *c = user;
    if (!new_segment && c->have) {
        const int64_t step = t_us - c->prev_us;
        if (c->step_us == 0) c->step_us = step;
        else if (c->bad_tick < 0 && llabs(step - c->step_us) * 100 > llabs(c->step_us))
            c->bad_tick = tick, c->bad_step = step;
    }
    for (int j = 0; j < c->nx && !new_segment && c->have; ++j) {
        const double d = fabs(x[j] - c->prev_x[j]);
        if (!(d > 0)) continue;
        if (c->moves[j] < 64) c->dx[j][c->moves[j]] = d;
        c->moves[j]++;
        if (d < c->step[j]) c->step[j] = d;
    }
    memcpy(c->prev_x, x, sizeof(double) * (size_t)c->nx);
    c->prev_us = t_us;
    c->have = 1;
    if (c->kappa) gt_sysid_kappa_add(c->kappa, new_segment, x, u);
    return 0;
}

/* An encoder log: some position of the layout moves only by whole multiples of one step. */
static int quantised(const clock_pass *c) {
    for (int i = 0; i < c->nx; ++i) {
        const int j = c->velocity_of[i];
        if (j < 0 || c->moves[j] < 8 || !isfinite(c->step[j])) continue;
        const long n = c->moves[j] < 64 ? c->moves[j] : 64;
        int on_grid = 1;
        for (long k = 0; k < n && on_grid; ++k) {
            const double r = c->dx[j][k] / c->step[j];
            on_grid = fabs(r - nearbyint(r)) < 1e-6 * r;
        }
        if (on_grid) return 1;
    }
    return 0;
}

typedef struct feed_pass {
    gt_sysid *id;
    long in_segment;
    char *err;
    size_t errcap;
} feed_pass;

static int on_feed(void *user, int new_segment, int64_t tick, int64_t t_us, const double *x,
                   const double *u) {
    (void)t_us;
    feed_pass *f = user;
    if (new_segment) {
        if (f->in_segment > 1) gt_sysid_end_episode(f->id);
        else f->id->ring_n = 0;
        f->in_segment = 0;
    }
    f->in_segment++;
    if (gt_sysid_add_sample(f->id, x, u) != GT_OK) {
        snprintf(f->err, f->errcap, "tick %lld: %s", (long long)tick, f->id->message);
        return 1;
    }
    return 0;
}

int rig_log_identify(const char *path, const rig_log_sysid_opts *o, gt_sysid *id,
                     rig_log_stats *stats, double *dt_used, double *kappa_used, char *err,
                     size_t errcap) {
    const int nx = id->nx, nu = id->nu;
    if (gt_sysid_set_window(id, o->window) != GT_OK) {
        snprintf(err, errcap, "%s: %s", path, id->message);
        return -1;
    }
    double dt = o->dt;
    double kappa = o->recon.kappa;
    int rebuild = o->reconstruct == RIG_LOG_REBUILD;
    if (o->reconstruct != RIG_LOG_FACE_VALUE) {
        gt_sysid_kappa_est ke;
        clock_pass c;
        memset(&c, 0, sizeof c);
        c.bad_tick = -1;
        c.velocity_of = o->recon.velocity_of;
        c.nx = nx;
        for (int j = 0; j < GT_MAX_NX; ++j) c.step[j] = INFINITY;
        if (gt_sysid_kappa_init(&ke, nx, nu, o->recon.velocity_of) != GT_OK) {
            snprintf(err, errcap, "%s: bad velocity layout", path);
            return -1;
        }
        c.kappa = &ke;
        if (read_core(path, o->rig_id, nx, nu, NULL, on_clock, &c, stats, err, errcap)) return -1;
        if (o->reconstruct == RIG_LOG_AUTO) rebuild = quantised(&c);
        if (rebuild && !(dt > 0)) {
            if (c.step_us <= 0) {
                snprintf(err, errcap, "%s: the control period is unknown: no two consecutive "
                         "ticks with an advancing t_us (set dt)", path);
                return -1;
            }
            if (c.bad_tick >= 0) {
                snprintf(err, errcap, "%s: tick %lld: t_us advanced by %lld us, earlier ticks by "
                         "%lld us: the velocities cannot be rebuilt on an uneven clock (set dt)",
                         path, (long long)c.bad_tick, (long long)c.bad_step, (long long)c.step_us);
                return -1;
            }
            dt = (double)c.step_us * 1e-6;
        }
        if (rebuild && o->kappa_from_data && gt_sysid_kappa_result(&ke, &kappa) != GT_OK) {
            snprintf(err, errcap, "%s: %s", path, ke.message);
            return -1;
        }
    }
    if (rebuild) {
        gt_sysid_recon r = o->recon;
        r.dt = dt;
        r.kappa = kappa;
        if (gt_sysid_set_recon(id, &r) != GT_OK) {
            snprintf(err, errcap, "%s: %s", path, id->message);
            return -1;
        }
    }
    if (dt_used) *dt_used = rebuild ? dt : 0;
    if (kappa_used) *kappa_used = kappa;
    char ferr[GT_SYSID_MESSAGE_CAP + 32] = "";
    feed_pass f = {id, 0, ferr, sizeof ferr};
    if (read_core(path, o->rig_id, nx, nu, NULL, on_feed, &f, stats, err, errcap)) {
        if (ferr[0]) {
            size_t n = strlen(err);
            snprintf(err + n, errcap > n ? errcap - n : 0, ": %s", ferr);
        }
        return -1;
    }
    if (f.in_segment > 1) gt_sysid_end_episode(id);
    return 0;
}
