# host/daemon/: gaintuned — config, the rig session, journal replay and reporting, on gt_tuner.
DAEMON_SRCS := $(filter-out host/daemon/gaintuned_main.c,$(wildcard host/daemon/*.c host/daemon/*.cpp))
$(OBJ)/host/daemon/%.o: INC := $(INC_HOST)

$(LIB_DAEMON): $(patsubst %,$(OBJ)/%.o,$(basename $(DAEMON_SRCS)))
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

$(BIN)/gaintuned: $(OBJ)/host/daemon/gaintuned_main.o $(LIB_DAEMON) $(LIB_IO) $(LIB_LINK) $(LIB_FWI) $(LIB_GT)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) $(INIH_LIBS) -lpthread -lm -o $@
ALL_TARGETS += $(LIB_DAEMON) $(BIN)/gaintuned
