# host/link/: links to a rig, transports behind one {scheme, open} table (lcm://, serial://,
# pty://, can://, can+fd://, can+unix://, loop://). Sees firmware_iface/ and lib/ only; every
# other room may use it.
# Tests: tests/link_test.c (settings, loop, udpm on loopback), tests/link_wire_test.c (real ptys,
# socketpairs), tests/sys_link_*.sh. host/README.md, link/, describes the interface.
LINK_SRCS := $(wildcard host/link/*.c)
$(OBJ)/host/link/%.o: INC := $(INC_HOSTLOW)

$(LIB_LINK): $(LINK_SRCS:%.c=$(OBJ)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^
ALL_TARGETS += $(LIB_LINK)
