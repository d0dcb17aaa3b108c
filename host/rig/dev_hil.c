/* hil:CARD_TYPE:ID — a USB Qube (Qube Servo 2 USB, Qube Servo 3) through Quanser's HIL C API
 * (rig_dev.h). The library is loaded at run time (dlopen: ?lib=PATH, else $GT_HIL_LIBRARY,
 * else libhil.so.1, libhil.so); it is never a build dependency. Only the calls of Quanser's
 * hil.h used below are looked up, with the signatures Quanser documents.
 * Channels (Quanser's examples): encoders 0 (arm) and 1 (pendulum), analog output 0 = motor
 * volts (clamped to the configured input limits), digital output 0 = amplifier enable, digital
 * inputs 0/1/2 = amplifier fault / stall detected / stall error, other input 14000 = arm
 * tachometer in counts/s (14001 the pendulum's, Qube Servo 3), other outputs 11000..11002 =
 * LED red/green/blue (0..1).
 * Pacing: an encoder reader task on HARDWARE_CLOCK_0 at 1/dt; read() blocks in
 * hil_task_read_encoder until the next sample (0.1 s of samples buffered).
 * Watchdog: 0 V and the amplifier off on expiry, armed for watchdog_s and reloaded every write;
 * a card that refuses it is said so at start (the guard process still resets the device). */
#include <dlfcn.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fwi_qube.h"
#include "rig/rig_dev.h"

typedef int t_error;
typedef void *t_card;
typedef void *t_task;
typedef uint32_t t_uint32;
typedef int32_t t_int32;
typedef char t_boolean;
typedef double t_double;
typedef int t_clock;

#define HARDWARE_CLOCK_0 0
#define QERR_BOARD_NOT_FOUND 108
#define QERR_BOARD_IN_USE 109
#define QERR_BUFFER_OVERFLOW 111
#define DIGITAL_STATE_LOW 0

typedef struct hil_api {
    void *lib;
    void *common;
    t_error (*open)(const char *, const char *, t_card *);
    t_error (*close)(t_card);
    t_error (*set_card_specific_options)(t_card, const char *, size_t);
    t_error (*read_digital)(t_card, const t_uint32 *, t_uint32, t_boolean *);
    t_error (*read_other)(t_card, const t_uint32 *, t_uint32, t_double *);
    t_error (*write_analog)(t_card, const t_uint32 *, t_uint32, const t_double *);
    t_error (*write_digital)(t_card, const t_uint32 *, t_uint32, const t_boolean *);
    t_error (*write_other)(t_card, const t_uint32 *, t_uint32, const t_double *);
    t_error (*set_encoder_counts)(t_card, const t_uint32 *, t_uint32, const t_int32 *);
    t_error (*task_create_encoder_reader)(t_card, t_uint32, const t_uint32 *, t_uint32, t_task *);
    t_error (*task_start)(t_task, t_clock, t_double, t_uint32);
    t_error (*task_read_encoder)(t_task, t_uint32, t_int32 *);
    t_error (*task_stop)(t_task);
    t_error (*task_delete)(t_task);
    t_error (*wd_analog)(t_card, const t_uint32 *, t_uint32, const t_double *);
    t_error (*wd_digital)(t_card, const t_uint32 *, t_uint32, const int *);
    t_error (*wd_start)(t_card, t_double);
    t_error (*wd_reload)(t_card);
    t_error (*wd_clear)(t_card);
    t_error (*msg)(const char *, t_error, char *, size_t);
} hil_api;

typedef struct dev_hil {
    rig_dev base;
    hil_api api;
    t_card card;
    t_task task;
    char type[64], id[128];
    rig_dev_options o;
    int servo3;
    int watchdog;
    int task_started;
    double led[3];
    int led_sent;
    uint64_t samples;
} dev_hil;

static const t_uint32 kEnc[2] = {0, 1}, kAO0 = 0, kDO0 = 0, kDI[3] = {0, 1, 2},
                      kTach[2] = {14000, 14001}, kLed[3] = {11000, 11001, 11002};

static void hil_text(const hil_api *a, t_error e, char *buf, size_t cap)
{
    buf[0] = 0;
    if (a->msg && a->msg(NULL, e, buf, cap) >= 0 && buf[0]) return;
    snprintf(buf, cap, "Quanser error %d", -e);
}

#define SYM(field, name)                                                                      \
    do {                                                                                      \
        *(void **)&a->field = dlsym(a->lib, name);                                            \
        if (!a->field) {                                                                      \
            rig_dev_err(err, "HIL library %s has no %s: not Quanser's HIL API", path, name);  \
            dlclose(a->lib);                                                                  \
            return -1;                                                                        \
        }                                                                                     \
    } while (0)

