/* gaintuned's excitation experiment: [sysid] record = true and no log yet → the rig runs
 * [sysid] experiments excite_t episodes through the link, and every rig_state_t of them (raw
 * counts, estimated state, applied input) goes into the system-ID log in lcm-logger's format,
 * with the excite_t, ack and report messages on their own channels (daemon_internal.h).
 * The same rules as a gains episode: one sequence space, re-sends of the same sequence (a
 * duplicate never runs an experiment twice), heartbeats throughout, SAFE on a stop. */
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <math.h>
#include <string.h>
#include <unistd.h>

#include "daemon_internal.h"
#include "gaintune/gt_hash.h"

#define END_TICK_WAIT_MS 500 /* after the report: wait this long for the ending tick's state */

/* ---- the log ---------------------------------------------------------------------------------- */

static void log_event(sess *s, int type, const uint8_t *payload, size_t len) {
    if (!s->rec.log) return;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts); /* lcm-logger stamps receive time, µs since the epoch */
    char *ch = (char *)fwi_channel(type);
    lcm_eventlog_event_t ev = {0, (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000,
                               (int32_t)strlen(ch), (int32_t)len, ch, (void *)payload};
    if (lcm_eventlog_write_event(s->rec.log, &ev)) s->rec.write_failed = 1;
}

static void log_msg(sess *s, int type, const void *m) {
    static uint8_t buf[FWI_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, m, buf, sizeof buf);
    if (n > 0) log_event(s, type, buf, (size_t)n);
}

/* The peer's hooks while recording: every excite_t as it went out (tag included), and the
 * experiment's rig_state_t ticks (1 when the ending tick has arrived). */
static void log_sent(void *user, int type, const uint8_t *payload, size_t len) {
    if (type == FWI_MSG_EXCITE) log_event(user, FWI_MSG_EXCITE, payload, len);
}

static int on_state(void *user, const link_msg *m, int want) {
    sess *s = user;
    sess_rec *r = &s->rec;
    if (m->type != FWI_MSG_RIG_STATE || !r->log || !r->seq) return 0;
    gtmsg_rig_state_t st;
    if (fwi_msg_decode(FWI_MSG_RIG_STATE, m->payload, m->len, &st) != FWI_OK ||
        st.rig_id != (int32_t)s->c->rig_id || st.active_seq != r->seq ||
        st.experiment_id != r->id || st.mode == FWI_MODE_HOMING)
        return 0;
    /* an experiment's states begin with its first exciting tick: the ending tick of one whose
     * homing failed (it never ran) is not data */
    if (!r->samples && st.mode != FWI_MODE_EXCITING) return 0;
    if (r->samples && st.tick <= r->last_tick) return 0; /* a duplicate (or late) frame */
    log_event(s, FWI_MSG_RIG_STATE, m->payload, m->len);
    if (!r->samples) r->first_tick = st.tick;
    r->samples++;
    r->total++;
    r->last_tick = st.tick;
    if (r->end_tick >= 0 && st.tick >= r->end_tick) r->seen_end = 1;
    return want == PEER_WANT_STATE && r->seen_end;
}

/* FNV-1a 64 and size of a file; -1 with s->err. */
static int file_checksum(sess *s, const char *path, uint64_t *h, long *bytes) {
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return fail(s, "%s: %s", path, strerror(errno));
    static uint8_t buf[65536];
    *h = GT_FNV1A64_BASIS;
    *bytes = 0;
    for (;;) {
        ssize_t n = read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) { close(fd); return fail(s, "%s: read: %s", path, strerror(errno)); }
        if (n == 0) break;
        *h = gt_fnv1a64(*h, buf, (size_t)n);
        *bytes += n;
    }
    close(fd);
    return 0;
}

/* ---- one experiment ------------------------------------------------------------------------- */

static void fill_excite(const sess *s, int k, gtmsg_excite_t *e) {
    const config *c = s->c;
    memset(e, 0, sizeof *e);
    e->rig_id = (int32_t)c->rig_id;
    e->experiment_id = k;
    e->n_x = c->nx;
    e->n_u = c->nu;
    e->signal = c->excite_signal;
    for (int i = 0; i < c->nu; ++i) e->amplitude[i] = c->excite_amplitude[i];
    e->seed = (int64_t)(c->excite_seed + (uint64_t)k - 1);
    e->hold_ticks = c->excite_hold;
    e->n_sines = c->excite_sines;
    e->f_min_hz = c->excite_f_min_hz;
    e->f_max_hz = c->excite_f_max_hz;
    e->duration = c->excite_ticks;
    for (int i = 0; i < c->nx; ++i) {
        e->x0[i] = c->excite_x0[i];
        e->x_limit[i] = c->excite_limit[i];
    }
    e->has_gain = c->excite_has_gain;
    if (e->has_gain)
        for (int i = 0; i < c->nu; ++i)
            for (int j = 0; j < c->nx; ++j) e->K[i][j] = s->rec.K[i * c->nx + j];
}

/* What a refusal asks the user to change. */
static const char *refusal_hint(int reason) {
    switch (reason) {
    case FWI_REASON_AMPLITUDE: return "[sysid] amplitude is above the rig's input range";
    case FWI_REASON_SIGNAL: return "check [sysid] signal, hold_ticks, sines and the band "
                                   "f_min_hz..f_max_hz (below half the rig's tick rate)";
    case FWI_REASON_LIMITS: case FWI_REASON_X0_LIMIT:
        return "[sysid] x0 or x_limit is outside the rig's state limits";
    case FWI_REASON_HORIZON: return "[sysid] ticks is above the rig's maximum episode length";
    case FWI_REASON_GAIN_BOUND: return "the [sysid] gain is above the rig's gain bound";
    case FWI_REASON_DIMENSION: return "[rig] nx, nu differ from the rig's";
    case FWI_REASON_AUTH_MISSING: case FWI_REASON_AUTH_BAD: return "the rig wants authentication";
    default: return "see firmware_iface/PROTOCOL.md 6.3";
    }
}

/* Sends e (seq set) until the rig acknowledges it: the same sequence every time. PEER_GOT,
 * PEER_STOP or PEER_LINK (s->err). */
static int send_until_acked(sess *s, int k, const gtmsg_excite_t *e) {
    char what[96], label[48];
    snprintf(what, sizeof what, "experiment %d (excite seq %" PRId64 ")", k, e->seq);
    snprintf(label, sizeof label, "excite seq %" PRId64, e->seq);
    int r = peer_request(&s->rig, FWI_MSG_EXCITE, e) ? PEER_LINK : peer_await_ack(&s->rig, what, label);
    if (r == PEER_LINK) fail(s, "%s", s->rig.err);
    return r;
}

/* A new sequence, sent until acknowledged; transient refusals ask again with a new one. */
static int start_experiment(sess *s, int k, gtmsg_excite_t *e) {
    sess_rec *rc = &s->rec;
    rig_peer *p = &s->rig;
    for (int new_seqs = 0;; ++new_seqs) {
        int64_t seq = peer_next_seq(p, (int64_t)s->j.last_seq > rc->seq_last ? (int64_t)s->j.last_seq
                                                                            : rc->seq_last);
        if (seq > UINT32_MAX) { fail(s, "sequence numbers exhausted"); return PEER_LINK; }
        peer_begin_seq(p, seq);
        e->seq = seq;
        rc->seq = seq;
        rc->id = k;
        rc->end_tick = -1;
        rc->seen_end = 0;
        rc->samples = 0;
        int r = send_until_acked(s, k, e);
        if (r != PEER_GOT) return r;
        if (!rc->seq_first) rc->seq_first = seq;
        rc->seq_last = seq;
        if (p->have_ack) log_msg(s, FWI_MSG_ACK, &p->ack);
        if (p->have_report || p->ack.accepted) return PEER_GOT;
        int why = p->ack.reason;
        if (peer_refusal_is_transient(why) && new_seqs < s->c->retries) {
            fprintf(s->diag, "rig refused excite seq %" PRId64 " (%s): waiting for IDLE, then a "
                    "new sequence\n", seq, fwi_reason_str(why));
            if ((r = peer_wait_idle(p)) != PEER_GOT) {
                if (r == PEER_LINK) fail(s, "%s", p->err);
                return r;
            }
            continue;
        }
        fail(s, "rig %u refused experiment %d (excite seq %" PRId64 "): %s — %s", s->c->rig_id,
             k, seq, fwi_reason_str(why), refusal_hint(why));
        return PEER_LINK;
    }
}

