# sim/: ODE plants and the simulated rig, the library libsim.a (sources in sim/src/). The
# programs on it sit above sim/: gaintune-sim (the offline tools, host/cli/) and gaintune-rig
# (the simulated rig on a link, host/rig/).
SIM_SRCS := $(wildcard sim/src/*.cpp)
# The sim library sees sim/, firmware_iface/ and lib/ (INC_SIM), never host/.
$(OBJ)/sim/src/%.o: INC := $(INC_SIM)

$(SIM_SRCS:%.cpp=$(OBJ)/%.o): CXXFLAGS += $(ODE_CFLAGS)

$(LIB_SIM): $(SIM_SRCS:%.cpp=$(OBJ)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

ALL_TARGETS += $(LIB_SIM)

# `make bench`: real-time factor per plant (host/bench/bench_sim.cpp via `gaintune bench sim`).
.PHONY: bench-sim
bench-sim: $(BIN)/gaintune
	$(BIN)/gaintune bench sim
BENCH_TARGETS += bench-sim
