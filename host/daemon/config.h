/* gaintuned's configuration: one INI file (parsed by Debian's libinih), checked as a whole.
 *
 * Every key, its unit and default is listed in docs/DAEMON.md; the sections are
 *   [rig]     link, rig_id or rig_ids (several rigs on the one link, or each on its link of
 *             rig_links), nx, nu, x0, horizon (steps), homing_retries (consecutive homing
 *             failures re-run before the session stops),
 *             key_file, or key_dir (one key file per rig id: DIR/rig<ID>.key)
 *   [task]    Q (nx x nx), R (nu x nu), lqr_cost (J of the nominal LQR on the true plant, for eta),
 *             x_limit (nx), u_limit (nu): the rig's episode limits, for the pre-check
 *   [sysid]   log, state_window; the excitation experiment gaintuned runs on the
 *             rig when record = true and the log does not exist: record, signal, amplitude,
 *             seed, experiments, ticks, hold_ticks, sines, f_min_hz, f_max_hz, x0, x_limit, gain;
 *             dt (the control period for rebuilding velocities)
 *   [tuner]   evaluations, confirm_top, confirm_episodes (the confirmation of the best after
 *             the evaluations: daemon_confirm.c), and every gt_tuner setting by its name (gt_tuner_settings_set: method,
 *             beta, posterior_scale, dda_gamma, seed, penalty, precheck_threshold, ...), but
 *             abort_cost, which gaintuned keeps at penalty; also read under their earlier
 *             names: [tuner] gamma (dda_gamma), [sysid] model_samples, [precheck] enabled,
 *             threshold, samples (precheck, precheck_threshold, precheck_samples)
 *   [safety]  ack_timeout_ms, report_timeout_ms, retries
 *   [journal] path
 *   [output]  best_k, plot, status_channel
 * Matrices are inline row lists: `Q = [10, 0, 0, 0] [0, 10, 0, 0] ...` (optional outer
 * brackets, entries split by commas or blanks); a long matrix may continue on indented lines
 * (inih's multi-line values). `;` starts a comment in inih, so it never separates rows.
 *
 * Errors: config_load() fills `err` with one line naming the file and, where the fault sits on
 * a line, that line: "cfg.ini:12: unknown key [tuner] betta", "cfg.ini:7: Q has 3 rows, nx = 4",
 * "cfg.ini: missing key [rig] nx". On error the output struct is not touched (never half-filled).
 */
#ifndef GT_HOST_CONFIG_H
#define GT_HOST_CONFIG_H

#include <stdint.h>
#include <stddef.h>
#include "gaintune/gt_capacity.h"
#include "gaintune/gt_tuner.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CONFIG_STR_MAX 256
#define CONFIG_ERR_MAX 512
#define CONFIG_CONFIRM_TOP_MAX 8
#define CONFIG_CONFIRM_EPISODES_MAX 16
#define CONFIG_DEFAULT_CONFIRM_TOP 2      /* [tuner] confirm_top */
#define CONFIG_DEFAULT_CONFIRM_EPISODES 3 /* [tuner] confirm_episodes */