/* Waits for the report (re-sending the same sequence on silence: the rig answers a duplicate
 * with its stored report, never a second run), then for the ending tick's state. */
static int finish_experiment(sess *s, int k, const gtmsg_excite_t *e) {
    sess_rec *rc = &s->rec;
    rig_peer *p = &s->rig;
    char what[96], label[48];
    snprintf(what, sizeof what, "report for experiment %d (excite seq %" PRId64 ")", k, e->seq);
    snprintf(label, sizeof label, "excite seq %" PRId64, e->seq);
    int r = peer_await_report(p, what, label);
    if (r != PEER_GOT) {
        if (r == PEER_LINK) fail(s, "%s", p->err);
        return r;
    }
    log_msg(s, FWI_MSG_REPORT, &p->report);
    rc->end_tick = p->report.tick_end;
    if (rc->samples && rc->last_tick >= rc->end_tick) rc->seen_end = 1;
    if (!rc->seen_end && peer_wait(p, PEER_WANT_STATE, END_TICK_WAIT_MS) == PEER_STOP) return PEER_STOP;
    return PEER_GOT;
}

/* After experiment k's report: 0 when it ran (its data is kept), 1 when its homing failed (the
 * rig's fault: nothing of it is recorded — the log keeps no homing tick — and it runs again with
 * a new sequence once the rig is back, up to [rig] homing_retries consecutive times), -1 with
 * s->err when the session stops (a device fault, or too many homing failures), -2 on a stop
 * request. */
static int experiment_homing(sess *s, int k) {
    rig_peer *p = &s->rig;
    char what[48];
    snprintf(what, sizeof what, "experiment %d", k);
    if (peer_report_is_device_fault(&p->report)) {
        peer_device_fault_error(s->err, sizeof s->err, p->id, &p->report, what, s->c->journal);
        return -1;
    }
    if (!peer_report_is_homing_fault(&p->report)) {
        s->homing_failures = 0;
        return 0;
    }
    if (++s->homing_failures > s->c->homing_retries) {
        peer_homing_stop_error(s->err, sizeof s->err, p->id, &p->report, s->homing_failures, what,
                               s->c->journal);
        return -1;
    }
    fprintf(s->out, "rig %u: homing failed for excite seq %" PRId64 " (%s): %s never ran and "
            "is not recorded; run again with a new sequence once the rig is back (%d of %d)\n",
            p->id, p->seq, fwi_reason_str(p->report.abort_reason), what, s->homing_failures,
            s->c->homing_retries);
    fflush(s->out);
    int r = peer_wait_idle(p);
    if (r == PEER_LINK) fail(s, "%s", p->err);
    return r == PEER_GOT ? 1 : r == PEER_STOP ? -2 : -1;
}

/* ---- the recording -------------------------------------------------------------------------- */

