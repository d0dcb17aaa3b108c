# tests/: one cmocka executable per module (tests/<module>_test.c or .cpp), linked against its own
# layer only, and the sim-in-the-loop scripts tests/sys_*.sh, run after the units.
TEST_SRCS := $(wildcard tests/*_test.c tests/*_test.cpp)
TEST_BINS += $(patsubst tests/%,$(BIN)/tests/%,$(basename $(TEST_SRCS)))
SYSTEMS_TESTS += $(wildcard tests/sys_*.sh)
$(OBJ)/tests/%.o: INC := $(INC_TEST)

# Layer of a test, from its name: fwi_* → firmware_iface (+ LCM for its generated pub/sub),
# sim_* → sim + firmware_iface + lib + ODE + LCM (logs), host modules → host libraries, the rest → lib only.
TESTS_HOST := config_test csv_test daemon_calib_test daemon_excite_test daemon_multi_test daemon_test journal_test link_test link_wire_test rig_log_test study_batch_test study_optimum_test
TEST_LIBS_lib  := $(LIB_GT)
TEST_EXT_lib   := -lm
TEST_LIBS_fwi  := $(LIB_FWI)
TEST_EXT_fwi   := $(LCM_LIBS) -lm
TEST_LIBS_sim  := $(LIB_SIM) $(LIB_FWI) $(LIB_GT)
TEST_EXT_sim   := $(ODE_LIBS) $(LCM_LIBS) -lpthread -lm
TEST_LIBS_host := $(LIB_DAEMON) $(LIB_STUDY) $(LIB_IO) $(LIB_LINK) $(LIB_FWI) $(LIB_GT)
TEST_EXT_host  := $(LCM_LIBS) $(INIH_LIBS) -lpthread -lm

test_layer = $(if $(filter fwi_%,$1),fwi,$(if $(filter sim_%,$1),sim,$(if $(filter $(TESTS_HOST),$1),host,lib)))

define test_rule
$(BIN)/tests/$1: $(OBJ)/tests/$1.o $(TEST_LIBS_$(call test_layer,$1)) $(if $(filter sim_link_test,$1),$(LIB_LINK))
	@mkdir -p $$(dir $$@)
	$$(CXX) $$(LDFLAGS) $$< $(if $(filter sim_link_test,$1),$(LIB_LINK)) $(TEST_LIBS_$(call test_layer,$1)) $(TEST_EXT_$(call test_layer,$1)) $(if $(filter sim_link_test,$1),$(LCM_LIBS)) $$(CMOCKA_LIBS) -o $$@
endef
$(foreach t,$(notdir $(basename $(TEST_SRCS))),$(eval $(call test_rule,$t)))

# tests/link_wire_test.c counts allocations across send/receive.
$(BIN)/tests/link_wire_test: LDFLAGS += -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc
