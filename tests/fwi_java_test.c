/* Interoperability with the Java side of the same types (what lcm-spy and lcm-logplayer-gui
 * use): messages published from C into an LCM log are decoded by lcm-gen's Java classes from
 * $BUILD/share/gaintune_types.jar — fingerprints match and every checked field has the value C
 * wrote. Needs javac/java (JDK 17 here). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <lcm/lcm.h>

#include "fwi.h"

static const char *JAVA_SRC =
    "import lcm.logging.Log;\n"
    "public class FwiDecode {\n"
    "  public static void main(String[] a) throws Exception {\n"
    "    Log log = new Log(a[0], \"r\");\n"
    "    while (true) {\n"
    "      Log.Event e;\n"
    "      try { e = log.readNext(); } catch (java.io.EOFException x) { break; }\n"
    "      if (e.channel.equals(\"GT_GAINS\")) {\n"
    "        gtmsg.gains_t g = new gtmsg.gains_t(e.data);\n"
    "        System.out.println(\"gains \" + g.rig_id + \" \" + g.seq + \" \" + g.n_x + \" \" + g.n_u\n"
    "          + \" \" + g.K[0][0] + \" \" + g.K[3][11] + \" \" + g.x0[11] + \" \" + g.horizon + \" \"\n"
    "          + g.auth + \" \" + (g.tag[31] & 0xff));\n"
    "      } else if (e.channel.equals(\"GT_REPORT\")) {\n"
    "        gtmsg.report_t r = new gtmsg.report_t(e.data);\n"
    "        System.out.println(\"report \" + r.seq + \" \" + r.cost + \" \" + r.steps + \" \"\n"
    "          + r.abort_reason + \" \" + r.x_final[1] + \" \" + r.tick_start);\n"
    "      } else if (e.channel.equals(\"GT_RIG_STATE\")) {\n"
    "        gtmsg.rig_state_t s = new gtmsg.rig_state_t(e.data);\n"
    "        System.out.println(\"state \" + s.tick + \" \" + s.mode + \" \" + s.x[0] + \" \" + s.u[3]);\n"
    "      }\n"
    "    }\n"
    "  }\n"
    "}\n";

static void test_java_classes_decode_what_c_publishes(void **st)
{
    (void)st;
    char dir[] = "/tmp/fwi_java_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256], cmd[2048], logurl[300];
    snprintf(path, sizeof path, "%s/FwiDecode.java", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(JAVA_SRC, f);
    fclose(f);
    snprintf(path, sizeof path, "%s/msgs.lcm", dir);
    snprintf(logurl, sizeof logurl, "file://%s?mode=w", path);
    lcm_t *lcm = lcm_create(logurl);
    assert_non_null(lcm);
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = 3; g.seq = 123456789012LL; g.n_x = 12; g.n_u = 4;
    g.K[0][0] = -1.25; g.K[3][11] = 0.5; g.x0[11] = 2.0; g.horizon = 2500;
    const uint8_t key[4] = {1, 2, 3, 4}, nh[FWI_NONCE_LEN] = {5}, nr[FWI_NONCE_LEN] = {6};
    assert_int_equal(fwi_auth_sign_gains(&g, key, sizeof key, nh, nr), FWI_OK);
    assert_int_equal(gtmsg_gains_t_publish(lcm, fwi_channel(FWI_MSG_GAINS), &g), 0);
    gtmsg_report_t r;
    memset(&r, 0, sizeof r);
    r.seq = 77; r.cost = 1234.5; r.steps = 2500; r.abort_reason = FWI_REASON_STATE_LIMIT;
    r.x_final[1] = -0.75; r.tick_start = -1;
    assert_int_equal(gtmsg_report_t_publish(lcm, fwi_channel(FWI_MSG_REPORT), &r), 0);
    /* a rig_state as the controller encodes it (fwi_msg_encode), published raw */
    gtmsg_rig_state_t s;
    memset(&s, 0, sizeof s);
    s.tick = 42; s.mode = FWI_MODE_RUNNING; s.x[0] = 0.125; s.u[3] = -3.5;
    uint8_t buf[FWI_RIG_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_RIG_STATE, &s, buf, sizeof buf);
    assert_int_equal(lcm_publish(lcm, fwi_channel(FWI_MSG_RIG_STATE), buf, (unsigned)n), 0);
    lcm_destroy(lcm);

    const char *build = getenv("BUILD");
    if (!build || !*build) build = "build";
    char jar[512];
    if (build[0] == '/') snprintf(jar, sizeof jar, "%s/share/gaintune_types.jar", build);
    else {
        char cwd[256];
        assert_non_null(getcwd(cwd, sizeof cwd));
        snprintf(jar, sizeof jar, "%s/%s/share/gaintune_types.jar", cwd, build);
    }
    assert_int_equal(access(jar, R_OK), 0);
    snprintf(cmd, sizeof cmd,
             "cd %s && javac -nowarn -cp /usr/share/java/lcm.jar:%s FwiDecode.java 2>&1 && "
             "java -cp /usr/share/java/lcm.jar:%s:. FwiDecode msgs.lcm > out.txt 2>&1",
             dir, jar, jar);
    int rc = system(cmd);
    snprintf(path, sizeof path, "%s/out.txt", dir);
    char out[1024] = {0};
    f = fopen(path, "r");
    if (f) {
        size_t got = fread(out, 1, sizeof out - 1, f);
        out[got] = 0;
        fclose(f);
    }
    if (rc != 0) print_error("java side failed (rc %d): %s\n", rc, out);
    assert_int_equal(rc, 0);
    char want[512];
    snprintf(want, sizeof want,
             "gains 3 123456789012 12 4 -1.25 0.5 2.0 2500 true %u\n"
             "report 77 1234.5 2500 13 -0.75 -1\n"
             "state 42 2 0.125 -3.5\n",
             (unsigned)g.tag[31]);
    assert_string_equal(out, want);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_java_classes_decode_what_c_publishes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
