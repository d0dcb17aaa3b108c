/* gaintuned --config FILE [--quiet] — the tuning daemon (docs/DAEMON.md).
 * Exit status: 0 session complete (or stopped by SIGINT/SIGTERM after putting the rig in SAFE:
 * run again to resume), 1 the session stopped with a reason on stderr, 2 usage or config error. */
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "config.h"
#include "daemon.h"

static volatile sig_atomic_t stop_flag;
static volatile sig_atomic_t stop_signal;

static void on_signal(int sig) {
    stop_flag = 1;
    stop_signal = sig;
}

int main(int argc, char **argv) {
    const char *cfg_path = NULL;
    int quiet = 0;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--config") && i + 1 < argc) cfg_path = argv[++i];
        else if (!strcmp(argv[i], "--quiet")) quiet = 1;
        else {
            fprintf(stderr, "usage: gaintuned --config FILE [--quiet]\n");
            return 2;
        }
    }
    if (!cfg_path) {
        fprintf(stderr, "usage: gaintuned --config FILE [--quiet]\n");
        return 2;
    }
    static config cfg;
    char err[DAEMON_ERR_MAX];
    if (config_load(&cfg, cfg_path, err, sizeof err)) {
        fprintf(stderr, "gaintuned: %s\n", err);
        return 2;
    }
    /* No SA_RESTART: a blocking wait returns so the flag is seen within one poll period. */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    daemon_opts o;
    memset(&o, 0, sizeof o);
    o.cfg = &cfg;
    o.stop = &stop_flag;
    o.out = stdout;
    o.diag = stderr;
    o.quiet = quiet;
    daemon_result r = daemon_run(&o, err, sizeof err);
    if (r == DAEMON_FAILED) {
        fprintf(stderr, "gaintuned: %s\n", err);
        return 1;
    }
    if (r == DAEMON_STOPPED) {
        const char *by = stop_signal == SIGINT    ? "SIGINT"
                         : stop_signal == SIGTERM ? "SIGTERM"
                                                  : "request";
        if (access(cfg.journal, F_OK) == 0)
            fprintf(stderr, "gaintuned: stopped by %s; the journal %s resumes the session\n", by,
                    cfg.journal);
        else /* stopped while recording the system-ID log: nothing to resume yet */
            fprintf(stderr, "gaintuned: stopped by %s before the session began; run again to "
                    "record %s and start\n", by, cfg.sysid_log);
    }
    return 0;
}