typedef struct config {
    char path[CONFIG_STR_MAX];        /* the file it was read from */
    /* [rig] */
    char link[CONFIG_STR_MAX];        /* link URL, e.g. lcm://udpm://239.255.76.67:7667?ttl=0 */
    uint32_t rig_id;                  /* the rig (with rig_ids: its first entry) */
    int n_rigs;                       /* rigs of the session, 1..GT_MAX_PENDING */
    uint32_t rig_ids[GT_MAX_PENDING]; /* [rig] rig_ids = 1, 2, 3 (default: rig_id alone) */
    char rig_links[CONFIG_STR_MAX];   /* [rig] rig_links: one link URL per rig id ("" = all on link) */
    int nx, nu;                       /* plant states and inputs, 1..GT_MAX_NX, 1..GT_MAX_NU */
    double x0[GT_MAX_NX];             /* initial state of every episode (nx) */
    int horizon;                      /* episode length in controller steps, > 0 */
    char key_file[CONFIG_STR_MAX];    /* the rig's key (hex); "" = no authentication */
    uint8_t key[64];                  /* read from key_file at load (mode must be 0600 or less) */
    size_t key_len;                   /* 1..64 with a key file, else 0 */
    char key_dir[CONFIG_STR_MAX];     /* [rig] key_dir: DIR/rig<ID>.key for every rig id ("" = none) */
    uint8_t rig_keys[GT_MAX_PENDING][64]; /* by rig_ids index, read at load; key = rig_keys[0] */
    size_t rig_key_lens[GT_MAX_PENDING];
    /* [task] */
    double Q[GT_MAX_NX * GT_MAX_NX];  /* nx x nx, row-major, symmetric PSD (checked by dlqr) */
    double R[GT_MAX_NU * GT_MAX_NU];  /* nu x nu, row-major, symmetric PD */
    double lqr_cost;                  /* J_LQR for eta = (J - J_LQR)/J_LQR; NAN = unknown */
    double task_x_limit[GT_MAX_NX];   /* the rig's abort limits |x_i| (the pre-check's predicted
                                         episode); +inf = not given */
    double task_u_limit[GT_MAX_NU];   /* the rig's input saturation |u_i|; +inf = not given */
    /* [sysid] */
    char sysid_log[CONFIG_STR_MAX];   /* LCM log of rig-state messages */
    int record;                       /* 1: run the excitation on the rig through the link when
                                         the log does not exist yet, recording it there */
    char excite_signal_name[CONFIG_STR_MAX]; /* white | prbs | multisine */
    int excite_signal;                /* its excite_t.signal (1, 2, 3) */
    double excite_amplitude[GT_MAX_NU]; /* per input: white std, PRBS level, multisine bound */
    uint64_t excite_seed;             /* experiment k (1-based) has signal seed seed + k - 1 */
    int experiments, excite_ticks;    /* experiments, excitation ticks of each */
    int excite_hold;                  /* white/PRBS: ticks each value is held */
    int excite_sines;                 /* multisine: sinusoids per input, 1..16 */
    double excite_f_min_hz, excite_f_max_hz; /* multisine band */
    double excite_x0[GT_MAX_NX];      /* where each experiment starts (homing); default [rig] x0 */
    double excite_limit[GT_MAX_NX];   /* stop when |x_i| > limit_i; +inf = the rig's limits */
    char excite_gain_file[CONFIG_STR_MAX]; /* CSV of the dither gain (nu rows); "" = none */
    int excite_has_gain;              /* 1: u = -K x + e (closed loop), else u = e */
    int excite_gain_line;             /* its line in the file (for the reader's messages) */
    double sysid_dt;                  /* control period [s] for rebuilding velocities; 0 = from
                                         the log's controller clock (rig_state_t t_us) */
    double state_window[GT_MAX_NX];   /* use a transition only if |x_i| <= w_i at both ends;
                                         +inf (default) = every transition */
    /* [tuner] */
    int evaluations;                  /* rollouts of the session, MAP-LQR one included */
    int confirm_top;                  /* candidates besides the nominal gain: the cheapest
                                         distinct completed gains, 0..CONFIG_CONFIRM_TOP_MAX;
                                         0 = no confirmation */
    int confirm_episodes;             /* confirmation episodes of each candidate,
                                         0..CONFIG_CONFIRM_EPISODES_MAX; 0 = no confirmation */
    gt_tuner_settings tuner;          /* gt_tuner_settings_default, then the [tuner] keys */
    /* [safety] */
    int ack_timeout_ms, report_timeout_ms, retries;
    int homing_retries;               /* [rig] homing_retries: consecutive homing failures of
                                         the rig (timeout, failed) re-run before the session
                                         stops */
    /* [journal] */
    char journal[CONFIG_STR_MAX];
    /* [output] */
    char best_k[CONFIG_STR_MAX];      /* CSV of the best K (nu rows); "" = none */
    char plot[CONFIG_STR_MAX];        /* PNG of the convergence; "" = none */
    char status_channel[CONFIG_STR_MAX]; /* LCM channel of the tuner status */
    char status_url[CONFIG_STR_MAX];  /* LCM URL the status is published on; "" = none */
} config;

/* Defaults: the tuner's are gt_tuner_settings_default's, the rest are named constants in
 * config.c; nx = nu = 0 so a config must state them. */
void config_default(config *c);

/* Parse and validate FILE. Returns 0 on success, -1 with `err` (CONFIG_ERR_MAX) filled. */
int config_load(config *c, const char *file, char *err, size_t errcap);

/* Same, from a string; `name` stands for the file name in messages. */
int config_load_string(config *c, const char *text, const char *name, char *err, size_t errcap);

/* The [sysid] experiment keys' defaults (config_excite.c; config_default calls it). */
void config_excite_default(config *c);
/* The [sysid] experiment keys (config_excite.c), checked after nx, nu and the matrices.
 * Returns NULL, or the name of the offending [sysid] key with why filled. */
const char *config_excite_check(config *c, char *why, size_t cap);
/* Reads the [sysid] gain file into K (nu x nx, row-major; zeros without a gain): the shape
 * nu x nx and every |K_ij| <= k_abs_max. 0, or -1 with err naming the config's file:line and
 * the CSV's own FILE:LINE:COL. */
int config_excite_read_gain(const config *c, double *K, char *err, size_t cap);

/* 64-bit FNV-1a over a canonical text of every key that changes what a journaled (theta, J)
 * means: rig_id, nx, nu, x0, horizon, Q, R, sysid log path, state_window, and the tuner's
 * settings — model_samples, method, beta, dda_gamma, seed, penalty, penalty_floor (when > 0),
 * k_abs_max, scale, vd_period, rembo_dim, the pre-check's, then every other named setting that
 * differs from its default. Not covered (they may change between a crash and a resume): link,
 * timeouts, retries, evaluations, output paths, lqr_cost, and posterior_scale, whose c the
 * journal's C record binds instead (a resume must find the journaled c, however it is reached). `canon` (may be NULL) receives the canonical text. */
uint64_t config_fingerprint(const config *c, char *canon, size_t canoncap);

#ifdef __cplusplus
}
#endif
#endif
