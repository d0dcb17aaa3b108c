# tests/: one cmocka executable per module (tests/<module>_test.c or .cpp), linked against its own
# layer only, and the sim-in-the-loop scripts tests/sys_*.sh, run after the units.
TEST_SRCS := $(wildcard tests/*_test.c tests/*_test.cpp)
TEST_BINS += $(patsubst tests/%,$(BIN)/tests/%,$(basename $(TEST_SRCS)))
SYSTEMS_TESTS += $(wildcard tests/sys_*.sh)
$(OBJ)/tests/%.o: INC := $(INC_TEST)

# Layer of a test, from its name: fwi_* → firmware_iface (+ LCM for its generated pub/sub),
# sim_* and rig_link_test → sim + firmware_iface + lib + ODE + LCM (logs; rig_link_test also the links), host modules → host libraries,
# TESTS_HOST_SIM → the host libraries and the sim (a check that the daemon's configs follow the sim), the rest → lib only.
TESTS_HOST_SIM := daemon_experiment_test
TESTS_HOST := config_test csv_test daemon_calib_test daemon_confirm_test daemon_excite_test daemon_multi_test daemon_test journal_test link_test link_wire_test rig_log_test study_batch_test study_optimum_test
TEST_LIBS_lib  := $(LIB_GT)
TEST_EXT_lib   := -lm
TEST_LIBS_fwi  := $(LIB_FWI)
TEST_EXT_fwi   := $(LCM_LIBS) -lm
TEST_LIBS_sim  := $(LIB_SIM) $(LIB_FWI) $(LIB_GT)
TEST_EXT_sim   := $(ODE_LIBS) $(LCM_LIBS) -lpthread -lm
TEST_LIBS_host := $(LIB_DAEMON) $(LIB_STUDY) $(LIB_IO) $(LIB_LINK) $(LIB_FWI) $(LIB_GT)
TEST_EXT_host  := $(LCM_LIBS) $(INIH_LIBS) -lpthread -lm
TEST_LIBS_hostsim := $(LIB_DAEMON) $(LIB_STUDY) $(LIB_IO) $(LIB_LINK) $(LIB_SIM) $(LIB_FWI) $(LIB_GT)
TEST_EXT_hostsim  := $(ODE_LIBS) $(LCM_LIBS) $(INIH_LIBS) -lpthread -lm

test_layer = $(if $(filter $(TESTS_HOST_SIM),$1),hostsim,$(if $(filter fwi_%,$1),fwi,$(if $(filter sim_% rig_link_test,$1),sim,$(if $(filter $(TESTS_HOST),$1),host,lib))))

define test_rule
$(BIN)/tests/$1: $(OBJ)/tests/$1.o $(TEST_LIBS_$(call test_layer,$1)) $(if $(filter rig_link_test,$1),$(LIB_LINK))
	@mkdir -p $$(dir $$@)
	$$(CXX) $$(LDFLAGS) $$< $(if $(filter rig_link_test,$1),$(LIB_LINK)) $(TEST_LIBS_$(call test_layer,$1)) $(TEST_EXT_$(call test_layer,$1)) $(if $(filter rig_link_test,$1),$(LCM_LIBS)) $$(CMOCKA_LIBS) -o $$@
endef
$(foreach t,$(filter-out rig_args_test,$(notdir $(basename $(TEST_SRCS)))),$(eval $(call test_rule,$t)))

# tests/link_wire_test.c counts allocations across send/receive.
$(BIN)/tests/link_wire_test: LDFLAGS += -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc

# Stand-in Qube hardware for gaintune-rig's hil: and spidev: devices (tests/standin/): a libhil
# loaded by path and an LD_PRELOAD spidev shim, both backed by the ODE plant. Shared objects
# need position-independent code: the plant and what it uses are compiled again, hidden.
STANDIN_PIC_SRCS := $(wildcard sim/src/plant*.cpp) lib/src/rng.cpp lib/src/status.cpp \
                    firmware_iface/src/fwi_qube.c firmware_iface/src/fwi_est.c
STANDIN_PIC_OBJS := $(patsubst %,$(OBJ)/pic/%.o,$(basename $(STANDIN_PIC_SRCS)))
$(OBJ)/pic/%.o: %.cpp | $(GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -fPIC -fvisibility=hidden $(INC_SIM) -Ilib/src $(ODE_CFLAGS) -c $< -o $@
$(OBJ)/pic/%.o: %.c | $(GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -D_GNU_SOURCE -fPIC -fvisibility=hidden $(INC_SIM) -c $< -o $@
$(BIN)/tests/libhil_standin.so: $(OBJ)/pic/tests/standin/libhil_standin.o $(OBJ)/pic/tests/standin/standin_plant.o $(STANDIN_PIC_OBJS)
	@mkdir -p $(dir $@)
	$(CXX) -shared $(LDFLAGS) -Wl,-z,defs $^ $(ODE_LIBS) -lm -o $@
$(BIN)/tests/spidev_shim.so: $(OBJ)/pic/tests/standin/spidev_shim.o $(OBJ)/pic/tests/standin/standin_plant.o $(STANDIN_PIC_OBJS)
	@mkdir -p $(dir $@)
	$(CXX) -shared $(LDFLAGS) -Wl,-z,defs $^ $(ODE_LIBS) -ldl -lm -o $@
ALL_TARGETS += $(BIN)/tests/libhil_standin.so $(BIN)/tests/spidev_shim.so

# gaintune-rig's arguments, configuration and loop timing (host/rig/, libgt_rig.a).
$(BIN)/tests/rig_args_test: $(OBJ)/tests/rig_args_test.o $(RIG_DEPS)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(RIG_EXT) $(CMOCKA_LIBS) -o $@
$(OBJ)/tests/rig_args_test.o: INC := $(INC_TEST)
