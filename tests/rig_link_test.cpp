// gaintune-rig --device sim:PLANT: the real binary serves as a rig on a link (LCM UDP multicast on loopback,
// ttl=0, on a port of its own so parallel tests of other modules do not cross-talk): gains in,
// ack, rig state and report out, with the cost an in-process rig computes for the same gains
// (same seed, same sequence number).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

extern "C" {
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
}
#include "fwi_proto.h"
#include "link/link.h"
#include "sim_rig.h"

namespace {
std::string g_bin;  // path of gaintune-rig, next to the tests folder

pid_t g_child = -1;  // killed by the teardown too, since a failed assert skips destructors

struct child {
    std::string url;
    child(const char *system, int port_offset) {
        url = "lcm://udpm://239.255.76.67:" + std::to_string(17000 + (getpid() % 2000) * 2 + port_offset) +
              "?ttl=0";
        g_child = fork();
        if (g_child == 0) {
            const std::string dev = std::string("sim:") + system;
            execl(g_bin.c_str(), g_bin.c_str(), "--device", dev.c_str(), "--homing", "teleport", "--link", url.c_str(),
                  "--duration", "60", (char *)nullptr);
            _exit(127);
        }
        assert_true(g_child > 0);
        std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let it subscribe
    }
    int stop() {
        kill(g_child, SIGTERM);
        int status = 0;
        waitpid(g_child, &status, 0);
        g_child = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
};

int teardown(void **) {
    if (g_child > 0) {
        kill(g_child, SIGKILL);
        waitpid(g_child, nullptr, 0);
        g_child = -1;
    }
    return 0;
}

template <class T> void send(link_t *l, int type, const T &m) {
    uint8_t buf[FWI_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, &m, buf, sizeof buf);
    assert_true(n > 0);
    assert_int_equal(link_send(l, type, buf, (size_t)n), GT_OK);
}

gtmsg_gains_t nominal_gains(int64_t seq, const double **K_out = nullptr) {
    static sim_rig *r = nullptr;
    char detail[SIM_RIG_DETAIL_CAP];
    if (!r) assert_int_equal(sim_rig_create("furuta", nullptr, nullptr, &r, detail), GT_OK);
    const sim_task *t = sim_rig_task(r);
    gtmsg_gains_t g;
    std::memset(&g, 0, sizeof g);
    g.rig_id = 1;
    g.seq = seq;
    g.episode_id = 7;
    g.n_x = t->nx;
    g.n_u = t->nu;
    for (int j = 0; j < t->nx; ++j) g.K[0][j] = sim_rig_nominal_K(r)[j], g.x0[j] = t->x0[j];
    g.horizon = t->horizon;
    if (K_out) *K_out = sim_rig_nominal_K(r);
    return g;
}

// What an in-process rig with the default seed reports for these gains.
double expected_cost(const gtmsg_gains_t &g) {
    struct q {
        uint8_t payload[FWI_RIG_PAYLOAD_MAX];
        int len = 0;  // the pending gains' payload length, 0 once taken
        double cost = NAN;
    } io;
    io.len = fwi_msg_encode(FWI_MSG_GAINS, &g, io.payload, sizeof io.payload);
    assert_true(io.len > 0);
    sim_rig_transport tr;
    tr.user = &io;
    tr.send = [](void *u, uint8_t type, const uint8_t *payload, size_t len) {
        gtmsg_report_t rep;
        if (type == FWI_MSG_REPORT && fwi_msg_decode(type, payload, len, &rep) == FWI_OK)
            static_cast<q *>(u)->cost = rep.cost;
        return 0;
    };
    tr.poll = [](void *u, uint8_t *type, uint8_t *payload, size_t cap, size_t *len) {
        q *s = static_cast<q *>(u);
        if (s->len == 0) return 0;
        if ((size_t)s->len > cap) return -1;
        *type = FWI_MSG_GAINS;
        std::memcpy(payload, s->payload, (size_t)s->len);
        *len = (size_t)s->len;
        s->len = 0;
        return 1;
    };
    sim_rig *r = nullptr;
    char detail[SIM_RIG_DETAIL_CAP];
    assert_int_equal(sim_rig_create("furuta", nullptr, &tr, &r, detail), GT_OK);
    for (int k = 0; k < g.horizon + 5; ++k) assert_int_equal(sim_rig_tick(r), GT_OK);
    sim_rig_destroy(r);
    return io.cost;
}
}  // namespace

static void test_rig_on_a_link_acks_runs_and_reports(void **) {
    child c("furuta", 0);
    link_error err;
    link_t *l = link_open(c.url.c_str(), LINK_ROLE_HOST, &err);
    assert_non_null(l);
    gtmsg_host_heartbeat_t hb{};
    hb.rig_id = 1;
    const gtmsg_gains_t g = nominal_gains(5);
    bool got_ack = false, got_report = false, got_state = false;
    gtmsg_report_t rep;
    std::memset(&rep, 0, sizeof rep);
    auto t_end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    int sent = 0, reports = 0;
    while (!got_report && std::chrono::steady_clock::now() < t_end) {
        hb.seq++;
        send(l, FWI_MSG_HOST_HEARTBEAT, hb);
        // After the watchdog is live; resent (same seq) until reported: UDP may drop a message
        // (the rig's fast episode bursts its rig states), and a duplicate is re-answered with the
        // stored ack and report, never run twice (every report must be the same one).
        if (hb.seq >= 3 && !got_report) {
            send(l, FWI_MSG_GAINS, g);
            sent++;
        }
        link_msg m;
        auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
        while (std::chrono::steady_clock::now() < until) {
            int rc = link_recv(l, &m, 20);
            if (rc < 0) std::printf("# link: %s\n", link_last_error(l));
            assert_true(rc >= 0);
            if (rc == 0) continue;
            const int type = m.type;
            if (type == FWI_MSG_ACK) {
                gtmsg_ack_t a;
                assert_int_equal(fwi_msg_decode(type, m.payload, m.len, &a), FWI_OK);
                assert_int_equal(a.seq, 5);
                assert_true(a.accepted);
                got_ack = true;
            } else if (type == FWI_MSG_REPORT) {
                gtmsg_report_t r2;
                assert_int_equal(fwi_msg_decode(type, m.payload, m.len, &r2), FWI_OK);
                if (got_report) {
                    assert_true(r2.cost == rep.cost && r2.tick_start == rep.tick_start);
                }
                rep = r2;
                got_report = true;
                reports++;
            } else if (type == FWI_MSG_RIG_STATE) {
                got_state = true;
            }
        }
    }
    link_stats ls;
    link_get_stats(l, &ls);
    std::printf("# ack %d report %d state %d; link rx %llu ignored %llu overflow %llu tx %llu\n",
                got_ack, got_report, got_state, (unsigned long long)ls.rx_msgs,
                (unsigned long long)ls.rx_ignored, (unsigned long long)ls.rx_overflow,
                (unsigned long long)ls.tx_msgs);
    assert_true(got_ack && got_report && got_state);
    assert_true(sent >= 1 && reports >= 1);
    assert_int_equal(rep.seq, 5);
    assert_int_equal(rep.episode_id, 7);
    assert_int_equal(rep.abort_reason, FWI_REASON_NONE);
    assert_int_equal(rep.steps, g.horizon);
    const double want = expected_cost(g);
    std::printf("# report over the link: J = %.9f, in-process rig: %.9f\n", rep.cost, want);
    assert_true(rep.cost == want);
    link_close(l);
    assert_int_equal(c.stop(), 0);
}

static void test_rig_without_host_heartbeats_refuses_gains(void **) {
    child c("furuta", 1);
    link_error err;
    link_t *l = link_open(c.url.c_str(), LINK_ROLE_HOST, &err);
    assert_non_null(l);
    bool got = false;
    link_msg m;
    for (int i = 0; i < 1000 && !got; ++i) {
        if (i % 5 == 0) send(l, FWI_MSG_GAINS, nominal_gains(1));  // resent: UDP may drop it
        int rc = link_recv(l, &m, 20);
        assert_true(rc >= 0);
        if (rc == 1 && m.type == FWI_MSG_ACK) {
            gtmsg_ack_t a;
            assert_int_equal(fwi_msg_decode(FWI_MSG_ACK, m.payload, m.len, &a), FWI_OK);
            assert_false(a.accepted);
            assert_int_equal(a.reason, FWI_REASON_NO_HEARTBEAT);
            got = true;
        }
    }
    assert_true(got);
    link_close(l);
    assert_int_equal(c.stop(), 0);
}

int main(int, char **argv) {
    std::string self = argv[0];
    const size_t slash = self.rfind('/');
    g_bin = (slash == std::string::npos ? std::string(".") : self.substr(0, slash)) + "/../gaintune-rig";
    if (access(g_bin.c_str(), X_OK) != 0) {
        std::printf("not ok 1 - %s not built\n", g_bin.c_str());
        return 1;
    }
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_rig_on_a_link_acks_runs_and_reports, teardown),
        cmocka_unit_test_teardown(test_rig_without_host_heartbeats_refuses_gains, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
