# host/link/: transports chosen by URL (lcm://, serial://, pty://, can://, can+fd://, can+unix://,
# loop://). Sees firmware_iface/ and lib/ only; every other room may use it.
# Tests: tests/link_test.c (real ptys, socketpairs, udpm on loopback), tests/sys_link_*.sh.
LINK_SRCS := $(wildcard host/link/*.c)
$(OBJ)/host/link/%.o: INC := $(INC_HOSTLOW)

$(LIB_LINK): $(LINK_SRCS:%.c=$(OBJ)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^
ALL_TARGETS += $(LIB_LINK)
