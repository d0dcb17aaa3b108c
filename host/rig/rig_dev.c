/* rig_dev: the provider table (see rig_dev.h). */
#include "rig/rig_dev.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static const rig_dev_ops *const kProviders[] = {&rig_dev_sim_ops, &rig_dev_hil_ops,
                                                &rig_dev_spidev_ops};

void rig_dev_options_default(rig_dev_options *o)
{
    memset(o, 0, sizeof *o);
    o->dt = 0.002;
    o->u_min = -10;
    o->u_max = 10;
    o->n_enc = 2;
    o->noise_scale = 1.0;
    o->quantize = 1;
    o->sim_start = "upright";
    o->watchdog_s = 0.1;
}

void rig_dev_err(char *err, const char *fmt, ...)
{
    if (!err) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, RIG_DEV_ERR_CAP, fmt, ap);
    va_end(ap);
}

double rig_dev_clamp(double v, double lo, double hi)
{
    if (!(v == v)) return 0.0;
    return v < lo ? lo : v > hi ? hi : v;
}

const rig_dev_ops *rig_dev_find(const char *url, const char **rest, char *err)
{
    const char *colon = url ? strchr(url, ':') : NULL;
    if (colon) {
        const size_t n = (size_t)(colon - url);
        for (size_t i = 0; i < sizeof kProviders / sizeof *kProviders; i++)
            if (strlen(kProviders[i]->scheme) == n && !strncmp(url, kProviders[i]->scheme, n)) {
                *rest = colon + 1;
                return kProviders[i];
            }
    }
    rig_dev_err(err, "device '%s': unknown; use sim:PLANT (disk, furuta, cartpole, quadcopter), "
                "hil:qube_servo2_usb:0, hil:qube_servo3_usb:0 or spidev:/dev/spidevB.C",
                url ? url : "");
    return NULL;
}

rig_dev *rig_dev_open(const char *url, const rig_dev_options *o, char *err)
{
    const char *rest = NULL;
    const rig_dev_ops *ops = rig_dev_find(url, &rest, err);
    if (!ops) return NULL;
    rig_dev *d = NULL;
    if (ops->open(rest, o, &d, err) != 0) return NULL;
    d->ops = ops;
    return d;
}
