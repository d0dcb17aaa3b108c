/* A stand-in for Quanser's libhil: the calls gaintune-rig's hil: device makes, with the
 * signatures of Quanser's hil.h, answered by the ODE plant (standin_plant.h). Built as a shared
 * library and loaded by path (hil:...?lib=PATH or GT_HIL_LIBRARY), as the real one is.
 * Cards: qube_servo2_usb and qube_servo3_usb, identifier "0"; anything else is
 * QERR_BOARD_NOT_FOUND. The encoder reader task paces like the hardware clock: sample k is
 * released at start + k / frequency (CLOCK_MONOTONIC, scaled by GT_STANDIN_TIME_SCALE, default
 * 1), and each sample advances the plant by 1 / frequency of simulated time. The watchdog
 * calls succeed (or fail "not supported" with GT_STANDIN_FAULT=no_watchdog); expiry is not
 * modelled. Channels outside the Qube's map are QERR_INVALID_CHANNEL-like errors. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "standin_plant.h"

#define EXPORT __attribute__((visibility("default")))
typedef int t_error;
typedef void *t_card;
typedef void *t_task;
typedef uint32_t t_uint32;
typedef int32_t t_int32;
typedef char t_boolean;
typedef double t_double;
typedef int t_clock;

#define QERR_BOARD_NOT_FOUND 108
#define QERR_BOARD_IN_USE 109
#define QERR_NOT_SUPPORTED 64
#define QERR_INVALID_CHANNEL 58

typedef struct card {
    int open;
    int servo3;
    int amp;
    double volts;
    double led[3];
} card;
typedef struct task {
    card *c;
    double freq;
    uint64_t k;
    uint64_t t0_ns;
    int running;
} task;

static card g_card;
static task g_task;

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

EXPORT t_error msg_get_error_messageA(const char *locale, t_error e, char *buf, size_t len)
{
    (void)locale;
    const char *t = -e == QERR_BOARD_NOT_FOUND ? "The board was not found (stand-in)"
                  : -e == QERR_BOARD_IN_USE    ? "The board is in use (stand-in)"
                  : -e == QERR_NOT_SUPPORTED   ? "The operation is not supported (stand-in)"
                                               : "Stand-in HIL error";
    snprintf(buf, len, "%s", t);
    return 0;
}

EXPORT t_error hil_open(const char *type, const char *id, t_card *out)
{
    if (standin_fault_is("board_not_found") || strcmp(id, "0") ||
        (strcmp(type, "qube_servo2_usb") && strcmp(type, "qube_servo3_usb")))
        return -QERR_BOARD_NOT_FOUND;
    if (g_card.open) return -QERR_BOARD_IN_USE;
    if (!standin_get()) return -QERR_BOARD_NOT_FOUND;
    memset(&g_card, 0, sizeof g_card);
    g_card.open = 1;
    g_card.servo3 = !strcmp(type, "qube_servo3_usb");
    *out = &g_card;
    return 0;
}

EXPORT t_error hil_close(t_card c)
{
    ((card *)c)->open = 0;
    return 0;
}

EXPORT t_error hil_set_card_specific_options(t_card c, const char *o, size_t n)
{
    (void)o;
    (void)n;
    return ((card *)c)->servo3 ? 0 : -QERR_NOT_SUPPORTED;
}

static int check(const t_uint32 *ch, t_uint32 n, t_uint32 lo, t_uint32 hi)
{
    for (t_uint32 i = 0; i < n; i++)
        if (ch[i] < lo || ch[i] > hi) return -QERR_INVALID_CHANNEL;
    return 0;
}

EXPORT t_error hil_read_digital(t_card c, const t_uint32 *ch, t_uint32 n, t_boolean *buf)
{
    (void)c;
    if (check(ch, n, 0, 2)) return -QERR_INVALID_CHANNEL;
    int32_t enc[2];
    uint32_t w, st;
    double cps;
    standin_read(standin_get(), enc, &w, &cps, &st);
    for (t_uint32 i = 0; i < n; i++) buf[i] = (st >> ch[i]) & 1u;
    return 0;
}

EXPORT t_error hil_read_other(t_card c, const t_uint32 *ch, t_uint32 n, t_double *buf)
{
    card *cd = c;
    if (check(ch, n, 14000, cd->servo3 ? 14001 : 14000)) return -QERR_INVALID_CHANNEL;
    int32_t enc[2];
    uint32_t w, st;
    double cps;
    standin_read(standin_get(), enc, &w, &cps, &st);
    for (t_uint32 i = 0; i < n; i++) buf[i] = ch[i] == 14000 ? cps : 0.0;
    return 0;
}

static void commit(card *c) { standin_command(standin_get(), c->volts, c->amp, c->led); }

EXPORT t_error hil_write_analog(t_card c, const t_uint32 *ch, t_uint32 n, const t_double *buf)
{
    card *cd = c;
    if (check(ch, n, 0, 0)) return -QERR_INVALID_CHANNEL;
    if (n) cd->volts = fmax(-15, fmin(15, buf[0]));
    commit(cd);
    return 0;
}

EXPORT t_error hil_write_digital(t_card c, const t_uint32 *ch, t_uint32 n, const t_boolean *buf)
{
    card *cd = c;
    if (check(ch, n, 0, 0)) return -QERR_INVALID_CHANNEL;
    if (n) cd->amp = buf[0] != 0;
    commit(cd);
    return 0;
}

EXPORT t_error hil_write_other(t_card c, const t_uint32 *ch, t_uint32 n, const t_double *buf)
{
    card *cd = c;
    if (check(ch, n, 11000, 11002)) return -QERR_INVALID_CHANNEL;
    for (t_uint32 i = 0; i < n; i++) cd->led[ch[i] - 11000] = buf[i];
    commit(cd);
    return 0;
}

EXPORT t_error hil_set_encoder_counts(t_card c, const t_uint32 *ch, t_uint32 n, const t_int32 *buf)
{
    (void)c;
    if (check(ch, n, 0, 1)) return -QERR_INVALID_CHANNEL;
    for (t_uint32 i = 0; i < n; i++) standin_preset(standin_get(), (int)ch[i], buf[i]);
    return 0;
}

EXPORT t_error hil_task_create_encoder_reader(t_card c, t_uint32 samples, const t_uint32 *ch,
                                              t_uint32 n, t_task *out)
{
    if (!samples || check(ch, n, 0, 1)) return -QERR_INVALID_CHANNEL;
    memset(&g_task, 0, sizeof g_task);
    g_task.c = c;
    *out = &g_task;
    return 0;
}

EXPORT t_error hil_task_start(t_task t, t_clock clk, t_double freq, t_uint32 n)
{
    (void)n;
    task *tk = t;
    if (clk != 0 || !(freq > 0)) return -QERR_NOT_SUPPORTED;
    tk->freq = freq;
    tk->k = 0;
    tk->t0_ns = mono_ns();
    tk->running = 1;
    return 0;
}

/* Blocks until the next sample is due, advances the plant one period, returns its counts. */
EXPORT t_error hil_task_read_encoder(t_task t, t_uint32 n, t_int32 *buf)
{
    task *tk = t;
    if (!tk->running || n != 1) return -QERR_NOT_SUPPORTED;
    const char *sc = getenv("GT_STANDIN_TIME_SCALE");
    const double scale = sc ? atof(sc) : 1.0;
    tk->k++;
    const uint64_t due = tk->t0_ns + (uint64_t)llround((double)tk->k * 1e9 / (tk->freq * scale));
    struct timespec ts = {(time_t)(due / 1000000000ull), (long)(due % 1000000000ull)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
    standin *s = standin_get();
    standin_advance(s, 1.0 / tk->freq);
    standin_sample(s);
    int32_t enc[2];
    uint32_t w, st;
    double cps;
    standin_read(s, enc, &w, &cps, &st);
    buf[0] = enc[0];
    buf[1] = enc[1];
    return 1;
}

EXPORT t_error hil_task_stop(t_task t)
{
    ((task *)t)->running = 0;
    return 0;
}

EXPORT t_error hil_task_delete(t_task t)
{
    (void)t;
    return 0;
}

static t_error wd(void) { return standin_fault_is("no_watchdog") ? -QERR_NOT_SUPPORTED : 0; }

EXPORT t_error hil_watchdog_set_analog_expiration_state(t_card c, const t_uint32 *ch, t_uint32 n,
                                                        const t_double *v)
{
    (void)c; (void)ch; (void)n; (void)v;
    return wd();
}
EXPORT t_error hil_watchdog_set_digital_expiration_state(t_card c, const t_uint32 *ch, t_uint32 n,
                                                         const int *v)
{
    (void)c; (void)ch; (void)n; (void)v;
    return wd();
}
EXPORT t_error hil_watchdog_start(t_card c, t_double s)
{
    (void)c; (void)s;
    return wd();
}
EXPORT t_error hil_watchdog_reload(t_card c)
{
    (void)c;
    return wd();
}
EXPORT t_error hil_watchdog_clear(t_card c)
{
    (void)c;
    return wd();
}
