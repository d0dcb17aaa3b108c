# The paper's studies through gt_tuner (lib/), and the speed comparison with GPyOpt.
#   make bench-study           the four plant studies (CSV, stats, PNG in $(BUILD)/bench)
#   make bench-compare GPYOPT=1  GPyOpt 1.2.6 (venv under $(BUILD)/venv-gpyopt, from PyPI) timed on
#                              the problem of `gaintune bench speed`, and the ratio
# Both are in `make bench`; bench-compare does nothing unless GPYOPT=1 (it needs the network).
STUDY_OUT := $(BUILD)/bench
STUDY_SEED ?= 7

.PHONY: bench-study bench-compare
bench-study: $(BIN)/gaintune
	@mkdir -p $(STUDY_OUT)
	@for s in disk cartpole furuta quadcopter; do \
	  echo "bench $$s"; \
	  $(BIN)/gaintune bench $$s --seed $(STUDY_SEED) --out $(STUDY_OUT)/$$s.csv \
	    --stats $(STUDY_OUT)/$$s-stats.csv || exit 1; \
	  $(BIN)/gaintune plot $(STUDY_OUT)/$$s.csv --out $(STUDY_OUT)/$$s.png || exit 1; \
	done

GPYOPT_VENV := $(BUILD)/venv-gpyopt
bench-compare: $(BIN)/gaintune
ifeq ($(GPYOPT),1)
	@test -x $(GPYOPT_VENV)/bin/python || python3 -m venv $(GPYOPT_VENV)
	@$(GPYOPT_VENV)/bin/python -c 'import GPyOpt' 2>/dev/null || \
	  $(GPYOPT_VENV)/bin/pip install --quiet numpy scipy matplotlib GPy GPyOpt==1.2.6
	$(GPYOPT_VENV)/bin/python tools/bench/gpyopt_compare.py --gaintune $(BIN)/gaintune
else
	@echo "bench-compare: skipped (make bench GPYOPT=1 installs GPyOpt 1.2.6 and compares)"
endif

BENCH_TARGETS += bench-study bench-compare

# The studies' per-run pipeline (host/bench/study_pipeline.*: log → sysid, then gt_tuner's loop;
# study_batch.*: the same on several simulated rigs; study_optimum.*: the direct search of
# `gaintune bench optimum`)
# as a library, so gaintune and tests/daemon_test.c link the same code. Sees io/ and lib/.
$(LIB_STUDY): $(OBJ)/host/bench/study_pipeline.o $(OBJ)/host/bench/study_batch.o $(OBJ)/host/bench/study_optimum.o
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^
ALL_TARGETS += $(LIB_STUDY)
