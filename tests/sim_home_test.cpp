// Physical homing (fwi_home through fwi_ctrl) on the ODE Qube plants, measured through the
// Qube's SPI frame and fwi_est as on the rig: the Furuta pendulum swings up from hanging, is
// caught, driven to x0 and held between episodes; the disk homes by position; a swing-up that
// cannot reach upright times out with its own reason; nothing allocates after create.
#include <cmath>
#include <cstring>
#include <vector>

extern "C" {
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
#include "alloc_count.h"
}
#include "fwi_proto.h"
#include "sim_rig.h"

namespace {
// The rig_state stream of the in-process episodes (sim_rig forwards every message it sends).
struct stream {
    std::vector<gtmsg_rig_state_t> states;
    bool record = true;
};

int on_msg(void *user, uint8_t type, const uint8_t *payload, size_t len) {
    stream *s = static_cast<stream *>(user);
    if (!s->record || type != FWI_MSG_RIG_STATE) return 0;
    gtmsg_rig_state_t st;
    if (fwi_msg_decode(FWI_MSG_RIG_STATE, payload, len, &st) == FWI_OK) s->states.push_back(st);
    return 0;
}

sim_rig *make_rig(const char *system, const sim_rig_settings &s, stream *out) {
    sim_rig_transport tr = {on_msg, nullptr, out};
    sim_rig *r = nullptr;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    const gt_status st = sim_rig_create(system, &s, out ? &tr : nullptr, &r, detail);
    if (st != GT_OK) print_error("sim_rig_create: %s\n", detail);
    assert_int_equal(st, GT_OK);
    return r;
}

sim_rig_settings physical(uint64_t seed) {
    sim_rig_settings s;
    sim_rig_settings_default(&s);
    s.homing = SIM_RIG_HOMING_PHYSICAL;
    s.seed = seed;
    return s;
}

double wrap(double a) { return a - 2 * M_PI * std::floor((a + M_PI) / (2 * M_PI)); }

// The first tick of the last episode in the stream (mode RUNNING) and the homing before it.
const gtmsg_rig_state_t *first_running(const stream &s) {
    for (const auto &st : s.states)
        if (st.mode == FWI_MODE_RUNNING) return &st;
    return nullptr;
}

void true_state(sim_rig *r, double *x) { sim_plant_state(sim_rig_plant(r), x); }
}  // namespace

static void test_furuta_swings_up_from_hanging_then_runs_the_episode_from_x0(void **) {
    stream s;
    sim_rig *r = make_rig("furuta", physical(1), &s);
    const sim_task *t = sim_rig_task(r);
    double x[4];
    true_state(r, x);
    assert_true(std::fabs(std::fabs(wrap(x[1])) - M_PI) < 1e-9);  // hanging, at rest
    assert_true(x[0] == 0 && x[2] == 0 && x[3] == 0);
    sim_episode_result res;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 11, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_NONE);
    assert_int_equal(res.steps, t->horizon);
    const fwi_home_stats *h = fwi_ctrl_home_stats(sim_rig_ctrl(r));
    assert_int_equal(h->n_swingups, 1);
    assert_int_equal(h->n_homed, 1);
    // the swing-up used more than the episode's ±10 V, within its own ±15 V
    assert_true(h->last_peak_u > t->u_max[0] && h->last_peak_u <= 15.0);
    assert_true(h->last_homing_us > 0 && h->last_homing_us < 10000000u);
    // the stream: homing starts hanging (the measured α through the encoder), the episode
    // starts at x0 within the homing tolerance (2°, 0.5 rad/s), and no tick teleports
    assert_true(s.states.size() > (size_t)t->horizon);
    assert_int_equal(s.states.front().mode, FWI_MODE_HOMING);
    assert_true(std::fabs(s.states.front().x[1]) > 3.1);
    const gtmsg_rig_state_t *first = first_running(s);
    assert_non_null(first);
    for (int i = 0; i < 2; ++i) assert_true(std::fabs(first->x[i] - t->x0[i]) <= 2 * M_PI / 180);
    for (int i = 2; i < 4; ++i) assert_true(std::fabs(first->x[i] - t->x0[i]) <= 0.5);
    for (size_t k = 1; k < s.states.size(); ++k)
        assert_true(std::fabs(wrap(s.states[k].x[0] - s.states[k - 1].x[0])) < 0.2);
    sim_rig_destroy(r);
}