static void print_experiment(sess *s, int k, const gtmsg_excite_t *e) {
    if (s->o->quiet) return;
    const gtmsg_report_t *rep = &s->rig.report;
    char why[48];
    peer_clean_reason(why, sizeof why, rep->abort_reason ? fwi_reason_str(rep->abort_reason)
                                                    : "completed");
    fprintf(s->out, "excite %d/%d seq=%" PRId64 " %s ticks=%d recorded=%ld end=%s%s\n", k,
            s->c->experiments, e->seq, s->c->excite_signal_name, rep->steps, s->rec.samples, why,
            rep->abort_reason ? " (stopped by the rig; the data up to the stop is kept)" : "");
    fflush(s->out);
}

/* Closes the .part log, makes it durable and renames it to the log. */
static int commit_log(sess *s, const char *part) {
    lcm_eventlog_destroy(s->rec.log);
    s->rec.log = NULL;
    int fd = open(part, O_RDONLY | O_CLOEXEC);
    if (fd < 0 || fsync(fd)) {
        if (fd >= 0) close(fd);
        return fail(s, "%s: %s", part, strerror(errno));
    }
    close(fd);
    if (rename(part, s->c->sysid_log))
        return fail(s, "%s: rename to %s: %s", part, s->c->sysid_log, strerror(errno));
    char dir[CONFIG_STR_MAX];
    snprintf(dir, sizeof dir, "%s", s->c->sysid_log);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0; else snprintf(dir, sizeof dir, ".");
    int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) { (void)fsync(dfd); close(dfd); }
    return 0;
}

static int abandon(sess *s, const char *part, int r) {
    lcm_eventlog_destroy(s->rec.log);
    s->rec.log = NULL;
    s->rig.on_sent = NULL;
    s->rig.on_other = NULL;
    fprintf(s->diag, "excitation %s after %d of %d experiments; %s keeps what was recorded, "
            "the next run records all of them again\n", r == PEER_STOP ? "stopped" : "failed",
            s->rec.experiments, s->c->experiments, part);
    peer_go_safe(&s->rig);
    return r == PEER_STOP ? DAEMON_STOPPED : DAEMON_FAILED;
}

static int record_log(sess *s) {
    const config *c = s->c;
    char part[CONFIG_STR_MAX + 8];
    snprintf(part, sizeof part, "%s.part", c->sysid_log);
    s->rec.log = lcm_eventlog_create(part, "w");
    if (!s->rec.log) {
        fail(s, "[sysid] log: cannot write %s: %s", part, strerror(errno));
        peer_go_safe(&s->rig);
        return DAEMON_FAILED;
    }
    if (!s->o->quiet)
        fprintf(s->out, "sysid: recording %d %s experiments of %d ticks through %s into %s%s\n",
                c->experiments, c->excite_signal_name, c->excite_ticks, c->link, c->sysid_log,
                c->excite_has_gain ? " (closed loop around [sysid] gain)" : " (open loop)");
    s->rig.user = s;
    s->rig.on_sent = log_sent;
    s->rig.on_other = on_state;
    static gtmsg_excite_t e;
    for (int k = 1; k <= c->experiments; ++k) {
        if (stop_requested(s)) return abandon(s, part, PEER_STOP);
        fill_excite(s, k, &e);
        int r = start_experiment(s, k, &e);
        if (r == PEER_GOT) r = finish_experiment(s, k, &e);
        if (r != PEER_GOT) return abandon(s, part, r);
        if (s->rig.have_report && (r = experiment_homing(s, k)) != 0) {
            if (r > 0) { --k; continue; } /* run again: its homing failed, nothing was recorded */
            return abandon(s, part, r == -2 ? PEER_STOP : PEER_LINK);
        }
        if (s->rec.write_failed) {
            fail(s, "[sysid] log: writing %s failed", part);
            return abandon(s, part, PEER_LINK);
        }
        s->rec.experiments = k;
        print_experiment(s, k, &e);
    }
    s->rec.seq = 0;
    s->rig.on_sent = NULL;
    s->rig.on_other = NULL;
    if (commit_log(s, part)) { peer_go_safe(&s->rig); return DAEMON_FAILED; }
    s->rec.recorded = 1;
    if (!s->o->quiet)
        fprintf(s->out, "sysid: %ld rig_state_t of %d experiments recorded into %s\n",
                s->rec.total, s->rec.experiments, c->sysid_log);
    return SESS_GO_ON;
}

