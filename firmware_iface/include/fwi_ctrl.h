/* fwi_ctrl — the controller-side episode state machine. It runs next to the plant (on the rig's
 * microcontroller or board, and unchanged inside the simulated rig).
 *
 * The caller owns the fwi_ctrl object (no allocation anywhere), injects the output function and
 * the clock (now_us on every call), and calls:
 *   fwi_ctrl_on_message()  for every message that arrives from the host, as (type, payload, len)
 *                          like io.send: a link packet's type and LCM payload (fwi_frame_decode
 *                          and fwi_isotp_rx_frame return them), or an LCM channel's payload with
 *                          its type from fwi_type_of_channel();
 *   fwi_ctrl_step()        once per control tick with the measured state; it returns the input
 *                          to apply and emits the rig_state / rig_status / report messages.
 * Both run in one thread/context (not reentrant, not from an ISR against each other). They call
 * io.send() synchronously; send() must not call back into the controller.
 *
 * Modes and transitions (PROTOCOL.md §6):
 *
 *   SAFE ──heartbeat──▶ IDLE ──gains accepted (ack)──▶ HOMING ──at x0──▶ RUNNING ──horizon──▶ IDLE
 *                          └──excite accepted (ack)─▶ HOMING ──at x0──▶ EXCITING ─duration─▶ IDLE
 *     ▲                   │                               │                 │      (report, u = 0)
 *     └──watchdog─────────┴───────────────────────────────┴─────────────────┘
 *           (heartbeat older than heartbeat_timeout_us; an episode in progress is aborted with
 *            a report, reason WATCHDOG)
 *   HOMING ──homing timeout / homing failed / non-finite x──▶ IDLE (report, u = 0)
 *   RUNNING ──state limit / non-finite x / cost budget passed──▶ IDLE (report, u = 0)
 *   HOMING / RUNNING / EXCITING ──device fault bit in raw.status──▶ IDLE (report AMP_FAULT,
 *            STALL_ERROR or STALL_DETECTED, u = 0; FWI_STATUS_*)
 *
 * - At init the mode is SAFE (no heartbeat seen yet), or IDLE when the watchdog is disabled
 *   (heartbeat_timeout_us == 0).
 * - IDLE outputs u = 0, or the hold of fwi_home.h (cfg.home.hold) after an episode whose
 *   physical homing completed. SAFE outputs u = -K_safe x (saturated) when has_safe (with a
 *   swing-up homing only while the pendulum is upright, fwi_home.h), else u = 0.
 * - HOMING with the teleport hook (a simulator that can set its state, for bit-exact
 *   rollouts): the hook is called on the first homing tick; it must put the plant at x0 before
 *   returning, and that same tick is then running tick 0 with x = x0 (the measurement passed
 *   to that step is superseded; rig_state shows x0); homing_ticks is 0. A hook returning
 *   non-zero aborts with HOMING_FAILED.
 * - HOMING without the hook (a real plant): physical homing, fwi_home.h, configured by
 *   cfg.home — none (wait at x0 with u = 0), position (u = sat(-K_safe (x - r)), zero output if
 *   !has_safe) or swing-up (energy swing-up, catch, balance, drive to x0). Done when r = x0 and
 *   |x_i - x0_i| <= homing_tol_i for all i during homing_settle_ticks consecutive ticks (the
 *   tick completing the count is running tick 0); not done within homing_timeout_us of the ack
 *   → abort HOMING_TIMEOUT; a state outside the limits while homing → abort HOMING_FAILED (the
 *   candidate gain never ran: both reasons are the rig's, not the gain's); a non-finite
 *   measurement → BAD_MEASUREMENT. homing_ticks counts the ticks before running tick 0.
 * - RUNNING, tick t = 0 .. horizon-1: u_t = sat(-K x_t) with u_min <= u <= u_max per input;
 *   cost J += x_tᵀ Q x_t + u_tᵀ R u_t (per tick, NO dt factor; u_t is the saturated input
 *   actually applied). Before computing u_t the measured x_t is checked: a non-finite entry
 *   aborts (BAD_MEASUREMENT), x_t outside [x_min, x_max] aborts (STATE_LIMIT); an aborted tick
 *   adds no cost and outputs 0. On the tick after the last running tick (t = horizon) the
 *   report is sent (steps = horizon, x_final = that tick's measurement), u = 0, mode IDLE.
 *   So an episode of horizon H occupies H + 1 step calls after homing, and J sums H terms.
 * - Cost budget: with gains.cost_budget b > 0 and finite, a running tick t >= 1 of an episode
 *   whose J after ticks 0..t-1 exceeds b (fwi_cost_budget_passed) ends it before anything else
 *   but the horizon is looked at: report COST_BUDGET (steps = t, J = the cost so far, x_final
 *   = that tick's measurement), u = 0, mode IDLE, the hold as after any abort. b <= 0 or +inf:
 *   no budget; NaN is refused (NOT_FINITE). Experiments carry no budget.
 * - Every tick (decimated by state_decimation) a rig_state_t with the tick counter, the
 *   measured x, the applied u and the mode that produced u is sent; a rig_status_t every
 *   status_period_us (and at the first step).
 *
 * Gains handling, in this order (an ack is sent for every gains message addressed to this rig
 * that decodes, except WRONG_RIG):
 *   1. decode (fingerprint, length) → else return FWI_E_DECODE, no ack;
 *   2. rig_id != config rig_id → return FWI_E_NOT_MINE, no ack;
 *   3. auth_required: auth flag false → reject AUTH_MISSING; tag not verifying under the active
 *      session (fwi_auth.h) → reject AUTH_BAD (neither touches the sequence state, so a forger
 *      cannot burn sequence numbers; both acks go out unsigned);
 *   4. seq == the last answered seq → duplicate: the stored ack is re-sent, and if that
 *      episode has already reported, the stored report is re-sent too; never a second episode;
 *   5. seq < last answered seq, or seq <= seq_floor → reject STALE_SEQ (replay);
 *   6. from here the seq is "answered" (a later duplicate gets this same answer): BUSY when
 *      HOMING/RUNNING, NO_HEARTBEAT when SAFE, DIMENSION (n_x/n_u != config, or an unused
 *      entry of K/x0 non-zero), NOT_FINITE (K, x0; NaN cost_budget), GAIN_BOUND (|K_ij| > k_abs_max), X0_LIMIT,
 *      HORIZON (< 1 or > horizon_max) → reject with that reason; otherwise accept: ack
 *      accepted, mode HOMING.
 * Host heartbeats (rig_id == config rig_id or -1) refresh the watchdog; with auth_required only
 * those that verify in a session (fwi_auth.h: a hello opens a session and is answered by an
 * immediate rig_status, it does not feed the watchdog). Any other type, or another rig's
 * heartbeat, returns FWI_E_NOT_MINE. Every message not taken is counted under its cause
 * (fwi_ctrl_stats, rig_status_t); the link reports its decoder errors with fwi_ctrl_link_error.
 * A report is repeated every report_repeat_us (report.repeat = 1, 2, ...) until a taken
 * heartbeat carries report_ack_seq >= its seq, or a request with a newer seq arrives.
 *
 * Excitation experiments (excite_t, PROTOCOL.md §6.6) are episodes too: the same steps 1–6
 * (one sequence space with gains, the same ack and stored report, so a duplicate never runs
 * twice), with the content checks of fwi_excite_check in step 6; accepted → HOMING to x0 as for
 * gains → mode EXCITING for `duration` ticks: u_t = sat(−K x_t + e_t) (has_gain) or sat(e_t),
 * e_t from fwi_excite_gen (tick t of the experiment), cost summed as for gains. It stops,
 * reports and outputs u = 0 (mode IDLE) when the duration is done (reason NONE), when x leaves
 * the rig's limits or |x_i| > x_limit_i (STATE_LIMIT), on a non-finite x (BAD_MEASUREMENT);
 * the watchdog ends it with WATCHDOG and SAFE. Every tick of an experiment (homing, exciting
 * and the tick that ends it) sends a rig_state_t whatever state_decimation says, with
 * active_seq = its seq and experiment_id = its experiment_id (the ending tick carries the last
 * measured state with u = 0, so the last transition is in the stream).
 * fwi_ctrl_step_raw also puts the raw sensor readings into rig_state_t (n_enc, enc, tach,
 * sensor_status).
 *
 * Footprint (x86-64, measured): sizeof(fwi_ctrl) ≈ 5.5 kB with the default capacities (config
 * 2.3 kB incl. Q, R, K_safe and the homing settings; episode gains, stored ack and report, the
 * excitation generator 1.4 kB, the session state 0.2 kB, the homing state 0.3 kB, one
 * 212-byte tx buffer). Stack
 * (-fstack-usage, Cortex-M4 -Os): fwi_ctrl_on_message 904 B plus the tag chain (fwi_auth_tag
 * 304 B + compress 328 B) ≈ 1.6 kB peak with authentication; fwi_ctrl_step_raw 320 B (+ the
 * chain when it signs a report or status).
 * Time per step: O(n_u n_x + n_x²) double operations.
 */
