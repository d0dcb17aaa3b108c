# host/: one folder per job (README.md there). Each room's fragment sets its include flags and
# builds its library or programs; the top-level Makefile declares the shared variables.
include host/link/link.mk host/io/io.mk host/daemon/daemon.mk host/cli/cli.mk \
        host/bench/bench.mk host/tools/tools.mk

# `make run`: install what is missing, build, and run the simulated Furuta session over LCM on
# loopback (tests/sys_daemon_lcm.sh --run; outputs in build/run/, see docs/DAEMON.md).
run:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory -j2 all
	@bash tests/sys_daemon_lcm.sh --run