static int api_load(hil_api *a, const char *lib_opt, char *err)
{
    memset(a, 0, sizeof *a);
    const char *env = getenv("GT_HIL_LIBRARY");
    const char *cand[3] = {lib_opt, env && env[0] ? env : NULL, NULL};
    const char *path = NULL;
    char first[RIG_DEV_ERR_CAP] = "";
    for (int i = 0; i < 2 && !a->lib; i++)
        if (cand[i]) {
            path = cand[i];
            a->lib = dlopen(path, RTLD_NOW | RTLD_GLOBAL);
            if (!a->lib) snprintf(first, sizeof first, "%s", dlerror());
        }
    if (!a->lib && !lib_opt && !(env && env[0])) {
        static const char *const names[] = {"libhil.so.1", "libhil.so"};
        for (int i = 0; i < 2 && !a->lib; i++) {
            path = names[i];
            a->lib = dlopen(path, RTLD_NOW | RTLD_GLOBAL);
            if (!a->lib && !first[0]) snprintf(first, sizeof first, "%s", dlerror());
        }
    }
    if (!a->lib) {
        rig_dev_err(err, "Quanser's HIL library could not be loaded (%s): install the Quanser "
                    "SDK for Linux (Debian package quanser-sdk from Quanser's repository, "
                    "github.com/quanser/quanser_sdk_linux) or name the library with ?lib=PATH "
                    "or GT_HIL_LIBRARY", first);
        return -1;
    }
    SYM(open, "hil_open");
    SYM(close, "hil_close");
    SYM(set_card_specific_options, "hil_set_card_specific_options");
    SYM(read_digital, "hil_read_digital");
    SYM(read_other, "hil_read_other");
    SYM(write_analog, "hil_write_analog");
    SYM(write_digital, "hil_write_digital");
    SYM(write_other, "hil_write_other");
    SYM(set_encoder_counts, "hil_set_encoder_counts");
    SYM(task_create_encoder_reader, "hil_task_create_encoder_reader");
    SYM(task_start, "hil_task_start");
    SYM(task_read_encoder, "hil_task_read_encoder");
    SYM(task_stop, "hil_task_stop");
    SYM(task_delete, "hil_task_delete");
    /* optional: the watchdog and the error text */
    *(void **)&a->wd_analog = dlsym(a->lib, "hil_watchdog_set_analog_expiration_state");
    *(void **)&a->wd_digital = dlsym(a->lib, "hil_watchdog_set_digital_expiration_state");
    *(void **)&a->wd_start = dlsym(a->lib, "hil_watchdog_start");
    *(void **)&a->wd_reload = dlsym(a->lib, "hil_watchdog_reload");
    *(void **)&a->wd_clear = dlsym(a->lib, "hil_watchdog_clear");
    *(void **)&a->msg = dlsym(a->lib, "msg_get_error_messageA");
    if (!a->msg) {
        a->common = dlopen("libquanser_common.so.1", RTLD_NOW);
        if (!a->common) a->common = dlopen("libquanser_common.so", RTLD_NOW);
        if (a->common) *(void **)&a->msg = dlsym(a->common, "msg_get_error_messageA");
    }
    return 0;
}

static void api_unload(hil_api *a)
{
    if (a->common) dlclose(a->common);
    if (a->lib) dlclose(a->lib);
    memset(a, 0, sizeof *a);
}

/* "qube_servo2_usb:0[?lib=PATH]" → type, id, lib. */
static int parse_rest(const char *rest, char *type, size_t tcap, char *id, size_t icap,
                      char *lib, size_t lcap, char *err)
{
    char buf[448];
    snprintf(buf, sizeof buf, "%.440s", rest);
    lib[0] = 0;
    char *q = strstr(buf, "?lib=");
    if (q) {
        snprintf(lib, lcap, "%s", q + 5);
        *q = 0;
    }
    char *colon = strchr(buf, ':');
    if (!colon || colon == buf || !colon[1]) {
        rig_dev_err(err, "device hil:%s: needs hil:CARD_TYPE:ID, e.g. hil:qube_servo2_usb:0", rest);
        return -1;
    }
    *colon = 0;
    snprintf(type, tcap, "%.63s", buf);
    snprintf(id, icap, "%s", colon + 1);
    return 0;
}

