/* standin_plant: see standin_plant.h. */
#include "standin_plant.h"

#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "fwi_qube.h"
#include "sim_plant.h"

struct standin {
    sim_plant *p;
    double volts;
    int amp;
    double led[3];
    uint64_t samples;
    uint32_t fault_bit;
    uint64_t fault_at;
    int32_t offset[2];   /* added to the plant's counts (presets) */
};

static standin g_s;
static int g_made = 0;

int standin_fault_is(const char *name)
{
    const char *f = getenv("GT_STANDIN_FAULT");
    if (!f) return 0;
    const size_t n = strlen(name);
    return !strncmp(f, name, n) && (f[n] == 0 || f[n] == '@');
}

static void raw_counts(const standin *s, int32_t enc[2], uint32_t *tach)
{
    uint8_t f[FWI_QUBE_FRAME_LEN];
    fwi_qube_status st;
    memset(&st, 0, sizeof st);
    if (sim_plant_qube_frame(s->p, f, sizeof f) != GT_OK || fwi_qube_unpack(f, sizeof f, &st) != FWI_OK)
        memset(&st, 0, sizeof st);
    enc[0] = st.enc[0];
    enc[1] = st.enc[1];
    *tach = st.tach;
}

standin *standin_get(void)
{
    if (g_made) return g_s.p ? &g_s : NULL;
    g_made = 1;
    const char *plant = getenv("GT_STANDIN_PLANT");
    const char *start = getenv("GT_STANDIN_START");
    const char *seed = getenv("GT_STANDIN_SEED");
    sim_plant_settings ps;
    sim_plant_settings_default(&ps);
    ps.seed = seed ? strtoull(seed, NULL, 10) : 7;
    if (sim_plant_create(plant ? plant : "disk", &ps, &g_s.p) != GT_OK) return NULL;
    double x[12] = {0};
    if (start && !strcmp(start, "hanging")) x[1] = M_PI;
    if (sim_plant_reset(g_s.p, x) != GT_OK) return NULL;
    static const char *const bits[] = {"amp_fault", "stall_detected", "stall_error"};
    for (int i = 0; i < 3; i++)
        if (standin_fault_is(bits[i])) {
            g_s.fault_bit = 1u << i;
            const char *at = strchr(getenv("GT_STANDIN_FAULT"), '@');
            g_s.fault_at = at ? strtoull(at + 1, NULL, 10) : 0;
        }
    return &g_s;
}

void standin_advance(standin *s, double t)
{
    double u[4] = {s->amp ? s->volts : 0.0};
    while (t > 1e-9) {
        const double h = t > 0.002 ? 0.002 : t;
        if (sim_plant_step(s->p, u, h) != GT_OK) break; /* diverged: reads as non-finite */
        t -= h;
    }
}

void standin_read(standin *s, int32_t enc[2], uint32_t *tach_word, double *tach_cps,
                  uint32_t *status)
{
    int32_t raw[2];
    uint32_t tach;
    raw_counts(s, raw, &tach);
    for (int c = 0; c < 2; c++) {
        /* 24-bit counter, as the Qube's */
        int32_t v = (int32_t)(((uint32_t)(raw[c] + s->offset[c]) & 0xFFFFFFu) << 8) >> 8;
        enc[c] = v;
    }
    *tach_word = tach;
    *tach_cps = fwi_qube_tach_counts_per_s(tach);
    *status = s->fault_bit && s->samples >= s->fault_at ? s->fault_bit : 0;
}

void standin_sample(standin *s) { s->samples++; }

void standin_preset(standin *s, int ch, int32_t counts)
{
    int32_t raw[2];
    uint32_t tach;
    raw_counts(s, raw, &tach);
    s->offset[ch] = counts - raw[ch];
}

void standin_command(standin *s, double volts, int amp, const double *led)
{
    s->volts = volts;
    s->amp = amp;
    if (led) memcpy(s->led, led, sizeof s->led);
    const char *path = getenv("GT_STANDIN_STATE");
    if (!path || !path[0]) return;
    char tmp[600], line[200];
    snprintf(tmp, sizeof tmp, "%.590s.tmp", path);
    const int n = snprintf(line, sizeof line, "amp=%d volts=%.4f samples=%llu leds=%.2f,%.2f,%.2f\n",
                           amp, amp ? volts : 0.0, (unsigned long long)s->samples, s->led[0],
                           s->led[1], s->led[2]);
    /* raw system calls: the spidev shim interposes open() itself */
    const int fd = (int)syscall(SYS_openat, AT_FDCWD, tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return;
    if (write(fd, line, (size_t)n) != n) {
    }
    close(fd);
    (void)rename(tmp, path);
}
