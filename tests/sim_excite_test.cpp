// sim_rig: an excitation experiment through the simulated rig streams every tick with the raw
// counts the measured state was estimated from (fwi_qube frame → fwi_est), stops at its
// duration or its state limit with zero output, and is never run twice for one seq.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <vector>

extern "C" {
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
}
#include "fwi_est.h"
#include "fwi_proto.h"
#include "fwi_qube.h"
#include "sim_rig.h"

namespace {
struct message {
    uint8_t type;
    std::vector<uint8_t> payload;
};
struct host {
    std::deque<message> to_rig;
    std::vector<message> from_rig;
    template <class T> void push(int type, const T &m) {
        uint8_t buf[FWI_PAYLOAD_MAX];
        int n = fwi_msg_encode(type, &m, buf, sizeof buf);
        assert_true(n > 0);
        to_rig.push_back({(uint8_t)type, std::vector<uint8_t>(buf, buf + n)});
    }
    template <class T> std::vector<T> all(int type) const {
        std::vector<T> out;
        for (auto &m : from_rig)
            if (m.type == type) {
                T v;
                assert_int_equal(fwi_msg_decode(type, m.payload.data(), m.payload.size(), &v),
                                 FWI_OK);
                out.push_back(v);
            }
        return out;
    }
    // rig states of one experiment, in order
    std::vector<gtmsg_rig_state_t> experiment(int64_t id) const {
        std::vector<gtmsg_rig_state_t> out;
        for (auto &s : all<gtmsg_rig_state_t>(FWI_MSG_RIG_STATE))
            if (s.experiment_id == id) out.push_back(s);
        return out;
    }
};
int h_send(void *u, uint8_t type, const uint8_t *payload, size_t len) {
    static_cast<host *>(u)->from_rig.push_back({type, std::vector<uint8_t>(payload, payload + len)});
    return 0;
}
int h_poll(void *u, uint8_t *type, uint8_t *payload, size_t cap, size_t *len) {
    host *h = static_cast<host *>(u);
    if (h->to_rig.empty()) return 0;
    message m = h->to_rig.front();
    h->to_rig.pop_front();
    if (m.payload.size() > cap) return -1;
    *type = m.type;
    std::memcpy(payload, m.payload.data(), m.payload.size());
    *len = m.payload.size();
    return 1;
}

sim_rig *make_rig(const char *name, host *h) {
    sim_rig_settings s;
    sim_rig_settings_default(&s);
    s.state_decimation = 0;  // only the experiment streams: what it sends is what it must
    s.status_period_us = 0;
    s.report_repeat_us = 0;  // this host never acknowledges reports: count each one once
    sim_rig_transport tr = {h_send, h_poll, h};
    sim_rig *r = nullptr;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_create(name, &s, h ? &tr : nullptr, &r, detail), GT_OK);
    return r;
}

double sat(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }
}  // namespace