/* Opens the card with the API loaded: the errors a user meets, named. */
static int card_open(hil_api *a, const char *type, const char *id, t_card *card, char *err)
{
    const t_error e = a->open(type, id, card);
    if (e >= 0) return 0;
    char text[200];
    hil_text(a, e, text, sizeof text);
    if (-e == QERR_BOARD_NOT_FOUND)
        rig_dev_err(err, "device hil:%s:%s: board not found (%s): is the Qube plugged in by USB "
                    "and powered, and is the card type right (qube_servo2_usb, qube_servo3_usb)?",
                    type, id, text);
    else if (-e == QERR_BOARD_IN_USE)
        rig_dev_err(err, "device hil:%s:%s: board in use (%s): another program (QUARC, a "
                    "second gaintune-rig) has it open", type, id, text);
    else
        rig_dev_err(err, "device hil:%s:%s: hil_open failed: %s", type, id, text);
    return -1;
}

/* 0 V, amplifier off. */
static void card_safe(const hil_api *a, t_card card)
{
    const t_double zero = 0;
    const t_boolean off = 0;
    (void)a->write_analog(card, &kAO0, 1, &zero);
    (void)a->write_digital(card, &kDO0, 1, &off);
}

static int hil_open_dev(const char *rest, const rig_dev_options *o, rig_dev **out, char *err)
{
    dev_hil *d = calloc(1, sizeof *d);
    char lib[256];
    if (!d) {
        rig_dev_err(err, "out of memory");
        return -1;
    }
    if (parse_rest(rest, d->type, sizeof d->type, d->id, sizeof d->id, lib, sizeof lib, err) != 0 ||
        api_load(&d->api, lib[0] ? lib : NULL, err) != 0) {
        free(d);
        return -1;
    }
    if (card_open(&d->api, d->type, d->id, &d->card, err) != 0) {
        api_unload(&d->api);
        free(d);
        return -1;
    }
    d->o = *o;
    d->servo3 = strstr(d->type, "servo3") != NULL;
    d->base.info.n_enc = o->n_enc;
    d->base.info.paced = 1;
    d->base.info.can_guard = 1;
    *out = &d->base;
    return 0;
}

static int fail_e(dev_hil *d, t_error e, const char *what, char *err)
{
    char text[200];
    hil_text(&d->api, e, text, sizeof text);
    rig_dev_err(err, "device hil:%s:%s: %s: %s", d->type, d->id, what, text);
    return -1;
}

static int hil_start(rig_dev *base, char *err)
{
    dev_hil *d = (dev_hil *)base;
    hil_api *a = &d->api;
    t_error e;
    if (d->servo3) {
        static const char opts[] = "deadband_compensation=0.3;pwm_en=0;enc0_velocity=3.0;"
                                   "enc1_velocity=3.0;min_diode_compensation=0.3;"
                                   "max_diode_compensation=1.5";
        if ((e = a->set_card_specific_options(d->card, opts, sizeof opts)) < 0)
            return fail_e(d, e, "setting the Qube Servo 3 options", err);
    }
    card_safe(a, d->card);
    const t_int32 zero[2] = {0, 0};
    if ((e = a->set_encoder_counts(d->card, kEnc, 2, zero)) < 0)
        return fail_e(d, e, "zeroing the encoders", err);
    d->watchdog = 0;
    if (d->o.watchdog_s > 0) {
        const t_double v0 = 0;
        const int low = DIGITAL_STATE_LOW;
        if (!a->wd_analog || !a->wd_digital || !a->wd_start || !a->wd_reload) {
            fprintf(stderr, "gaintune-rig: hil:%s:%s: this HIL library has no watchdog calls: "
                    "not armed (the guard process resets the card if the rig dies)\n",
                    d->type, d->id);
        } else if ((e = a->wd_analog(d->card, &kAO0, 1, &v0)) < 0 ||
                   (e = a->wd_digital(d->card, &kDO0, 1, &low)) < 0 ||
                   (e = a->wd_start(d->card, d->o.watchdog_s)) < 0) {
            char text[200];
            hil_text(a, e, text, sizeof text);
            fprintf(stderr, "gaintune-rig: hil:%s:%s: the card does not support the HIL "
                    "watchdog (%s): not armed (the guard process resets the card if the rig "
                    "dies)\n", d->type, d->id, text);
        } else {
            d->watchdog = 1;
            fprintf(stderr, "gaintune-rig: hil:%s:%s: watchdog armed (%.3f s: 0 V, amplifier "
                    "off on expiry)\n", d->type, d->id, d->o.watchdog_s);
        }
    }
    const t_uint32 buffered = (t_uint32)ceil(0.1 / d->o.dt) + 1;
    if ((e = a->task_create_encoder_reader(d->card, buffered, kEnc, 2, &d->task)) < 0)
        return fail_e(d, e, "creating the encoder reader task", err);
    if ((e = a->task_start(d->task, HARDWARE_CLOCK_0, 1.0 / d->o.dt, (t_uint32)-1)) < 0) {
        (void)a->task_delete(d->task);
        d->task = NULL;
        return fail_e(d, e, "starting the encoder reader task on HARDWARE_CLOCK_0", err);
    }
    d->task_started = 1;
    return 0;
}

