/* fwi_excite — see fwi_excite.h for the signals. */
#include "fwi_excite.h"

#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double uniform01(uint64_t *s) { return (double)(splitmix64(s) >> 11) * 0x1.0p-53; }

static double white(uint64_t *s)
{
    double sum = -6.0;
    for (int k = 0; k < 12; k++) sum += uniform01(s);
    if (sum > FWI_EXCITE_WHITE_CLIP) return FWI_EXCITE_WHITE_CLIP;
    if (sum < -FWI_EXCITE_WHITE_CLIP) return -FWI_EXCITE_WHITE_CLIP;
    return sum;
}

/* One step of the Fibonacci LFSR x^31 + x^28 + 1; returns the output bit. */
static int lfsr_bit(uint32_t *r)
{
    const uint32_t b = ((*r >> 30) ^ (*r >> 27)) & 1u;
    *r = ((*r << 1) | b) & 0x7FFFFFFFu;
    return (int)b;
}

static void draw(fwi_excite_gen *g)
{
    for (int i = 0; i < g->n_u; i++) {
        if (g->signal == FWI_EXCITE_WHITE) g->cur[i] = g->amp[i] * white(&g->rng[i]);
        else g->cur[i] = lfsr_bit(&g->lfsr[i]) ? g->amp[i] : -g->amp[i];
    }
    g->left = g->hold;
}

int fwi_excite_gen_init(fwi_excite_gen *g, const gtmsg_excite_t *e, double dt)
{
    if (!g) return FWI_E_ARG;
    memset(g, 0, sizeof *g);
    if (!e || e->n_u < 1 || e->n_u > FWI_MAX_NU || !(dt > 0.0)) return FWI_E_ARG;
    g->n_u = e->n_u; /* from here a refused signal leaves a generator of zeros */
    const int sig = e->signal;
    if (sig != FWI_EXCITE_WHITE && sig != FWI_EXCITE_PRBS && sig != FWI_EXCITE_MULTISINE)
        return FWI_E_ARG;
    if (sig != FWI_EXCITE_MULTISINE && e->hold_ticks < 1) return FWI_E_ARG;
    if (sig == FWI_EXCITE_MULTISINE &&
        (e->n_sines < 1 || e->n_sines > FWI_EXCITE_MAX_SINES || !(e->f_min_hz > 0.0) ||
         !(e->f_max_hz >= e->f_min_hz) || !(e->f_max_hz < 0.5 / dt)))
        return FWI_E_ARG;
    for (int i = 0; i < g->n_u; i++) {
        g->amp[i] = e->amplitude[i];
        uint64_t s = (uint64_t)e->seed ^ (0xD1B54A32D192ED03ull * (uint64_t)(i + 1));
        g->rng[i] = splitmix64(&s);
        uint32_t r = (uint32_t)(splitmix64(&g->rng[i]) & 0x7FFFFFFFu);
        g->lfsr[i] = r ? r : 1u;
    }
    if (sig == FWI_EXCITE_MULTISINE) {
        g->n_sines = e->n_sines;
        const double df = g->n_sines > 1 ? (e->f_max_hz - e->f_min_hz) / (g->n_sines - 1) : 0.0;
        for (int k = 0; k < g->n_sines; k++) {
            const double w = TWO_PI * (e->f_min_hz + k * df) * dt;
            g->rc[k] = cos(w);
            g->rs[k] = sin(w);
            for (int i = 0; i < g->n_u; i++) {
                const double ph = TWO_PI * uniform01(&g->rng[i]);
                g->c[i][k] = cos(ph);
                g->s[i][k] = sin(ph);
            }
        }
    } else {
        g->hold = e->hold_ticks;
    }
    g->signal = sig;
    return FWI_OK;
}

void fwi_excite_gen_next(fwi_excite_gen *g, double *out)
{
    if (g->signal == FWI_EXCITE_MULTISINE) {
        for (int i = 0; i < g->n_u; i++) {
            double sum = 0.0;
            for (int k = 0; k < g->n_sines; k++) {
                const double c = g->c[i][k], s = g->s[i][k];
                sum += s;
                g->c[i][k] = c * g->rc[k] - s * g->rs[k];
                g->s[i][k] = s * g->rc[k] + c * g->rs[k];
            }
            out[i] = g->amp[i] * sum / g->n_sines;
        }
        return;
    }
    if (g->signal == 0) {
        for (int i = 0; i < g->n_u; i++) out[i] = 0.0;
        return;
    }
    if (g->left <= 0) draw(g);
    g->left--;
    for (int i = 0; i < g->n_u; i++) out[i] = g->cur[i];
}