#ifndef FWI_CTRL_H
#define FWI_CTRL_H

#include <stddef.h>
#include <stdint.h>

#include "fwi_excite.h"
#include "fwi_auth.h"
#include "fwi_home.h"
#include "fwi_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Defaults of fwi_ctrl_config_default(). */
#define FWI_CTRL_DEFAULT_DT 0.002                 /* s (500 Hz) */
#define FWI_CTRL_DEFAULT_U_LIMIT 10.0             /* |u_i| <= 10 (V on the Qube) */
#define FWI_CTRL_DEFAULT_K_ABS_MAX 1000.0
#define FWI_CTRL_DEFAULT_HORIZON_MAX 100000
#define FWI_CTRL_DEFAULT_HEARTBEAT_TIMEOUT_US 500000u
#define FWI_CTRL_DEFAULT_HOMING_TOL 0.05
#define FWI_CTRL_DEFAULT_HOMING_SETTLE_TICKS 10u
#define FWI_CTRL_DEFAULT_HOMING_TIMEOUT_US 10000000u
#define FWI_CTRL_DEFAULT_STATUS_PERIOD_US 100000u  /* 10 Hz */
#define FWI_CTRL_DEFAULT_REPORT_REPEAT_US 100000u  /* repeat an unacknowledged report at 10 Hz */

