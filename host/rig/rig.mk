# host/rig/: gaintune-rig — firmware_iface's controller against a device chosen by URL (sim:,
# hil:, spidev:) on any link. It composes sim/ (the ODE device and the task definitions), the
# links, io/csv and daemon/config_key: it sits above sim/ and link/.
# libgt_rig.a holds everything but main (tests/rig_args_test.c links it).
RIG_SRCS := $(filter-out host/rig/gaintune_rig_main.c,$(wildcard host/rig/*.c))
LIB_RIG  := $(LIBDIR)/libgt_rig.a
RIG_DEPS := $(LIB_RIG) $(LIB_DAEMON) $(LIB_IO) $(LIB_LINK) $(LIB_SIM) $(LIB_FWI) $(LIB_GT)
RIG_EXT  := $(ODE_LIBS) $(LCM_LIBS) $(INIH_LIBS) -ldl -lpthread -lm
$(OBJ)/host/rig/%.o: INC := $(INC_HOST) -Isim/include
$(OBJ)/host/rig/%.o: CFLAGS += -D_GNU_SOURCE

$(LIB_RIG): $(RIG_SRCS:%.c=$(OBJ)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

RIG_BIN := $(BIN)/gaintune-rig
$(RIG_BIN): $(OBJ)/host/rig/gaintune_rig_main.o $(RIG_DEPS)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(RIG_EXT) -o $@
ALL_TARGETS += $(LIB_RIG) $(RIG_BIN)

# `make bench`: the loop's wake-up latency and overruns on sim:furuta at 250 Hz and 1 kHz, 60 s
# each (host/rig/bench_loop.sh; BENCH_RIG_S=N for another length).
BENCH_RIG_S ?= 60
.PHONY: bench-rig
bench-rig: $(RIG_BIN)
	@host/rig/bench_loop.sh $(BENCH_RIG_S) $(BIN)
BENCH_TARGETS += bench-rig
