/* gaintuned's journal: the append-only, crash-safe record of one tuning session — header (H),
 * the system-ID log it identified from (S), the posterior scale c of its search domain (C),
 * intent before a gains message is sent (I), evaluation (E: the outcome, written before the
 * tuner is told), the cost the tuner was told for it (T), domain event (D), a confirmation
 * episode of a candidate best gain after the evaluations (V: never told to the tuner), end (X,
 * with the session's hard-episode count), and with
 * several rigs an evaluation re-queued off a rig (Q) and a rig taken out or back (R); one
 * checksummed text line each (CRC-32/ISO-HDLC), vectors as %.17g. The format and the recovery
 * rules are in docs/DAEMON.md ("Journal format").
 * Durability: each append is one write() + fsync(); it returns once the record is on disk.
 * Open drops a torn last record (a killed writer); a bad line followed by good ones, or a
 * header of another config, is refused and the file left untouched.
 * Memory: a journal holds every evaluation (GT_MAX_OBS), ≈ 400 KB: give it static storage.
 * Errors: -1 with err naming the file and byte offset.
 */
#ifndef GT_HOST_JOURNAL_H
#define GT_HOST_JOURNAL_H

#include <stdint.h>
#include <stddef.h>
#include "gaintune/gt_capacity.h"

#ifdef __cplusplus
extern "C" {
#endif

#define JOURNAL_ERR_MAX 512
#define JOURNAL_REASON_MAX 64
#define JOURNAL_KMAX (GT_MAX_NX * GT_MAX_NU)
#define JOURNAL_THETA_MAX (GT_MAX_NX * GT_MAX_NX + GT_MAX_NX * GT_MAX_NU) /* AB-learning */
#define JOURNAL_MAX_DOMAIN_EVENTS 512
#define JOURNAL_MAX_RIG_EVENTS 512    /* Q/R records kept in memory; more are written and counted */
#define JOURNAL_MAX_CONFIRM 256       /* V records of a journal */

typedef enum journal_status {
    JOURNAL_OK = 0,         /* the rig ran the episode to the end; J is its cost */
    JOURNAL_ABORTED,        /* the rig aborted (state limit, watchdog): penalty observed */
    JOURNAL_REJECTED_RIG,   /* the rig's controller refused the gains (ack rejected) */
    JOURNAL_REJECTED_PRECHECK, /* "rejected: predicted unstable": never sent */
    JOURNAL_REJECTED_INVALID,  /* host validation failed (non-finite, bounds): never sent */
    JOURNAL_STATUS_COUNT
} journal_status;

const char *journal_status_name(journal_status s);

typedef struct journal_eval {
    uint32_t eval;                    /* 1-based evaluation number; 1 = the MAP LQR */
    uint32_t seq;                     /* sequence number of the gains message (0 if never sent) */
    journal_status status;
    int dim;                          /* length of z */
    double z[GT_MAX_DIM];             /* the optimiser's coordinates */
    int ntheta;
    double theta[JOURNAL_THETA_MAX];  /* the policy parameters (K entries, (A,B), or log Q/R) */
    int nx, nu;
    double K[JOURNAL_KMAX];           /* nu x nx, row-major: u = -K x */
    double J;                         /* cost the rig measured; NAN when not run */
    int steps;                        /* ticks the rig ran; -1 when it reported none (never
                                         sent, refused, or a journal from before steps=) */
    double x_final[GT_MAX_NX];        /* the rig's last state (nx entries; steps >= 0) */
    double cost;                      /* what the optimiser was told (J, or the penalty): its
                                         T record (or an E record's cost=); NAN until told */
    double p_unstable;                /* pre-check fraction; NAN when the check was off */
    char reason[JOURNAL_REASON_MAX];  /* abort/reject reason, no blanks; "none" when OK */
    uint32_t rig;                     /* rig id that ran it; 0 = not recorded (one rig) */
    int asked_after;                  /* E records before it was asked (its first I or E) */
} journal_eval;

/* An evaluation asked and sent (I record) whose E record is not written yet. */
typedef struct journal_open_eval {
    uint32_t eval, seq, rig;          /* the latest intent of the evaluation */
    int queued;                       /* 1: re-queued (Q) since that intent: on no rig */
    double z[GT_MAX_DIM];
} journal_open_eval;

/* Several rigs: a Q or R record. */
typedef enum journal_rig_kind {
    JOURNAL_REQUEUE = 0,              /* Q: an evaluation in flight taken off rig `rig` */
    JOURNAL_RIG_OUT,                  /* R state=out: the rig is taken out (no heartbeats) */
    JOURNAL_RIG_IN                    /* R state=in: the rig is heard again and rejoins */
} journal_rig_kind;

typedef struct journal_rig_event {
    journal_rig_kind kind;
    uint32_t rig;                     /* Q: from_rig */
    uint32_t eval, seq;               /* Q: the evaluation and its intent's sequence; else 0 */
    int after_evals;                  /* E records before it */
    char reason[JOURNAL_REASON_MAX];  /* no blanks: silent, no-ack, no-report, refused-busy ... */
} journal_rig_event;

typedef struct journal_domain {
    uint32_t eval;                    /* evaluations done when it happened (0 = initial) */
    char kind[16];                    /* init, dda, vd, grow, shrink */
    int dim;
    double lo[GT_MAX_DIM], hi[GT_MAX_DIM]; /* the box in z after the event */
} journal_domain;

/* The system-ID log of the session (one S record, after the header). */
typedef struct journal_sysid {
    int present;                      /* an S record was read or written */
    int recorded;                     /* 1: gaintuned ran the excitation and wrote the log */
    int experiments;                  /* experiments recorded (0 when given) */
    uint32_t seq_first, seq_last;     /* their sequence numbers (0 when given) */
    long samples;                     /* rig_state_t recorded (0 when given) */
    long bytes;                       /* the log's size */
    uint64_t checksum;                /* FNV-1a 64 of the log's bytes */
} journal_sysid;

/* The nominal gain's episode (one N record, before the evaluations it is the reference of): the
 * rig's balance gain ([sysid] gain) run once on the rig when [task] lqr_cost is not given, so eta
 * is measured against it. Never told to the tuner. */
typedef struct journal_nominal {
    int present;                      /* an N record was read or written */
    uint32_t seq;                     /* its gains sequence (counts in last_seq) */
    journal_status status;            /* ok, aborted or rejected-rig */
    char reason[JOURNAL_REASON_MAX];
    double J;                         /* the rig's cost (NAN when refused) */
    int steps;                        /* ticks run (-1 when refused) */
    double x_final[GT_MAX_NX];
    double K[JOURNAL_KMAX];           /* the gain, nu x nx row-major */
} journal_nominal;

/* The posterior scale c the tuner's K domain used (one C record, after the S record): a resume
 * recomputes c from the same log and must find the journaled value. */
typedef enum journal_scale_source {
    JOURNAL_SCALE_NOT_CALIBRATABLE = 0, /* no calibration data in the log: c = 1 */
    JOURNAL_SCALE_CALIBRATED,         /* c from gt_calib on the system-ID log */
    JOURNAL_SCALE_FIXED,              /* c set by the config ([tuner] posterior_scale) */
    JOURNAL_SCALE_SOURCE_COUNT
} journal_scale_source;

/* "not-calibratable", "calibrated", "fixed"; "unknown" out of range. */
const char *journal_scale_source_name(journal_scale_source s);

typedef struct journal_scale {
    int present;                      /* a C record was read or written */
    journal_scale_source source;
    double c;                         /* > 0 */
    double coverage;                  /* calibrated: held-out coverage at c; else NAN */
} journal_scale;

/* A confirmation episode (V record): the gain of a candidate best re-run as a fresh episode after
 * the evaluations, to measure its mean cost. Never told to the tuner. */
typedef struct journal_confirm {
    uint32_t eval;                    /* the candidate: its evaluation (an E record of status ok),
                                         or 0 = the N record's gain (its status ok) */
    uint32_t seq;                     /* its gains sequence (counts in last_seq; unique among V) */
    journal_status status;            /* ok, aborted or rejected-rig */
    char reason[JOURNAL_REASON_MAX];
    double J;                         /* the rig's cost (NAN when refused) */
    int steps;                        /* ticks run (-1 when refused) */
    uint32_t rig;                     /* rig id that ran it; 0 = not recorded (one rig) */
} journal_confirm;

typedef struct journal_header {
    uint64_t fingerprint;             /* config_fingerprint() */
    int nx, nu, dim;
    char method[32];
} journal_header;

typedef struct journal {
    int fd;                           /* -1 when read-only (journal_read) */
    char path[256];
    journal_header h;
    int n_evals;
    journal_eval evals[GT_MAX_OBS];
    int n_domain;
    journal_domain domain[JOURNAL_MAX_DOMAIN_EVENTS];
    uint32_t last_seq;                /* highest sequence number of any I or E record */
    int pending;                      /* 1: an intent has no E record (pending_*: the latest) */
    uint32_t pending_seq;
    double pending_z[GT_MAX_DIM];
    /* Several rigs: E records come in completion order. Evaluation numbers are asked in order
     * (the first I or E of eval k comes after those of 1..k-1), each has at most one E. */
    int n_asked;                      /* highest evaluation number of any I or E record */
    int asked_after[GT_MAX_OBS + 1];  /* by eval: E records before its first I or E */
    unsigned char told[GT_MAX_OBS + 1]; /* by eval: 1 once its E record exists */
    int n_open;                       /* evaluations with an intent and no E record */
    journal_open_eval open[GT_MAX_PENDING];
    int n_rig_events;                 /* Q and R records kept (the first JOURNAL_MAX_RIG_EVENTS) */
    long rig_events_total;            /* Q and R records in the file */
    journal_rig_event rig_events[JOURNAL_MAX_RIG_EVENTS];
    int n_out;                        /* rigs whose last R record says out */
    uint32_t out[GT_MAX_PENDING];
    int n_confirm;                    /* V records, in file order */
    journal_confirm confirm[JOURNAL_MAX_CONFIRM];
    int ended;                        /* an X record was read or written */
    char end_reason[JOURNAL_REASON_MAX];
    int end_hard;                     /* the X record's hard= (-1: none, or no X record) */
    long dropped_bytes;               /* bytes of a torn last record dropped at open */
    journal_sysid sysid;              /* the S record, if any */
    journal_scale scale;              /* the C record, if any */
    journal_nominal nominal;          /* the N record, if any */
} journal;

/* Open PATH for appending: create it with header `h` if it does not exist (or is empty), or read
 * it back (torn last record dropped) and check its header against `h` (fingerprint, nx, nu,
 * dim, method). Returns 0, or -1 with `err` filled ("PATH: byte 1234: checksum mismatch",
 * "PATH: written by a different config (fingerprint ... != ...); refusing to resume; move it
 * away or point [journal] path elsewhere"). */
int journal_open(journal *j, const char *path, const journal_header *h, char *err, size_t errcap);

/* Read PATH without writing (plot, inspection): same checks, the header is taken from the file;
 * a torn last record is skipped but the file is not truncated. */
int journal_read(journal *j, const char *path, char *err, size_t errcap);

/* One checked record of journal_read_each: its kind (the letter after the magic: H, S, C, N, I,
 * E, T, D, V, Q, R, X), where it starts in the file, its length with the newline, and its fields as
 * written (" key=value" pairs, blank-separated, checksum removed; valid during the call). */
typedef struct journal_record {
    char kind;
    long offset;
    long length;
    const char *fields;
} journal_record;
typedef void (*journal_record_fn)(void *user, const journal *j, const journal_record *rec);

/* journal_read, calling fn after each record is checked (checksum, fields, order) and applied
 * to j, in file order; a torn last record is not passed. */
int journal_read_each(journal *j, const char *path, journal_record_fn fn, void *user, char *err,
                      size_t errcap);

/* Appends (one fsync'd write each). Return 0, or -1 with `err` filled; the in-memory state is
 * updated only when the record is on disk. */
int journal_append_intent(journal *j, uint32_t seq, const double *z, int dim, char *err,
                          size_t errcap);
/* The intent of evaluation `eval` (asked before, or the next one: n_asked + 1; not yet told)
 * on rig `rig` (written as rig=, unless 0). journal_append_intent is this with eval =
 * n_evals + 1, rig 0. At most GT_MAX_PENDING evaluations open at once. */
int journal_append_intent_rig(journal *j, uint32_t eval, uint32_t rig, uint32_t seq,
                              const double *z, int dim, char *err, size_t errcap);
/* The outcome of an evaluation, before the tuner is told (e->cost is not written): e->eval must
 * be asked (an open intent) or the next one, and not recorded; e->rig (0 = none) is written as
 * rig=, e->steps >= 0 as steps= and xf= (the final state); e->asked_after is set by the
 * journal. In memory its cost is NAN until journal_append_told. */
int journal_append_eval(journal *j, const journal_eval *e, char *err, size_t errcap);
/* T: the cost the tuner was told for evaluation `eval` (its E record exists, without a cost).
 * cost must be finite. */
int journal_append_told(journal *j, uint32_t eval, double cost, char *err, size_t errcap);
/* Index in j->evals of evaluation `eval`, or -1. */
int journal_find_eval(const journal *j, uint32_t eval);
/* Q: evaluation `eval`, open with its latest intent on rig `from_rig` and not re-queued since,
 * is taken off that rig (written before it is asked of another; its next I names that rig). */
int journal_append_requeue(journal *j, uint32_t eval, uint32_t from_rig, const char *reason,
                           char *err, size_t errcap);
/* R: rig `rig` taken out (out = 1) or heard again (out = 0); at most GT_MAX_PENDING rigs out;
 * an R in for a rig not out is refused. */
int journal_append_rig(journal *j, uint32_t rig, int out, const char *reason, char *err,
                       size_t errcap);
/* 1 when the journal's last R record of `rig` says out. */
int journal_rig_is_out(const journal *j, uint32_t rig);
int journal_append_domain(journal *j, const journal_domain *d, char *err, size_t errcap);
/* X: the end of the session; hard >= 0 is written as hard= (the hard episodes the session
 * counted from its records), -1 writes none. */
int journal_append_end(journal *j, const char *reason, int hard, char *err, size_t errcap);
/* V: a confirmation episode of candidate v->eval (0: the N record's gain, which must be present
 * and ok; else an E record of status ok); status ok, aborted or rejected-rig; a sequence > 0 no
 * other V record has; at most JOURNAL_MAX_CONFIRM. Its seq counts in last_seq. A V record after
 * an X record (a finished session resumed into its confirmation) clears ended: the next X
 * record ends the session. */
int journal_append_confirm(journal *j, const journal_confirm *v, char *err, size_t errcap);
/* At most one S record per journal (a second is refused); its seq_last counts in last_seq. */
int journal_append_sysid(journal *j, const journal_sysid *r, char *err, size_t errcap);

/* At most one N record per journal (a second is refused); its seq counts in last_seq. */
int journal_append_nominal(journal *j, const journal_nominal *n, char *err, size_t errcap);

/* At most one C record per journal (a second is refused); c must be finite and > 0. */
int journal_append_scale(journal *j, const journal_scale *sc, char *err, size_t errcap);

void journal_close(journal *j);

/* CRC-32/ISO-HDLC (reflected 0xEDB88320, init and xorout 0xFFFFFFFF). */
uint32_t journal_crc32(const void *data, size_t n);

/* The best evaluation: the completed one (status ok) with the least J (ties: earliest); -1 if
 * no episode completed. A penalty told for a rejection or an abort is never "best". */
int journal_best(const journal *j);

#ifdef __cplusplus
}
#endif
#endif