typedef struct fwi_ctrl_config {
    int32_t rig_id;           /* this rig's id (gains and heartbeats are filtered on it) */
    double dt;                /* s, the control period (informational: reported, not integrated) */
    int n_x, n_u;             /* plant dimensions, 1..FWI_MAX_NX / 1..FWI_MAX_NU */
    double Q[FWI_MAX_NX * FWI_MAX_NX]; /* n_x × n_x row-major, (i,j) at i*n_x + j; symmetric */
    double R[FWI_MAX_NU * FWI_MAX_NU]; /* n_u × n_u row-major, (i,j) at i*n_u + j; symmetric */
    double u_min[FWI_MAX_NU], u_max[FWI_MAX_NU]; /* actuator saturation, u_min < u_max */
    double x_min[FWI_MAX_NX], x_max[FWI_MAX_NX]; /* state limits (±INFINITY = none) */
    double k_abs_max;         /* every |K_ij| must be <= this (> 0) */
    int32_t horizon_max;      /* largest horizon accepted (ticks) */
    uint32_t heartbeat_timeout_us; /* watchdog; 0 = disabled */
    int has_safe;             /* 1: K_safe is the safe controller; 0: safe output is zero */
    double K_safe[FWI_MAX_NU * FWI_MAX_NX]; /* n_u × n_x row-major: entry (i,j) at i*n_x + j */
    double homing_tol[FWI_MAX_NX];   /* |x_i - x0_i| <= tol_i counts as "at x0" */
    uint32_t homing_settle_ticks;    /* consecutive ticks at x0 before RUNNING (>= 1) */
    uint32_t homing_timeout_us;      /* > 0, from the ack */
    fwi_home_config home;            /* physical homing and hold (fwi_home.h); unused with the
                                        teleport hook */
    int auth_required;        /* 1: signed sessions (fwi_auth.h): gains, excite and heartbeats
                                 must verify under key, rig -> host messages are signed */
    uint8_t key[FWI_HMAC_KEY_MAX];
    size_t key_len;           /* 1..64 when auth_required */
    uint32_t state_decimation;/* send rig_state every N ticks (1 = every tick, 0 = never) */
    uint32_t status_period_us;/* send rig_status this often (0 = never) */
    int64_t seq_floor;        /* gains seq must exceed this (persist it across reboots to keep
                                 replays out after a power cycle; 0 otherwise) */
    uint8_t nonce_seed[FWI_NONCE_LEN]; /* with auth: differs at every boot (hardware RNG, or
                                 a boot counter + device id); the rig's nonces derive from it */
    uint32_t report_repeat_us;/* repeat the last report this often until a heartbeat's
                                 report_ack_seq (or a newer request) acknowledges it; 0 = never */
} fwi_ctrl_config;

