// sim_record: the random-input experiments as LCM logs of rig_state_t — format, run boundaries,
// stopping rules, reproducibility, and that the logged (x, u) pairs are the plant's dynamics.
#include <lcm/eventlog.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>
// Eigen's QR trips gcc 12's -Wmaybe-uninitialized at instantiation.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>

extern "C" {
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
}
#include "fwi_proto.h"
#include "fwi_est.h"
#include "sim_record.h"
#include "sim_task.h"

namespace {
std::string tmp_path(const char *tag) {
    return "/tmp/sim_record_test_" + std::to_string(getpid()) + "_" + tag + ".lcm";
}

std::vector<gtmsg_rig_state_t> read_log(const std::string &path) {
    std::vector<gtmsg_rig_state_t> out;
    lcm_eventlog_t *log = lcm_eventlog_create(path.c_str(), "r");
    assert_non_null(log);
    int64_t num = 0, last_ts = -1;
    while (lcm_eventlog_event_t *ev = lcm_eventlog_read_next_event(log)) {
        assert_string_equal(ev->channel, "GT_RIG_STATE");
        assert_true(ev->eventnum == num++);
        assert_true(ev->timestamp >= last_ts);
        last_ts = ev->timestamp;
        gtmsg_rig_state_t s;
        assert_int_equal(fwi_msg_decode(FWI_MSG_RIG_STATE, (const uint8_t *)ev->data,
                                        (size_t)ev->datalen, &s), FWI_OK);
        out.push_back(s);
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    return out;
}

std::vector<gtmsg_rig_state_t> record(const char *system, uint64_t seed, int quantize = 1,
                                      sim_record_info *info_out = nullptr) {
    const std::string path = tmp_path(system);
    sim_record_settings s;
    sim_record_settings_default(&s);
    s.seed = seed;
    s.quantize = quantize;
    sim_record_info info;
    char detail[160] = "";
    assert_int_equal(sim_record(system, path.c_str(), &s, &info, detail), GT_OK);
    auto v = read_log(path);
    assert_int_equal((int64_t)v.size(), info.events);
    if (info_out) *info_out = info;
    unlink(path.c_str());
    return v;
}

// Runs split on active_seq; ticks restart at 0 and count up by one.
std::vector<std::vector<gtmsg_rig_state_t>> runs_of(const std::vector<gtmsg_rig_state_t> &v) {
    std::vector<std::vector<gtmsg_rig_state_t>> runs;
    for (auto &s : v) {
        if (runs.empty() || s.active_seq != runs.back().back().active_seq) {
            assert_int_equal(s.active_seq, (int64_t)runs.size() + 1);
            assert_int_equal(s.tick, 0);
            runs.emplace_back();
        } else {
            assert_int_equal(s.tick, runs.back().back().tick + 1);
        }
        assert_int_equal(s.mode, FWI_MODE_RUNNING);
        runs.back().push_back(s);
    }
    return runs;
}

void check_falling_runs(const char *system, double u_lim) {
    sim_record_info info;
    auto v = record(system, 4, 1, &info);
    auto runs = runs_of(v);
    assert_int_equal((int)runs.size(), 5);
    assert_int_equal(info.runs, 5);
    for (auto &r : runs) {
        const double limit = 30 * M_PI / 180;
        for (size_t k = 0; k + 1 < r.size(); ++k) {
            assert_true(std::fabs(r[k].x[1]) <= limit);
            assert_true(std::fabs(r[k].u[0]) <= u_lim);
            assert_int_equal(r[k].n_x, 4);
            assert_int_equal(r[k].n_u, 1);
        }
        // the Qube's raw counts behind the angles are in the log; the cart-pole has none
        fwi_est_settings es;
        fwi_est_settings_qube(&es, 2, 0.004);
        for (auto &s : r) {
            if (std::strcmp(system, "furuta")) {
                assert_int_equal(s.n_enc, 0);
                continue;
            }
            assert_int_equal(s.n_enc, 2);
            assert_true(s.x[0] == fwi_est_angle(&es, 0, s.enc[0]));
            assert_true(s.x[1] == fwi_est_angle(&es, 1, s.enc[1]));
        }
        assert_true(std::fabs(r.back().x[1]) > limit);
        assert_true(r.back().u[0] == 0.0);
        assert_true(r.size() > 10);  // the pendulum does not leave ±30° at once
        // Upright and at rest; the cart-pole's cart starts anywhere in [−1, 1] m at [−1, 1] m/s
        // (sim/README.md "Recorded experiments").
        const bool cp = !std::strcmp(system, "cartpole");
        for (int i = 0; i < 4; ++i) {
            if (cp && (i == 0 || i == 2)) assert_true(std::fabs(r.front().x[i]) <= 1.0);
            else assert_true(r.front().x[i] == 0.0);
        }
    }
    std::printf("# %s: 5 runs, %zu events, run lengths %zu %zu %zu %zu %zu ticks\n", system,
                v.size(), runs[0].size(), runs[1].size(), runs[2].size(), runs[3].size(),
                runs[4].size());
}
}  // namespace

static void test_furuta_log_has_five_runs_from_upright_until_30_degrees(void **) {
    check_falling_runs("furuta", 10.0);
}

static void test_cartpole_log_has_five_runs_from_upright_until_30_degrees(void **) {
    check_falling_runs("cartpole", 30.0);
}

static void test_disk_log_is_5_s_of_random_input(void **) {
    auto v = record("disk", 1);
    auto runs = runs_of(v);
    assert_int_equal((int)runs.size(), 1);
    assert_int_equal((int)v.size(), 501);
    assert_true(v.back().t_us == 5000000);
    double su = 0;
    for (size_t k = 0; k + 1 < v.size(); ++k) su += v[k].u[0] * v[k].u[0];
    assert_true(std::sqrt(su / 500) > 2.0);  // really excited
}

static void test_quadcopter_log_flies_50_s_through_waypoints(void **) {
    auto v = record("quadcopter", 2);
    assert_int_equal((int)runs_of(v).size(), 1);
    assert_int_equal((int)v.size(), 5001);
    double reach = 0;
    for (auto &s : v) {
        for (int i = 0; i < 3; ++i) assert_true(std::fabs(s.x[i]) < 1.2);  // tracks [-1, 1]^3
        assert_true(std::fabs(s.x[6]) < 0.5 && std::fabs(s.x[7]) < 0.5);  // near hover
        reach = std::fmax(reach, std::fabs(s.x[0]));
        assert_int_equal(s.n_x, 12);
        assert_int_equal(s.n_u, 4);
    }
    assert_true(reach > 0.2);  // it really moves between waypoints
}

// Least squares x_{t+1} = A x_t + B u_t over the disk log (true state logged, process noise on)
// recovers the ODE model's FD linearisation: the log pairs the right x with the right u.
static void test_disk_log_identifies_the_linearised_model(void **) {
    auto v = record("disk", 3, 0);
    const int n = (int)v.size() - 1;
    Eigen::MatrixXd Z(n, 3), Y(n, 2);
    for (int k = 0; k < n; ++k) {
        Z(k, 0) = v[k].x[0], Z(k, 1) = v[k].x[1], Z(k, 2) = v[k].u[0];
        Y(k, 0) = v[k + 1].x[0], Y(k, 1) = v[k + 1].x[1];
    }
    Eigen::MatrixXd W = Z.colPivHouseholderQr().solve(Y);  // 3×2: [A B]ᵀ
    sim_task t;
    assert_int_equal(sim_task_get("disk", &t), GT_OK);
    sim_plant *p = nullptr;
    assert_int_equal(sim_task_make_plant(&t, nullptr, &p), GT_OK);
    double A[4], B[2];
    assert_int_equal(sim_task_linearize(&t, p, A, B), GT_OK);
    sim_plant_destroy(p);
    std::printf("# disk LS: A22 %.5f (FD %.5f), B2 %.5f (FD %.5f)\n", W(1, 1), A[3], W(2, 1), B[1]);
    assert_true(std::fabs(W(1, 1) - A[3]) < 0.01 * std::fabs(A[3]));
    assert_true(std::fabs(W(2, 1) - B[1]) < 0.01 * std::fabs(B[1]));
    assert_true(std::fabs(W(2, 0) - B[0]) < 0.02 * std::fabs(B[0]));
}

// The cart-pole log must separate the cart's columns from the pole's: least squares on the
// (x_t, u_t) → x_{t+1} pairs of each log recovers the z and ż columns of the FD model's A
// (true: [1, 0, 0, 0] and [dt, 0, 1, 0] plus O(dt²)) within 0.01. Five falls from z = ż = 0
// (the old experiment) missed by 0.04–0.5 (sim/README.md).
static void test_cartpole_log_identifies_the_cart_columns(void **) {
    sim_task t;
    assert_int_equal(sim_task_get("cartpole", &t), GT_OK);
    sim_plant *p = nullptr;
    assert_int_equal(sim_task_make_plant(&t, nullptr, &p), GT_OK);
    double A[16], B[4];
    assert_int_equal(sim_task_linearize(&t, p, A, B), GT_OK);
    sim_plant_destroy(p);
    for (uint64_t seed = 1; seed <= 5; ++seed) {
        auto v = record("cartpole", seed);
        std::vector<std::pair<size_t, size_t>> pairs;
        for (size_t k = 0; k + 1 < v.size(); ++k)
            if (v[k].active_seq == v[k + 1].active_seq) pairs.push_back({k, k + 1});
        const int n = (int)pairs.size();
        Eigen::MatrixXd Z(n, 5), Y(n, 4);
        for (int r = 0; r < n; ++r) {
            for (int i = 0; i < 4; ++i) Z(r, i) = v[pairs[r].first].x[i], Y(r, i) = v[pairs[r].second].x[i];
            Z(r, 4) = v[pairs[r].first].u[0];
        }
        Eigen::MatrixXd W = Z.colPivHouseholderQr().solve(Y);  // 5×4: [A B]ᵀ
        double e = 0;
        for (int i = 0; i < 4; ++i)
            for (int c : {0, 2}) e = std::fmax(e, std::fabs(W(c, i) - A[i * 4 + c]));
        std::printf("# cartpole seed %d: %d pairs, max |A_LS - A_FD| in the z, zdot columns %.2g\n",
                    (int)seed, n, e);
        assert_true(e < 0.01);
    }
}

static void test_the_same_seed_writes_the_same_log(void **) {
    auto a = record("cartpole", 11), b = record("cartpole", 11), c = record("cartpole", 12);
    assert_int_equal(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) assert_memory_equal(a[i].x, b[i].x, sizeof a[i].x);
    bool differ = a.size() != c.size();
    for (size_t i = 0; !differ && i < a.size(); ++i) differ = std::memcmp(a[i].x, c[i].x, sizeof a[i].x) != 0;
    assert_true(differ);
}

static void test_unwritable_log_path_is_an_io_error_naming_it(void **) {
    char detail[160] = "";
    assert_int_equal(sim_record("disk", "/nonexistent-dir/x.lcm", nullptr, nullptr, detail), GT_E_IO);
    assert_non_null(std::strstr(detail, "/nonexistent-dir/x.lcm"));
    assert_int_equal(sim_record("hovercraft", "/tmp/x.lcm", nullptr, nullptr, detail), GT_E_INVALID_ARG);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_furuta_log_has_five_runs_from_upright_until_30_degrees),
        cmocka_unit_test(test_cartpole_log_has_five_runs_from_upright_until_30_degrees),
        cmocka_unit_test(test_cartpole_log_identifies_the_cart_columns),
        cmocka_unit_test(test_disk_log_is_5_s_of_random_input),
        cmocka_unit_test(test_quadcopter_log_flies_50_s_through_waypoints),
        cmocka_unit_test(test_disk_log_identifies_the_linearised_model),
        cmocka_unit_test(test_the_same_seed_writes_the_same_log),
        cmocka_unit_test(test_unwritable_log_path_is_an_io_error_naming_it),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