static void test_hold_keeps_the_pendulum_up_between_episodes(void **) {
    stream s;
    sim_rig *r = make_rig("furuta", physical(2), &s);
    const sim_task *t = sim_rig_task(r);
    sim_episode_result res;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 21, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_NONE);
    // 3 s idle: balanced about x0 (the arm ramped there), never falling
    s.states.clear();
    for (int k = 0; k < 750; ++k) assert_int_equal(sim_rig_tick(r), GT_OK);
    double worst = 0, moved = 0;
    for (const auto &st : s.states) {
        assert_int_equal(st.mode, FWI_MODE_IDLE);
        worst = std::fmax(worst, std::fabs(st.x[1]));
        moved = std::fmax(moved, std::fabs(st.u[0]));
    }
    assert_true(worst < 5 * M_PI / 180);
    assert_true(moved > 0);  // the hold acts (u = 0 would drop it)
    double x[4];
    true_state(r, x);
    assert_true(std::fabs(x[0] - t->x0[0]) < 3 * M_PI / 180);
    // the next episode needs no swing-up
    s.states.clear();
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 22, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_NONE);
    const fwi_home_stats *h = fwi_ctrl_home_stats(sim_rig_ctrl(r));
    assert_int_equal(h->n_swingups, 1);
    assert_int_equal(h->n_falls, 0);
    assert_int_equal(h->n_homed, 2);
    assert_true(h->last_peak_u <= t->u_max[0]);  // balanced all along, never swinging
    sim_rig_destroy(r);
}

static void test_without_hold_it_falls_and_the_next_homing_swings_up_again(void **) {
    sim_rig_settings set = physical(3);
    set.hold = 0;
    sim_rig *r = make_rig("furuta", set, nullptr);
    sim_episode_result res;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 31, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_NONE);
    for (int k = 0; k < 750; ++k) assert_int_equal(sim_rig_tick(r), GT_OK);  // u = 0 for 3 s
    double x[4];
    true_state(r, x);
    assert_true(std::fabs(wrap(x[1])) > M_PI / 2);  // it fell
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 32, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_NONE);
    const fwi_home_stats *h = fwi_ctrl_home_stats(sim_rig_ctrl(r));
    assert_int_equal(h->n_swingups, 2);
    assert_int_equal(h->n_homed, 2);
    sim_rig_destroy(r);
}

static void test_a_fall_while_holding_is_counted_and_swung_up_again(void **) {
    stream s;
    sim_rig *r = make_rig("furuta", physical(4), &s);
    sim_episode_result res;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 41, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_NONE);
    // a shove while holding: the pendulum at 60° and falling, beyond what the hold catches
    double x[4];
    true_state(r, x);
    x[1] = 60 * M_PI / 180;
    x[3] = 5.0;
    assert_int_equal(sim_plant_reset(sim_rig_plant(r), x), GT_OK);
    s.states.clear();
    for (int k = 0; k < 500; ++k) assert_int_equal(sim_rig_tick(r), GT_OK);
    assert_true(std::fabs(s.states.back().u[0]) == 0.0);  // fallen: the hold lets go
    const fwi_home_stats *h = fwi_ctrl_home_stats(sim_rig_ctrl(r));
    assert_int_equal(h->n_falls, 1);
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 42, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_NONE);
    assert_int_equal(h->n_swingups, 2);
    assert_int_equal(h->n_homed, 2);
    sim_rig_destroy(r);
}

static void test_an_excitation_experiment_homes_physically_too(void **) {
    stream s;
    sim_rig *r = make_rig("furuta", physical(9), &s);
    gtmsg_excite_t e;
    sim_rig_excite_fill(r, &e);
    e.experiment_id = 91;
    e.signal = FWI_EXCITE_WHITE;
    e.amplitude[0] = 1.0;
    e.seed = 5;
    e.duration = 500;  // 2 s at 250 Hz, closed loop with the nominal gain
    e.has_gain = 1;
    const double *K = sim_rig_nominal_K(r);
    for (int j = 0; j < 4; ++j) e.K[0][j] = K[j];
    e.x0[0] = sim_rig_task(r)->x0[0];
    gtmsg_report_t rep;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_excite(r, &e, 92, &rep, detail), GT_OK);
    assert_int_equal(rep.abort_reason, FWI_REASON_NONE);
    assert_int_equal(rep.steps, 500);
    assert_true(rep.homing_ticks > 0);
    assert_int_equal(fwi_ctrl_home_stats(sim_rig_ctrl(r))->n_swingups, 1);
    // the stream: homing ticks (from hanging) carry the experiment id, then EXCITING
    assert_int_equal(s.states.front().mode, FWI_MODE_HOMING);
    assert_true(s.states.front().experiment_id == 91);
    assert_true(std::fabs(s.states.front().x[1]) > 3.1);
    int exciting = 0;
    for (const auto &st : s.states) exciting += st.mode == FWI_MODE_EXCITING;
    assert_int_equal(exciting, 500);
    sim_rig_destroy(r);
}