/* Fills every field: rig 1, dt 2 ms, n_x 4, n_u 1, Q = I, R = I, |u| <= 10, no state limits,
 * k_abs_max 1000, horizon_max 100000, watchdog 500 ms, no safe controller, homing tol 0.05,
 * 10 settle ticks, 10 s homing timeout, position homing without hold (fwi_home_config_default),
 * no auth, every tick's state, status at 10 Hz. */
void fwi_ctrl_config_default(fwi_ctrl_config *c);
/* FWI_OK, or FWI_E_ARG with *what (if non-NULL) set to the offending field's name (the homing
 * fields as fwi_home_config_validate names them, "home.kind", ...). */
FWI_NODISCARD int fwi_ctrl_config_validate(const fwi_ctrl_config *c, const char **what);

/* Injected I/O. send: emit one message (type, LCM payload; the link adds its framing);
 * return 0 on success, non-zero on failure (counted, the controller goes on). teleport:
 * optional, NULL on a real rig (physical homing then): a simulator puts the plant exactly at x0
 * (n_x entries) instead of homing it; return 0 on success. */
typedef int (*fwi_send_fn)(void *user, uint8_t type, const uint8_t *payload, size_t len);
typedef int (*fwi_teleport_fn)(void *user, const double *x0, int n_x);
typedef struct fwi_ctrl_io {
    fwi_send_fn send;         /* required */
    fwi_teleport_fn teleport; /* optional */
    void *user;
} fwi_ctrl_io;

/* Device fault bits of fwi_ctrl_raw.status (the Qube's SPI status byte, the HIL digital inputs
 * 0..2). Any of them set on a tick: an episode or experiment in progress (homing included) is
 * aborted with its reason (AMP_FAULT before STALL_ERROR before STALL_DETECTED when several are
 * set), the output is 0 and the hold is released; in IDLE and SAFE the output is 0. The other
 * bits are streamed only. */
#define FWI_STATUS_AMP_FAULT 0x01
#define FWI_STATUS_STALL_DETECTED 0x02
#define FWI_STATUS_STALL_ERROR 0x04
#define FWI_STATUS_FAULT_MASK (FWI_STATUS_AMP_FAULT | FWI_STATUS_STALL_DETECTED | FWI_STATUS_STALL_ERROR)

/* Raw sensor readings of one tick, streamed in rig_state_t (fwi_ctrl_step_raw). */
typedef struct fwi_ctrl_raw {
    int32_t n_enc;              /* 0..FWI_MAX_ENC */
    int32_t enc[FWI_MAX_ENC];   /* encoder counts */
    uint32_t tach;              /* tachometer word (Qube: direction bit | period), 0 if none */
    int32_t status;             /* device status bits (FWI_STATUS_*) */
} fwi_ctrl_raw;

/* The rig's loop timing, carried in rig_status_t (fwi_ctrl_set_loop_stats). */
typedef struct fwi_ctrl_loop_stats {
    uint32_t overruns;          /* ticks whose work ended after the next tick was due */
    uint32_t latency_max_us;    /* worst wake-up latency */
} fwi_ctrl_loop_stats;

/* Defaults of fwi_excite_fill(). */
#define FWI_EXCITE_DEFAULT_SINES 8
#define FWI_EXCITE_DEFAULT_F_MIN_HZ 0.2
#define FWI_EXCITE_DEFAULT_F_MAX_HZ 10.0

/* Counters (since init). */
typedef struct fwi_ctrl_stats {
    uint32_t n_accepted, n_rejected, n_duplicates, n_completed, n_aborted;
    uint32_t n_bad_messages;  /* every message not taken: the sum of the causes below */
    uint32_t n_heartbeats, n_send_errors;
    /* by cause (rig_status_t has the same counters) */
    uint32_t n_crc, n_framing, n_oversize; /* reported by the link (fwi_ctrl_link_error) */
    uint32_t n_fingerprint;   /* not decodable as its type (fingerprint, length, boolean, type) */
    uint32_t n_foreign;       /* another rig's message, or a type a rig never takes */
    uint32_t n_auth;          /* request or heartbeat without a verifying tag */
    uint32_t n_stale;         /* request or heartbeat with a used sequence number */
    uint32_t n_report_repeats;/* reports sent again because no heartbeat acknowledged them */
} fwi_ctrl_stats;