/* ---- the session's side --------------------------------------------------------------------- */

/* A journal that names the log it was tuned on: the log must still be that one. */
static int check_journaled_log(sess *s, int have_log) {
    const config *c = s->c;
    const journal_sysid *y = &s->j.sysid;
    if (!have_log)
        return fail(s, "%s: missing, but the journal %s (%d evaluations) was tuned on the model "
                    "of that log (fnv %016" PRIx64 ", %ld bytes%s): restore it, or move the "
                    "journal away to start a new session", c->sysid_log, c->journal,
                    s->j.n_evals, y->checksum, y->bytes,
                    y->recorded ? ", recorded through the link by gaintuned" : "");
    uint64_t h;
    long bytes;
    if (file_checksum(s, c->sysid_log, &h, &bytes)) return -1;
    if (h != y->checksum || bytes != y->bytes)
        return fail(s, "%s: not the log the journal %s was tuned on (fnv %016" PRIx64 ", %ld "
                    "bytes journaled; the file has %016" PRIx64 ", %ld bytes): a re-recorded "
                    "log makes another model; move the journal away to start a new session",
                    c->sysid_log, c->journal, y->checksum, y->bytes, h, bytes);
    return 0;
}

int excite_before_sysid(sess *s) {
    const config *c = s->c;
    int have_log = access(c->sysid_log, F_OK) == 0;
    if (access(c->journal, F_OK) == 0) {
        char e[JOURNAL_ERR_MAX];
        /* unreadable journals are judged (and refused) by journal_open later */
        if (journal_read(&s->j, c->journal, e, sizeof e) == 0 && s->j.sysid.present) {
            if (check_journaled_log(s, have_log)) return DAEMON_FAILED;
            if (!s->o->quiet && c->record)
                fprintf(s->out, "sysid: %s is the journaled log; not recording again\n",
                        c->sysid_log);
            return SESS_GO_ON;
        }
    }
    if (have_log) {
        if (!s->o->quiet && c->record)
            fprintf(s->out, "sysid: %s exists: identifying from it (delete it to record a new "
                    "experiment)\n", c->sysid_log);
        return SESS_GO_ON;
    }
    if (!c->record) return SESS_GO_ON; /* identify() names the missing log */
    char e[CONFIG_ERR_MAX];
    if (config_excite_read_gain(c, s->rec.K, e, sizeof e)) { /* before anything is sent */
        fail(s, "%s", e);
        return DAEMON_FAILED;
    }
    int r = session_connect(s);
    if (r != SESS_GO_ON) return r;
    /* a rig that has not heard a heartbeat yet is SAFE: let it see them before asking */
    if (s->rig.mode != FWI_MODE_IDLE && (r = peer_wait_idle(&s->rig)) != PEER_GOT) {
        if (r == PEER_LINK) fail(s, "%s", s->rig.err);
        peer_go_safe(&s->rig);
        return r == PEER_STOP ? DAEMON_STOPPED : DAEMON_FAILED;
    }
    return record_log(s);
}

int excite_journal(sess *s) {
    if (s->j.sysid.present) return 0;
    journal_sysid y;
    memset(&y, 0, sizeof y);
    y.recorded = s->rec.recorded;
    y.experiments = s->rec.experiments;
    y.seq_first = (uint32_t)s->rec.seq_first;
    y.seq_last = (uint32_t)s->rec.seq_last;
    y.samples = s->rec.total;
    if (file_checksum(s, s->c->sysid_log, &y.checksum, &y.bytes)) return -1;
    char e[JOURNAL_ERR_MAX];
    if (journal_append_sysid(&s->j, &y, e, sizeof e)) return fail(s, "%s", e);
    return 0;
}
