/* gaintune-rig devices: what the rig loop reads from and writes to a plant (prefix rig_dev_).
 * A device is chosen by URL; its scheme picks the provider (rig_dev.c's table, as links do):
 *   sim:PLANT                 the ODE plant of sim/ ("disk", "furuta", ...); the Qube plants
 *                             answer with the Qube's SPI read frame (dev_sim.c)
 *   hil:CARD_TYPE:ID[?lib=P]  Quanser's HIL C API, loaded at run time (dev_hil.c), e.g.
 *                             hil:qube_servo2_usb:0, hil:qube_servo3_usb:0
 *   spidev:/dev/spidevB.C     the Qube's SPI panel through Linux spidev (dev_spidev.c)
 * One sample: encoder counts (24-bit Qube convention: encoder 0 arm, 1 pendulum), the arm
 * tachometer (counts/s and the raw word streamed in rig_state_t), status bits; a simulated
 * device may also give the true state (has_state). One command: motor volts, amplifier enable,
 * the LED colour. Every call returns 0 or -1 with a one-line reason in err (RIG_DEV_ERR_CAP).
 * Ownership: open allocates the device; close frees it and leaves it safe (0 V, amplifier off).
 * One thread. */
#ifndef GT_RIG_DEV_H
#define GT_RIG_DEV_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RIG_DEV_ERR_CAP 320
#define RIG_DEV_MAX_ENC 4
#define RIG_DEV_MAX_NX 12

/* Status bits of one sample (the Qube's SPI status byte, the HIL digital inputs 0..2). */
#define RIG_DEV_S_AMP_FAULT 0x01u
#define RIG_DEV_S_STALL_DETECTED 0x02u
#define RIG_DEV_S_STALL_ERROR 0x04u

typedef struct rig_dev_options {
    double dt;            /* control period [s] (the device's sample rate where it has one) */
    double u_min, u_max;  /* input limits [V]: every command is clamped to them */
    int n_enc;            /* encoder channels the task uses (disk 1, furuta 2) */
    /* sim: only */
    uint64_t seed;
    double noise_scale;
    int quantize;         /* 1: the Qube plants give counts only; 0: also the true state */
    const char *sim_start;/* "upright" (x = 0, default) or "hanging" (pendulum down, at rest) */
    /* hardware devices */
    double watchdog_s;    /* HIL watchdog timeout (0 = do not arm) */
} rig_dev_options;

void rig_dev_options_default(rig_dev_options *o);

typedef struct rig_dev_info {
    char plant[16];       /* the task this device is ("furuta", "disk", ... ; "" = from config) */
    int n_enc;            /* encoder channels read (0: the device gives the state itself) */
    int nx;               /* state entries of has_state samples */
    int paced;            /* 1: read blocks until the next sample (the device's clock paces) */
    int simulated;        /* 1: a virtual plant (ticks may run faster than real time) */
    int can_teleport;     /* 1: teleport is available (simulator only) */
    int can_guard;        /* 1: guard_reset can make the device safe from another process */
} rig_dev_info;

typedef struct rig_dev_in {
    int32_t enc[RIG_DEV_MAX_ENC];
    double tach_cps;      /* arm tachometer, encoder-0 counts/s (0 when the device has none) */
    uint32_t tach_word;   /* the raw word for rig_state_t (Qube SPI word; HIL: re-encoded) */
    uint32_t status;      /* RIG_DEV_S_* */
    int has_state;
    double x[RIG_DEV_MAX_NX];
} rig_dev_in;

typedef struct rig_dev_out {
    double volts;         /* clamped to [u_min, u_max] by the device */
    int amp_enable;
    double led[3];        /* red, green, blue in 0..1 */
} rig_dev_out;

typedef struct rig_dev rig_dev;

typedef struct rig_dev_ops {
    const char *scheme;   /* "sim", "hil", "spidev" */
    int (*open)(const char *rest, const rig_dev_options *o, rig_dev **out, char *err);
    /* Starts sampling: the device is reset (counts zeroed, faults cleared, 0 V, amplifier off). */
    int (*start)(rig_dev *d, char *err);
    int (*read)(rig_dev *d, rig_dev_in *in, char *err);
    int (*write)(rig_dev *d, const rig_dev_out *out, char *err);
    /* Simulator only (NULL elsewhere): put the plant at x0 now, its noise stream restarted for
     * the request seq. Named teleport because no real plant can do it. */
    int (*teleport)(rig_dev *d, const double *x0, int nx, int64_t seq, char *err);
    /* Safe stop: 0 V, amplifier off, the reset frame; idempotent. */
    void (*stop)(rig_dev *d);
    void (*close)(rig_dev *d);
    /* From another process (the guard, after the control process died): open the device just
     * enough to leave it at 0 V with the amplifier off. NULL when the device cannot. */
    int (*guard_reset)(const char *rest, const rig_dev_options *o, char *err);
} rig_dev_ops;

struct rig_dev {
    const rig_dev_ops *ops;
    rig_dev_info info;
};

/* The provider of url's scheme and the text after "scheme:"; NULL with err for an unknown one. */
const rig_dev_ops *rig_dev_find(const char *url, const char **rest, char *err);
/* Opens url: rig_dev_find + ops->open. NULL with err. */
rig_dev *rig_dev_open(const char *url, const rig_dev_options *o, char *err);

extern const rig_dev_ops rig_dev_sim_ops, rig_dev_hil_ops, rig_dev_spidev_ops;

/* Helpers for the providers. */
void rig_dev_err(char *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
double rig_dev_clamp(double v, double lo, double hi);

#ifdef __cplusplus
}
#endif
#endif
