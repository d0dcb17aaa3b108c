# host/cli/ and host/bench/: the `gaintune` tool (and gaintune-sim, below). Subcommands live in host/cli/cmd_*.c(pp) and
# host/bench/bench_*.cpp; each defines the function named in host/cli/gaintune_main.c. They are
# linked as objects (not from an archive) so a subcommand whose file is absent is reported as
# "not built" instead of breaking the link.
CLI_SRCS := $(wildcard host/cli/cmd_*.c host/cli/cmd_*.cpp host/bench/bench_*.c host/bench/bench_*.cpp)
$(OBJ)/host/cli/%.o $(OBJ)/host/bench/%.o: INC := $(INC_HOST) -Isim/include

$(BIN)/gaintune: $(OBJ)/host/cli/gaintune_main.o $(patsubst %,$(OBJ)/%.o,$(basename $(CLI_SRCS))) $(HOST_LIBS)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(HOST_EXT) -o $@
ALL_TARGETS += $(BIN)/gaintune

# gaintune-sim: the simulator's offline tools (linearise, LQR, episode, record, excite) on the
# sim library, reading its gains with io/csv.
SIM_BIN := $(BIN)/gaintune-sim
$(SIM_BIN): $(OBJ)/host/cli/gaintune_sim_main.o $(LIB_IO) $(LIB_SIM) $(LIB_FWI) $(LIB_GT)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(ODE_LIBS) $(LCM_LIBS) -lpthread -lm -o $@
ALL_TARGETS += $(SIM_BIN)

# The control core's speed figures (`make bench` runs them): dlqr per solve at 4x2 and 12x4 (the
# SciPy reference systems), and a 500-sample PCA domain at 12x4 (tests/sys_control_cli.sh builds
# the model from simulated data).
.PHONY: bench-control
bench-control: $(BIN)/gaintune
	@for s in stable_4x2 unstable_12x4 quad_hover_12x4_marginal; do \
	  $(BIN)/gaintune lqr --A tests/data/lqr_$${s}_A.csv --B tests/data/lqr_$${s}_B.csv \
	    --Q tests/data/lqr_$${s}_Q.csv --R tests/data/lqr_$${s}_R.csv --repeat 5000 >/dev/null || exit 1; \
	done
	@bash tests/sys_control_cli.sh | grep '12 x 4'

BENCH_TARGETS += bench-control
