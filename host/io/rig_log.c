#include "rig_log.h"

#include <errno.h>
#include <lcm/eventlog.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "fwi_proto.h"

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

int rig_log_read(const char *path, int rig_id, int nx, int nu, rig_log_fn fn, void *user,
                 rig_log_stats *stats, char *err, size_t errcap) {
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
            snprintf(err, errcap, "%s: byte %ld: rig_state_t tick %lld has a non-finite x or u",
                     path, start, (long long)m.tick);
            goto out;
        }
        st.used++;
        if (have_prev && m.tick == prev_tick + 1 && m.active_seq == prev_seq) {
            if (in_episode == 0) { ++episode; st.episodes++; }
            ++in_episode;
            st.transitions++;
            if (fn(user, episode, px, pu, m.x)) {
                snprintf(err, errcap, "%s: byte %ld: stopped by the consumer", path, start);
                goto out;
            }
        } else {
            in_episode = 0;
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