// Closed-loop excitation of the balancing pendulum: u = sat(-K x + e) around the nominal LQR.
static void test_furuta_excitation_streams_every_tick_with_the_counts_behind_the_state(void **) {
    host h;
    sim_rig *r = make_rig("furuta", &h);
    const sim_task *t = sim_rig_task(r);
    gtmsg_excite_t e;
    sim_rig_excite_fill(r, &e);
    e.experiment_id = 77;
    e.signal = FWI_EXCITE_WHITE;
    e.amplitude[0] = 1.0;
    e.seed = 5;
    e.duration = 500;  // 2 s at 250 Hz
    e.has_gain = 1;
    const double *K = sim_rig_nominal_K(r);
    for (int j = 0; j < 4; ++j) e.K[0][j] = K[j];
    e.x_limit[1] = 30 * M_PI / 180;
    gtmsg_report_t rep;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_excite(r, &e, 3, &rep, detail), GT_OK);
    assert_true(e.seq >= 1);
    assert_int_equal(rep.seq, e.seq);
    assert_int_equal(rep.episode_id, 77);
    assert_int_equal(rep.abort_reason, FWI_REASON_NONE);
    assert_int_equal(rep.steps, 500);
    auto st = h.experiment(77);
    assert_int_equal((int)st.size(), 501);  // every excitation tick + the one that ends it
    fwi_est_settings es;
    fwi_est_settings_qube(&es, 2, t->dt);
    fwi_est est;
    assert_int_equal(fwi_est_init(&est, &es), FWI_OK);
    fwi_excite_gen gen;
    assert_int_equal(fwi_excite_gen_init(&gen, &e, t->dt), FWI_OK);
    int moving = 0;
    for (size_t k = 0; k < st.size(); ++k) {
        const gtmsg_rig_state_t &s = st[k];
        assert_int_equal(s.active_seq, e.seq);
        assert_int_equal(s.n_enc, 2);
        if (k) assert_int_equal(s.tick, st[k - 1].tick + 1);
        // the state is fwi_est of the streamed counts, bit for bit
        double x[4];
        if (k == 0) {
            const double v0[2] = {0, 0};
            fwi_est_reset(&est, s.enc, v0);
            x[0] = fwi_est_angle(&es, 0, s.enc[0]);
            x[1] = fwi_est_angle(&es, 1, s.enc[1]);
            x[2] = x[3] = 0;
        } else {
            fwi_est_update(&est, s.enc, fwi_qube_tach_counts_per_s((uint32_t)s.tach), x);
        }
        for (int i = 0; i < 4; ++i) assert_true(x[i] == s.x[i]);
        moving += (uint32_t)s.tach != FWI_QUBE_TACH_PERIOD;
        if (k + 1 < st.size()) {
            assert_int_equal(s.mode, FWI_MODE_EXCITING);
            double ex;
            fwi_excite_gen_next(&gen, &ex);
            double kx = 0;
            for (int j = 0; j < 4; ++j) kx += K[j] * s.x[j];
            assert_true(s.u[0] == sat(ex - kx, -10, 10));
            assert_true(std::fabs(s.x[1]) <= e.x_limit[1]);
        } else {
            assert_int_equal(s.mode, FWI_MODE_IDLE);
            assert_true(s.u[0] == 0.0);
        }
    }
    assert_true(moving > 250);  // the tachometer word saw the arm move
    std::printf("# furuta closed-loop white 1 V: %zu ticks streamed, tach running on %d\n",
                st.size(), moving);
    sim_rig_destroy(r);
}

static void test_open_loop_pendulum_excitation_stops_at_its_limit_and_zeroes_the_input(void **) {
    host h;
    sim_rig *r = make_rig("furuta", &h);
    gtmsg_excite_t e;
    sim_rig_excite_fill(r, &e);
    e.experiment_id = 5;
    e.signal = FWI_EXCITE_WHITE;
    e.amplitude[0] = 3.0;  // the sim's random-input experiment: falls from upright
    e.seed = 2;
    e.duration = 2500;
    e.x_limit[1] = 30 * M_PI / 180;
    gtmsg_report_t rep;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_excite(r, &e, 1, &rep, detail), GT_OK);
    assert_int_equal(rep.abort_reason, FWI_REASON_STATE_LIMIT);
    assert_true(rep.steps > 10 && rep.steps < 2500);
    auto st = h.experiment(5);
    assert_int_equal((int)st.size(), rep.steps + 1);
    const gtmsg_rig_state_t &end = st.back();
    assert_true(std::fabs(end.x[1]) > e.x_limit[1]);
    assert_true(end.u[0] == 0.0);
    assert_true(end.x[1] == rep.x_final[1]);
    // the next tick the plant gets 0 V
    assert_int_equal(sim_rig_tick(r), GT_OK);
    double ua[1];
    sim_plant_applied_input(sim_rig_plant(r), ua);
    assert_true(ua[0] == 0.0);
    std::printf("# furuta open-loop white 3 V: stopped at |alpha| = %.1f deg after %d ticks\n",
                std::fabs(end.x[1]) * 180 / M_PI, rep.steps);
    sim_rig_destroy(r);
}