static void test_disk_homes_by_position_loop(void **) {
    stream s;
    sim_rig *r = make_rig("disk", physical(5), &s);
    const sim_task *t = sim_rig_task(r);
    double x[2];
    true_state(r, x);
    assert_true(x[0] == 0 && x[1] == 0);  // at rest at 0, x0 is 90° away
    sim_episode_result res;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 51, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_NONE);
    assert_int_equal(res.steps, t->horizon);
    const fwi_home_stats *h = fwi_ctrl_home_stats(sim_rig_ctrl(r));
    assert_int_equal(h->n_swingups, 0);
    assert_int_equal(h->n_homed, 1);
    assert_true(h->last_peak_u <= t->u_max[0]);  // the safe gain within the episode's limits
    const gtmsg_rig_state_t *first = first_running(s);
    assert_non_null(first);
    assert_true(first != &s.states.front());  // there were homing ticks
    assert_true(std::fabs(first->x[0] - t->x0[0]) <= 0.05);
    assert_true(std::fabs(first->x[1]) <= 0.5);
    sim_rig_destroy(r);
}

static void test_a_swing_up_that_cannot_reach_upright_times_out_with_its_reason(void **) {
    sim_rig_settings set = physical(6);
    set.swing_u_max = 2.0;           // far too little for this pendulum
    set.homing_timeout_us = 3000000; // 3 s
    sim_rig *r = make_rig("furuta", set, nullptr);
    sim_episode_result res;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_episode(r, sim_rig_nominal_K(r), 61, &res, detail), GT_OK);
    assert_int_equal(res.abort_reason, FWI_REASON_HOMING_TIMEOUT);
    assert_int_equal(res.steps, 0);
    assert_string_equal(fwi_reason_str(res.abort_reason), "homing timed out");
    const fwi_home_stats *h = fwi_ctrl_home_stats(sim_rig_ctrl(r));
    assert_int_equal(h->n_swingups, 1);
    assert_int_equal(h->n_homed, 0);
    assert_true(h->last_peak_u == 2.0);
    // after a failed homing nothing is held: the output is zero
    double x[4];
    true_state(r, x);
    assert_int_equal(sim_rig_tick(r), GT_OK);
    double u[1];
    sim_plant_applied_input(sim_rig_plant(r), u);
    assert_true(u[0] == 0.0);
    sim_rig_destroy(r);
}

static void test_physical_homing_is_refused_for_a_plant_without_a_modelled_start(void **) {
    sim_rig_settings set = physical(7);
    sim_rig *r = nullptr;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    assert_int_equal(sim_rig_create("cartpole", &set, nullptr, &r, detail), GT_E_INVALID_ARG);
    assert_null(r);
    assert_non_null(std::strstr(detail, "physical homing"));
    set.arm_ramp = 0;
    assert_int_equal(sim_rig_create("furuta", &set, nullptr, &r, detail), GT_E_INVALID_ARG);
    assert_non_null(std::strstr(detail, "arm_ramp"));
}

static void test_homing_and_hold_allocate_nothing(void **) {
#if COUNT_ALLOCS
    sim_rig *r = make_rig("furuta", physical(8), nullptr);
    sim_episode_result res;
    char detail[SIM_RIG_DETAIL_CAP] = "";
    g_allocs = 0;
    g_counting = 1;
    const gt_status a = sim_rig_episode(r, sim_rig_nominal_K(r), 81, &res, detail);
    gt_status c = GT_OK;
    for (int k = 0; k < 250; ++k) if (sim_rig_tick(r) != GT_OK) c = GT_E_STATE;
    const gt_status b = sim_rig_episode(r, sim_rig_nominal_K(r), 82, &res, detail);
    g_counting = 0;
    assert_int_equal(a, GT_OK);
    assert_int_equal(b, GT_OK);
    assert_int_equal(c, GT_OK);
    assert_int_equal(fwi_ctrl_home_stats(sim_rig_ctrl(r))->n_homed, 2);
    assert_int_equal(g_allocs, 0);
    sim_rig_destroy(r);
#else
    skip();
#endif
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_furuta_swings_up_from_hanging_then_runs_the_episode_from_x0),
        cmocka_unit_test(test_hold_keeps_the_pendulum_up_between_episodes),
        cmocka_unit_test(test_without_hold_it_falls_and_the_next_homing_swings_up_again),
        cmocka_unit_test(test_a_fall_while_holding_is_counted_and_swung_up_again),
        cmocka_unit_test(test_an_excitation_experiment_homes_physically_too),
        cmocka_unit_test(test_disk_homes_by_position_loop),
        cmocka_unit_test(test_a_swing_up_that_cannot_reach_upright_times_out_with_its_reason),
        cmocka_unit_test(test_physical_homing_is_refused_for_a_plant_without_a_modelled_start),
        cmocka_unit_test(test_homing_and_hold_allocate_nothing),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
