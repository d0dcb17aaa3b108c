// sim_record's rig experiment (SIM_RECORD_RIG_EXCITE): the excitation episodes a rig runs, as
// the log gaintuned records — the Furuta's five closed-loop runs within 5.7 s, every tick
// streamed with its experiment id, acks and reports, the same seed the same log, plants
// without a rig experiment refused.
#include <lcm/eventlog.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

extern "C" {
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
}
#include "fwi_proto.h"
#include "sim_record.h"
#include "sim_task.h"

namespace {
std::string tmp_path(const char *tag) {
    return "/tmp/sim_record_rig_test_" + std::to_string(getpid()) + "_" + tag + ".lcm";
}

struct rig_log {
    std::vector<gtmsg_rig_state_t> states;
    int acks = 0, reports = 0, others = 0;
    std::vector<std::string> raw;  // every event's channel and data, for comparison
};

rig_log read_log(const std::string &path) {
    rig_log out;
    lcm_eventlog_t *log = lcm_eventlog_create(path.c_str(), "r");
    assert_non_null(log);
    while (lcm_eventlog_event_t *ev = lcm_eventlog_read_next_event(log)) {
        out.raw.push_back(std::string(ev->channel) + "|" + std::string((const char *)ev->data, (size_t)ev->datalen));
        const int type = fwi_type_of_channel(ev->channel);
        if (type == FWI_MSG_RIG_STATE) {
            gtmsg_rig_state_t s;
            assert_int_equal(fwi_msg_decode(FWI_MSG_RIG_STATE, (const uint8_t *)ev->data, (size_t)ev->datalen, &s), FWI_OK);
            out.states.push_back(s);
        } else if (type == FWI_MSG_ACK) {
            out.acks++;
        } else if (type == FWI_MSG_REPORT) {
            out.reports++;
        } else {
            out.others++;
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    return out;
}

rig_log record(const char *system, uint64_t seed, sim_record_info *info, const char *tag) {
    const std::string path = tmp_path(tag);
    sim_record_settings s;
    sim_record_settings_default(&s);
    s.experiment = SIM_RECORD_RIG_EXCITE;
    s.seed = seed;
    char detail[160] = "";
    gt_status st = sim_record(system, path.c_str(), &s, info, detail);
    if (st != GT_OK) print_error("sim_record: %s\n", detail);
    assert_int_equal(st, GT_OK);
    rig_log l = read_log(path);
    unlink(path.c_str());
    return l;
}
}  // namespace

static void test_furuta_rig_experiment_is_five_closed_loop_runs_within_5_7_s(void **) {
    sim_record_info info;
    rig_log l = record("furuta", 4, &info, "f");
    sim_task t;
    assert_int_equal(sim_task_get("furuta", &t), GT_OK);
    assert_int_equal(info.runs, 5);
    assert_true(info.seconds <= 5.7 + 1e-9 && info.seconds > 5.6);
    assert_int_equal(l.acks, 5);
    assert_int_equal(l.reports, 5);
    assert_int_equal(l.others, 0);
    assert_int_equal((int)info.events, (int)l.states.size());
    // every run streams its ticks under its experiment id, in order; the pendulum stays up
    int per_run[6] = {0};
    double amax = 0;
    for (const gtmsg_rig_state_t &s : l.states) {
        assert_true(s.experiment_id >= 1 && s.experiment_id <= 5);
        per_run[s.experiment_id]++;
        assert_int_equal(s.n_enc, 2);
        amax = std::fmax(amax, std::fabs(s.x[1]));
    }
    for (int r = 1; r <= 5; ++r) assert_true((per_run[r] - 1) * t.dt <= 5.7 / 5 + 1e-9 && per_run[r] > 280);
    assert_true(amax > 2 * M_PI / 2048 * 10 && amax < t.x_max[1]);  // excited well beyond counts
}

static void test_disk_rig_experiment_is_one_5_s_run(void **) {
    sim_record_info info;
    rig_log l = record("disk", 4, &info, "d");
    assert_int_equal(info.runs, 1);
    assert_true(std::fabs(info.seconds - 5.0) < 1e-9);
    assert_int_equal(l.reports, 1);
}

static void test_the_same_seed_writes_the_same_rig_log_and_another_seed_another(void **) {
    sim_record_info info;
    rig_log a = record("furuta", 9, &info, "a"), b = record("furuta", 9, &info, "b"),
            c = record("furuta", 10, &info, "c");
    assert_true(a.raw == b.raw);
    assert_false(a.raw == c.raw);
}

static void test_a_plant_without_a_rig_experiment_is_refused_by_name(void **) {
    sim_record_settings s;
    sim_record_settings_default(&s);
    s.experiment = SIM_RECORD_RIG_EXCITE;
    char detail[160] = "";
    const std::string path = tmp_path("cp");
    assert_int_equal(sim_record("cartpole", path.c_str(), &s, nullptr, detail), GT_E_INVALID_ARG);
    assert_non_null(std::strstr(detail, "cartpole has no rig experiment"));
    unlink(path.c_str());
    s.experiment = (sim_record_experiment)7;
    assert_int_equal(sim_record("furuta", path.c_str(), &s, nullptr, detail), GT_E_INVALID_ARG);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_furuta_rig_experiment_is_five_closed_loop_runs_within_5_7_s),
        cmocka_unit_test(test_disk_rig_experiment_is_one_5_s_run),
        cmocka_unit_test(test_the_same_seed_writes_the_same_rig_log_and_another_seed_another),
        cmocka_unit_test(test_a_plant_without_a_rig_experiment_is_refused_by_name),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
