/* rig_guard: see rig_guard.h. */
#include "rig/rig_guard.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

static volatile pid_t g_child = 0;

static void forward(int sig)
{
    if (g_child > 0) kill(g_child, sig);
}

int rig_guard_start(const rig_dev_ops *ops, const char *rest, const rig_dev_options *o,
                    const char *url, char *err)
{
    const pid_t guard = getpid();
    fflush(NULL);
    const pid_t pid = fork();
    if (pid < 0) {
        rig_dev_err(err, "guard: fork: %s", strerror(errno));
        return -1;
    }
    if (pid == 0) {
        /* the control process: stop safely if the guard goes away */
        prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (getppid() != guard) raise(SIGTERM);
        return 0;
    }
    g_child = pid;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = forward;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    fprintf(stderr, "gaintune-rig: guard pid %d, control pid %d\n", (int)guard, (int)pid);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    char why[RIG_DEV_ERR_CAP] = "";
    const int rc = ops->guard_reset(rest, o, why);
    if (WIFSIGNALED(status))
        fprintf(stderr, "gaintune-rig: guard: the control process was killed by signal %d\n",
                WTERMSIG(status));
    if (rc == 0)
        fprintf(stderr, "gaintune-rig: guard: %s reset: 0 V, amplifier off\n", url);
    else
        fprintf(stderr, "gaintune-rig: guard: could not reset %s: %s\n", url, why);
    exit(WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
}
