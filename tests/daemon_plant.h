/* The plant the in-process daemon tests drive (daemon_fixture.h, daemon_multi_test.c): an
 * unstable, lightly coupled second-order system, x+ = A x + B u (dt 0.01 s; open loop diverges,
 * the LQR holds it), its task weights, the test clock, and its white-input system-ID log.
 * Included once per test executable. */
#ifndef GT_TEST_DAEMON_PLANT_H
#define GT_TEST_DAEMON_PLANT_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <lcm/eventlog.h>
#include <string.h>
#include <time.h>

#include "fwi_proto.h"
#include "gaintune/gt_rng.h"

#define NX 2
#define NU 1
static const double PA[NX * NX] = {1.02, 0.01, 0.05, 0.99};
static const double PB[NX * NU] = {0.0, 0.01};
static const double TQ[NX * NX] = {1, 0, 0, 0.1};
static const double TR[NU * NU] = {0.1};

static inline void sleep_us(long us) {
    struct timespec ts = {us / 1000000, (us % 1000000) * 1000};
    nanosleep(&ts, NULL);
}

static inline uint64_t mono_us(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

/* The system-ID log at path: 4 episodes of 120 ticks of the plant under white input (std 3,
 * process noise 1e-4, rng seed 7), a gap of 5 ticks between them. bias > 0 adds bias · x0² to
 * the second state's step, a nonlinearity the linear model class cannot fit. */
static inline void write_plant_log(const char *path, double bias) {
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    assert_non_null(log);
    gt_rng rng;
    gt_rng_seed(&rng, 7);
    int64_t tick = 0;
    for (int ep = 0; ep < 4; ++ep, tick += 5) {
        double x[NX] = {0.1 * ep, 0};
        for (int t = 0; t < 120; ++t, ++tick) {
            gtmsg_rig_state_t m;
            memset(&m, 0, sizeof m);
            m.rig_id = 1;
            m.tick = tick;
            m.n_x = NX;
            m.n_u = NU;
            double u = 3.0 * gt_rng_normal(&rng);
            memcpy(m.x, x, sizeof x);
            m.u[0] = u;
            uint8_t b[512];
            int n = fwi_msg_encode(FWI_MSG_RIG_STATE, &m, b, sizeof b);
            assert_true(n > 0);
            lcm_eventlog_event_t ev = {0, 1, (int32_t)strlen("GT_RIG_STATE"), n,
                                       (char *)"GT_RIG_STATE", b};
            assert_int_equal(lcm_eventlog_write_event(log, &ev), 0);
            double xn[NX];
            for (int i = 0; i < NX; ++i) {
                xn[i] = PB[i] * u + 1e-4 * gt_rng_normal(&rng);
                for (int k = 0; k < NX; ++k) xn[i] += PA[i * NX + k] * x[k];
            }
            if (bias != 0) xn[1] += bias * x[0] * x[0];
            memcpy(x, xn, sizeof x);
        }
    }
    lcm_eventlog_destroy(log);
}

#endif