static int hil_read(rig_dev *base, rig_dev_in *in, char *err)
{
    dev_hil *d = (dev_hil *)base;
    hil_api *a = &d->api;
    t_int32 enc[2];
    t_boolean di[3] = {0, 0, 0};
    t_double tach[2] = {0, 0};
    t_error e = a->task_read_encoder(d->task, 1, enc);
    if (e < 0) {
        if (-e == QERR_BUFFER_OVERFLOW)
            rig_dev_err(err, "hil:%s:%s: the encoder task's buffer overflowed: the loop was "
                        "too slow for %g Hz", d->type, d->id, 1.0 / d->o.dt);
        else
            return fail_e(d, e, "hil_task_read_encoder", err);
        return -1;
    }
    if ((e = a->read_digital(d->card, kDI, 3, di)) < 0) return fail_e(d, e, "reading the digital inputs", err);
    if ((e = a->read_other(d->card, kTach, d->servo3 ? 2 : 1, tach)) < 0)
        return fail_e(d, e, "reading the tachometer", err);
    memset(in, 0, sizeof *in);
    in->enc[0] = enc[0];
    in->enc[1] = enc[1];
    in->tach_cps = tach[0];
    in->tach_word = fwi_qube_tach_encode(tach[0]);
    in->status = (di[0] ? RIG_DEV_S_AMP_FAULT : 0) | (di[1] ? RIG_DEV_S_STALL_DETECTED : 0) |
                 (di[2] ? RIG_DEV_S_STALL_ERROR : 0);
    d->samples++;
    return 0;
}

static int hil_write(rig_dev *base, const rig_dev_out *out, char *err)
{
    dev_hil *d = (dev_hil *)base;
    hil_api *a = &d->api;
    const t_double v = out->amp_enable ? rig_dev_clamp(out->volts, d->o.u_min, d->o.u_max) : 0.0;
    const t_boolean en = out->amp_enable != 0;
    t_error e;
    if ((e = a->write_analog(d->card, &kAO0, 1, &v)) < 0) return fail_e(d, e, "writing the motor voltage", err);
    if ((e = a->write_digital(d->card, &kDO0, 1, &en)) < 0) return fail_e(d, e, "writing the amplifier enable", err);
    if (!d->led_sent || memcmp(d->led, out->led, sizeof d->led)) {
        if ((e = a->write_other(d->card, kLed, 3, out->led)) < 0) return fail_e(d, e, "writing the LEDs", err);
        memcpy(d->led, out->led, sizeof d->led);
        d->led_sent = 1;
    }
    if (d->watchdog && (e = a->wd_reload(d->card)) < 0) return fail_e(d, e, "reloading the watchdog", err);
    return 0;
}

static void hil_stop(rig_dev *base)
{
    dev_hil *d = (dev_hil *)base;
    if (d->task) {
        if (d->task_started) (void)d->api.task_stop(d->task);
        (void)d->api.task_delete(d->task);
        d->task = NULL;
        d->task_started = 0;
    }
    card_safe(&d->api, d->card);
    const double red[3] = {1, 0, 0};
    (void)d->api.write_other(d->card, kLed, 3, red);
    if (d->watchdog && d->api.wd_clear) (void)d->api.wd_clear(d->card);
    d->watchdog = 0;
}

static void hil_close_dev(rig_dev *base)
{
    dev_hil *d = (dev_hil *)base;
    if (!d) return;
    hil_stop(base);
    (void)d->api.close(d->card);
    api_unload(&d->api);
    free(d);
}

static int hil_guard_reset(const char *rest, const rig_dev_options *o, char *err)
{
    (void)o;
    char type[64], id[128], lib[256];
    hil_api a;
    t_card card = NULL;
    if (parse_rest(rest, type, sizeof type, id, sizeof id, lib, sizeof lib, err) != 0 ||
        api_load(&a, lib[0] ? lib : NULL, err) != 0)
        return -1;
    if (card_open(&a, type, id, &card, err) != 0) {
        api_unload(&a);
        return -1;
    }
    card_safe(&a, card);
    if (a.wd_clear) (void)a.wd_clear(card);
    (void)a.close(card);
    api_unload(&a);
    return 0;
}

const rig_dev_ops rig_dev_hil_ops = {"hil",       hil_open_dev, hil_start, hil_read,        hil_write,
                                     NULL,        hil_stop,     hil_close_dev, hil_guard_reset};
