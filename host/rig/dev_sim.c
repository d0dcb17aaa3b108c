/* sim:PLANT — the ODE plant of sim/ as a device (rig_dev.h). The Qube plants answer with the
 * Qube's SPI read frame (sim_plant_qube_frame, decoded with fwi_qube_unpack), so the rig's
 * estimator sees what it sees on a Qube; the other plants (and quantize = 0) give the true
 * state. write() holds the command over one control period (sim_plant_step, simulated time):
 * the plant's clock is the tick count, whatever the loop's wall-clock pacing. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fwi_qube.h"
#include "gaintune/gt_rng.h"
#include "rig/rig_dev.h"
#include "sim_task.h"

typedef struct dev_sim {
    rig_dev base;
    sim_task task;
    sim_plant *plant;
    rig_dev_options o;
    int qube;
    int diverged;
} dev_sim;

static int sim_open(const char *rest, const rig_dev_options *o, rig_dev **out, char *err)
{
    dev_sim *d = calloc(1, sizeof *d);
    if (!d) {
        rig_dev_err(err, "sim:%s: out of memory", rest);
        return -1;
    }
    if (sim_task_get(rest, &d->task) != GT_OK) {
        rig_dev_err(err, "device sim:%s: unknown plant (disk, furuta, cartpole, quadcopter)", rest);
        free(d);
        return -1;
    }
    sim_plant_settings ps;
    sim_plant_settings_default(&ps);
    ps.noise_scale = o->noise_scale;
    ps.seed = o->seed;
    if (sim_task_make_plant(&d->task, &ps, &d->plant) != GT_OK) {
        rig_dev_err(err, "device sim:%s: cannot create the plant (noise scale %g)", rest,
                    o->noise_scale);
        free(d);
        return -1;
    }
    d->o = *o;
    d->qube = sim_plant_is_qube(d->plant);
    rig_dev_info *in = &d->base.info;
    strncpy(in->plant, d->task.name, sizeof in->plant - 1);
    in->n_enc = d->qube ? d->task.nx / 2 : 0;
    in->nx = d->task.nx;
    in->simulated = 1;
    in->can_teleport = 1;
    *out = &d->base;
    return 0;
}

static int sim_start(rig_dev *base, char *err)
{
    dev_sim *d = (dev_sim *)base;
    double x[SIM_MAX_NX] = {0};
    if (d->o.sim_start && !strcmp(d->o.sim_start, "hanging")) {
        if (strcmp(d->task.name, "furuta")) {
            rig_dev_err(err, "device sim:%s: start=hanging is for the furuta plant", d->task.name);
            return -1;
        }
        x[1] = M_PI;
    }
    if (sim_plant_reset(d->plant, x) != GT_OK) {
        rig_dev_err(err, "device sim:%s: reset failed", d->task.name);
        return -1;
    }
    return 0;
}

static int sim_read(rig_dev *base, rig_dev_in *in, char *err)
{
    (void)err;
    dev_sim *d = (dev_sim *)base;
    memset(in, 0, sizeof *in);
    double x[SIM_MAX_NX];
    sim_plant_state(d->plant, x);
    int finite = 1;
    for (int i = 0; i < d->task.nx; i++) finite &= isfinite(x[i]) != 0;
    if (d->qube) {
        uint8_t f[FWI_QUBE_FRAME_LEN];
        fwi_qube_status st;
        if (finite && sim_plant_qube_frame(d->plant, f, sizeof f) == GT_OK &&
            fwi_qube_unpack(f, sizeof f, &st) == FWI_OK) {
            for (int c = 0; c < base->info.n_enc; c++) in->enc[c] = st.enc[c];
            in->tach_word = st.tach;
            in->tach_cps = fwi_qube_tach_counts_per_s(st.tach);
            in->status = st.status;
        } else {
            finite = 0;
        }
    }
    if (!d->qube || !d->o.quantize || !finite) {
        in->has_state = 1;
        for (int i = 0; i < d->task.nx; i++) in->x[i] = finite ? x[i] : NAN;
    }
    return 0;
}

static int sim_write(rig_dev *base, const rig_dev_out *out, char *err)
{
    (void)err;
    dev_sim *d = (dev_sim *)base;
    double u[SIM_MAX_NU] = {0};
    if (out->amp_enable) u[0] = rig_dev_clamp(out->volts, d->o.u_min, d->o.u_max);
    /* a diverged plant reads as non-finite and the controller aborts on it */
    if (sim_plant_step(d->plant, u, d->task.dt) != GT_OK) d->diverged = 1;
    return 0;
}

static int sim_teleport(rig_dev *base, const double *x0, int nx, int64_t seq, char *err)
{
    dev_sim *d = (dev_sim *)base;
    if (nx != d->task.nx) {
        rig_dev_err(err, "teleport: %d states for the %d-state %s", nx, d->task.nx, d->task.name);
        return -1;
    }
    /* independent, reproducible noise per episode: stream (seed, seq) of the rig's seed, as
       the in-process simulated rig (sim_rig.h) draws it */
    gt_rng g;
    gt_rng_seed_stream(&g, d->o.seed, (uint64_t)seq);
    sim_plant_seed(d->plant, gt_rng_u64(&g));
    if (sim_plant_reset(d->plant, x0) != GT_OK) {
        rig_dev_err(err, "teleport: the %s plant refused x0", d->task.name);
        return -1;
    }
    d->diverged = 0;
    return 0;
}

static void sim_stop(rig_dev *base) { (void)base; }

static void sim_close(rig_dev *base)
{
    dev_sim *d = (dev_sim *)base;
    if (!d) return;
    sim_plant_destroy(d->plant);
    free(d);
}

const rig_dev_ops rig_dev_sim_ops = {"sim",        sim_open, sim_start,    sim_read, sim_write,
                                     sim_teleport, sim_stop, sim_close, NULL};