static void test_disk_prbs_over_the_transport_runs_once_for_a_repeated_seq(void **) {
    host h;
    sim_rig *r = make_rig("disk", &h);
    gtmsg_excite_t e;
    sim_rig_excite_fill(r, &e);
    e.seq = 4;
    e.experiment_id = 40;
    e.signal = FWI_EXCITE_PRBS;
    e.amplitude[0] = 3.0;
    e.hold_ticks = 2;
    e.duration = 200;
    e.has_gain = 1;  // dithering around the LQR keeps the free-spinning disk inside its limits
    for (int j = 0; j < 2; ++j) e.K[0][j] = sim_rig_nominal_K(r)[j];
    h.push(FWI_MSG_EXCITE, e);
    h.push(FWI_MSG_EXCITE, e);  // a host retransmission in the same tick
    for (int k = 0; k < 250; ++k) assert_int_equal(sim_rig_tick(r), GT_OK);
    h.push(FWI_MSG_EXCITE, e);  // and one after the report
    for (int k = 0; k < 5; ++k) assert_int_equal(sim_rig_tick(r), GT_OK);
    auto acks = h.all<gtmsg_ack_t>(FWI_MSG_ACK);
    auto reps = h.all<gtmsg_report_t>(FWI_MSG_REPORT);
    assert_int_equal((int)acks.size(), 3);
    for (auto &a : acks) assert_true(a.accepted && a.seq == 4 && a.episode_id == 40);
    assert_int_equal((int)reps.size(), 2);  // the report, and its stored copy for the late duplicate
    assert_memory_equal(&reps[0], &reps[1], sizeof reps[0]);
    assert_int_equal(reps[0].abort_reason, FWI_REASON_NONE);
    assert_int_equal(reps[0].steps, 200);
    auto st = h.experiment(40);
    double prev = 0;
    assert_int_equal((int)st.size(), 201);
    fwi_excite_gen gen;
    assert_int_equal(fwi_excite_gen_init(&gen, &e, sim_rig_task(r)->dt), FWI_OK);
    for (size_t k = 0; k + 1 < st.size(); ++k) {
        double ex;
        fwi_excite_gen_next(&gen, &ex);
        assert_true(std::fabs(ex) == 3.0);
        if (k % 2 == 1) assert_true(ex == prev);  // each PRBS bit held 2 ticks
        prev = ex;
        const double *K = sim_rig_nominal_K(r);
        assert_true(st[k].u[0] == sat(ex - (K[0] * st[k].x[0] + K[1] * st[k].x[1]), -10, 10));
        assert_int_equal(st[k].n_enc, 1);
    }
    sim_rig_destroy(r);
}

static void test_an_experiment_the_rig_would_refuse_is_named(void **) {
    sim_rig *r = make_rig("disk", nullptr);
    gtmsg_excite_t e;
    sim_rig_excite_fill(r, &e);
    e.amplitude[0] = 50.0;  // above the ±10 V input range
    e.duration = 10;
    gtmsg_report_t rep;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_excite(r, &e, 1, &rep, detail), GT_E_INVALID_ARG);
    assert_non_null(std::strstr(detail, "amplitude"));
    sim_rig_destroy(r);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_furuta_excitation_streams_every_tick_with_the_counts_behind_the_state),
        cmocka_unit_test(test_open_loop_pendulum_excitation_stops_at_its_limit_and_zeroes_the_input),
        cmocka_unit_test(test_disk_prbs_over_the_transport_runs_once_for_a_repeated_seq),
        cmocka_unit_test(test_an_experiment_the_rig_would_refuse_is_named),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
