# host/: one folder per job (README.md there). Each room's fragment sets its include flags and
# builds its library or programs; the top-level Makefile declares the shared variables.
include host/link/link.mk host/io/io.mk host/daemon/daemon.mk host/cli/cli.mk \
        host/bench/bench.mk host/tools/tools.mk host/rig/rig.mk

# `make run`: install what is missing, build, and run the simulated Furuta session over LCM on
# loopback (tests/sys_daemon_lcm.sh --run; outputs in build/run/, see docs/DAEMON.md).
# `make run RIGS=N` (2..8): the same session on N simulated rigs (distinct rig ids, one LCM URL;
# tests/sys_daemon_rigs.sh --run N, outputs in build/run-rigs/); prints rigs=N wall_s=... .
# COMPARE=1 runs it on one rig first and prints the wall-clock ratio.
RIGS ?= 1
COMPARE ?= 0
run:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory -j2 all
	@if [ "$(RIGS)" = 1 ]; then bash tests/sys_daemon_lcm.sh --run; \
	 else bash tests/sys_daemon_rigs.sh --run $(RIGS) $(if $(filter 1,$(COMPARE)),--compare); fi
