# host/io/: the files the host reads and writes: CSV matrices, the journal, rig-state LCM logs
# (the one log → system-ID feeder) and gnuplot PNGs. Sees firmware_iface/ and lib/ only.
IO_SRCS := $(wildcard host/io/*.c host/io/*.cpp)
$(OBJ)/host/io/%.o: INC := $(INC_HOSTLOW)

$(LIB_IO): $(patsubst %,$(OBJ)/%.o,$(basename $(IO_SRCS)))
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^
ALL_TARGETS += $(LIB_IO)