/* The controller. Caller-owned; every field is private (read it through the accessors). */
typedef struct fwi_ctrl {
    fwi_ctrl_config cfg;
    fwi_ctrl_io io;
    int mode;
    int64_t tick;              /* step calls since init */
    /* episode: a gains episode, or an excitation mapped onto g (K, x0, seq, episode_id =
       experiment_id, horizon = duration) */
    gtmsg_gains_t g;           /* the active (or last accepted) request */
    int excite;                /* 1: the episode is an excitation */
    int has_gain;
    double x_limit[FWI_MAX_NX];/* excitation state limits */
    fwi_excite_gen gen;
    int64_t end_tick;          /* tick at which the last episode ended (-1 = none) */
    const fwi_ctrl_raw *raw;   /* this step's raw readings (NULL outside fwi_ctrl_step_raw) */
    double cost;
    int32_t steps;
    int64_t tick_start;
    int32_t homing_ticks;
    uint64_t homing_start_us;
    int home_begun;            /* the physical homing of this request has started */
    fwi_home home;
    /* sequence state */
    int64_t last_seq;          /* last answered gains seq (0 = none) */
    gtmsg_ack_t last_ack;      /* its answer */
    int have_report;
    gtmsg_report_t last_report;/* the last report sent */
    int32_t last_reason;
    /* watchdog */
    int hb_seen;
    uint64_t last_hb_us;
    /* status */
    int64_t status_seq;
    uint64_t next_status_us;
    int status_started;
    fwi_ctrl_stats stats;
    uint8_t tx[FWI_RIG_TX_PAYLOAD_MAX];
    fwi_auth_rig auth;         /* session state (off without auth_required) */
    int report_acked;          /* the host has the last report */
    int report_timer;          /* next_report_us is set */
    uint64_t next_report_us;
    fwi_ctrl_loop_stats loop;  /* the rig loop's timing (fwi_ctrl_set_loop_stats) */
} fwi_ctrl;

/* The content checks a rig applies to a gains message (steps DIMENSION … HORIZON above, in
 * that order), for a host to pre-validate against the rig's configuration before sending.
 * Returns FWI_REASON_NONE or the reason the rig would give. cfg must be valid. */
int fwi_gains_check(const fwi_ctrl_config *cfg, const gtmsg_gains_t *g);

/* Whether a running cost J has passed a gains message's cost budget: budget > 0, finite, and
 * J > budget (so budget <= 0, +inf and NaN never stop an episode). The simulator's offline
 * rollouts use the same test. */
int fwi_cost_budget_passed(double budget, double J);

/* The content checks a rig applies to an excite message (step 6 of the order above, after BUSY
 * and NO_HEARTBEAT), in this order: DIMENSION (n_x/n_u != the rig's; an unused entry of K,
 * x0, x_limit or amplitude non-zero; K non-zero without has_gain), NOT_FINITE (K if has_gain,
 * x0, amplitude; NaN in x_limit), GAIN_BOUND, LIMITS (x_limit_i not > 0), X0_LIMIT (x0 outside
 * the rig's limits or |x0_i| > x_limit_i), HORIZON (duration < 1 or > horizon_max), SIGNAL
 * (unknown signal; white/PRBS hold_ticks < 1; multisine n_sines outside 1..16 or not
 * 0 < f_min <= f_max < 1/(2 dt)), AMPLITUDE (< 0 or > max(|u_min_i|, |u_max_i|)).
 * Returns FWI_REASON_NONE or the reason. cfg must be valid. */
int fwi_excite_check(const fwi_ctrl_config *cfg, const gtmsg_excite_t *e);
/* Host helper: fills e for a rig with configuration cfg — rig_id, n_x, n_u, white noise held
 * 1 tick, seed 1, multisine band FWI_EXCITE_DEFAULT_* (f_max <= 1/(4 dt)), duration 1,
 * x_limit = +inf on the used states (the rig's limits only), no gain, amplitudes 0, seq 0,
 * no auth. The caller sets seq, experiment_id, amplitude, duration, ... then checks with
 * fwi_excite_check and signs with fwi_auth_sign_excite if the rig wants authentication. */
void fwi_excite_fill(gtmsg_excite_t *e, const fwi_ctrl_config *cfg);

/* The link's decoder rejected input (a fwi_frame_decode / fwi_isotp_rx_frame / rx_poll error):
 * counts it under its cause (FWI_E_CRC; FWI_E_FRAMING, FWI_E_TRUNCATED, FWI_E_SEQUENCE,
 * FWI_E_TIMEOUT, FWI_E_STATE as framing; FWI_E_OVERSIZE). FWI_E_ARG for another status. */
int fwi_ctrl_link_error(fwi_ctrl *ctrl, int status);

/* Validates cfg (see fwi_ctrl_config_validate) and io (send non-NULL), copies both, sets the
 * initial mode (SAFE, or IDLE with the watchdog off). FWI_E_ARG on invalid input, ctrl then
 * untouched. */
FWI_NODISCARD int fwi_ctrl_init(fwi_ctrl *ctrl, const fwi_ctrl_config *cfg, const fwi_ctrl_io *io,
                                uint64_t now_us);

/* Handles one message from the host: its type byte and LCM payload[0..len) (payload may be NULL
 * only with len 0, which never decodes). Returns 0 when a heartbeat was taken or gains were accepted (or a duplicate re-answered as
 * accepted), a positive fwi_reason when gains were rejected (the ack says the same), or a
 * negative fwi_status (FWI_E_TYPE, FWI_E_DECODE, FWI_E_NOT_MINE, and for heartbeats
 * FWI_E_AUTH, FWI_E_SESSION, FWI_E_STALE) when the message was ignored (no ack); FWI_E_ARG for
 * a NULL ctrl, or a NULL payload with len > 0 (nothing counted). */
int fwi_ctrl_on_message(fwi_ctrl *ctrl, uint8_t type, const uint8_t *payload, size_t len,
                        uint64_t now_us);

/* One control tick: x_measured has n_x entries, u_out receives n_u entries (always written; 0 at
 * episode end and in IDLE, except the hold of cfg.home.hold). The bound on u_out is the episode's
 * [u_min, u_max] in every mode except a swing-up (±cfg.home.swing_u_max): a device's own output
 * clamp must allow the larger of the two. Returns the mode after the tick (>= 0), or FWI_E_ARG
 * for a NULL argument (nothing changes then). */
int fwi_ctrl_step(fwi_ctrl *ctrl, const double *x_measured, uint64_t now_us, double *u_out);
/* The same, with the raw readings x_measured was estimated from (copied into this tick's
 * rig_state_t; NULL = none). raw is read during the call only; FWI_E_ARG if n_enc is outside
 * 0..FWI_MAX_ENC. */
int fwi_ctrl_step_raw(fwi_ctrl *ctrl, const double *x_measured, const fwi_ctrl_raw *raw,
                      uint64_t now_us, double *u_out);

int fwi_ctrl_mode(const fwi_ctrl *ctrl);
/* seq of the episode or experiment in HOMING/RUNNING/EXCITING, 0 otherwise. */
int64_t fwi_ctrl_active_seq(const fwi_ctrl *ctrl);
int64_t fwi_ctrl_tick(const fwi_ctrl *ctrl);
const fwi_ctrl_stats *fwi_ctrl_get_stats(const fwi_ctrl *ctrl);
/* Physical homing counters (fwi_home.h): swing-ups, falls, homings, the last homing's time and
 * peak |u|. All zero with the teleport hook. */
const fwi_home_stats *fwi_ctrl_home_stats(const fwi_ctrl *ctrl);
/* The rig loop's timing counters, sent in every following rig_status_t (loop_overruns,
 * loop_latency_max_us); call it each tick from the loop's own counters. No-op for NULL. */
void fwi_ctrl_set_loop_stats(fwi_ctrl *ctrl, const fwi_ctrl_loop_stats *st);
/* Fills a rig_status_t with the current state (seq = the last status seq sent; does not send). */
void fwi_ctrl_fill_status(const fwi_ctrl *ctrl, uint64_t now_us, gtmsg_rig_status_t *out);

#ifdef __cplusplus
}
#endif
#endif
