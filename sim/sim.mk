# sim/: ODE plants and the simulated rig. Library sources in sim/src/, gaintune-sim's main (offline tools) in sim/main/.
SIM_SRCS := $(wildcard sim/src/*.cpp)
# The sim library and gaintune-sim see sim/, firmware_iface/ and lib/ (INC_SIM), never host/:
# the simulated rig on a link is gaintune-rig (host/rig/), which sits above sim/.
$(OBJ)/sim/src/%.o: INC := $(INC_SIM)
$(OBJ)/sim/main/%.o: INC := $(INC_SIM)

$(SIM_SRCS:%.cpp=$(OBJ)/%.o): CXXFLAGS += $(ODE_CFLAGS)

$(LIB_SIM): $(SIM_SRCS:%.cpp=$(OBJ)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

ALL_TARGETS += $(LIB_SIM)

# gaintune-sim: the offline tools (linearise, LQR, episode, record, excite) on the sim library.
SIM_BIN := $(BIN)/gaintune-sim
$(SIM_BIN): $(OBJ)/sim/main/gaintune_sim_main.o $(LIB_SIM) $(LIB_FWI) $(LIB_GT)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(ODE_LIBS) $(LCM_LIBS) -lpthread -lm -o $@

ALL_TARGETS += $(SIM_BIN)

# `make bench`: real-time factor per plant (host/bench/bench_sim.cpp via `gaintune bench sim`).
.PHONY: bench-sim
bench-sim: $(BIN)/gaintune
	$(BIN)/gaintune bench sim
BENCH_TARGETS += bench-sim
