# host/tools/: link tools and lcm-spy.
#   build/bin/gaintune-relay    fault-injecting relay (CLI in host/tools/relay_main.c's header)
#   build/bin/gaintune-linkcat  send/receive numbered messages on any link URL (linkcat_main.c)
#   make spy                    lcm-spy with the gaintune types (SPY_URL=... picks the LCM URL)
# Tests: tests/sys_link_*.sh (cross-process, relay faults, republish to lcm-logger, netns
# multicast, vcan), tests/sys_spy.sh.
$(OBJ)/host/tools/%.o: INC := $(INC_HOST)

RELAY_BIN := $(BIN)/gaintune-relay
$(RELAY_BIN): $(OBJ)/host/tools/relay_main.o $(LIB_LINK) $(LIB_FWI) $(LIB_GT)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) -lpthread -lm -o $@
ALL_TARGETS += $(RELAY_BIN)

LINKCAT_BIN := $(BIN)/gaintune-linkcat
$(LINKCAT_BIN): $(OBJ)/host/tools/linkcat_main.o $(LIB_LINK) $(LIB_FWI) $(LIB_GT)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) -lpthread -lm -o $@
ALL_TARGETS += $(LINKCAT_BIN)

# ---- make spy: lcm-spy with the gaintune types. Debian's launcher passes -Xincgc, which Java 17
# refuses, and lcm-spy needs jchart2d.jar, so the class is started directly. ----
# The types jar comes from firmware_iface.mk ($(FWI_JAR)).
JCHART_JAR ?= /usr/share/java/jchart2d.jar
SPY_URL    ?= udpm://239.255.76.67:7667?ttl=0
SPY_CP      = $(LCM_JAR):$(JCHART_JAR):$(FWI_JAR)
spy: $(FWI_JAR)
	@test -n "$$DISPLAY" || { echo "make spy: no X display (DISPLAY unset); try: xvfb-run -a make spy, or ssh -X"; exit 1; }
	java -cp $(SPY_CP) lcm.spy.Spy --lcm-url='$(SPY_URL)'

# The probe tests/sys_spy.sh runs inside lcm-spy (tests/spy/SpyProbe.java).
SPY_PROBE := $(BUILD)/spyprobe/lcm/spy/SpyProbe.class
$(SPY_PROBE): tests/spy/SpyProbe.java
	@mkdir -p $(BUILD)/spyprobe
	javac -nowarn -cp $(LCM_JAR) -d $(BUILD)/spyprobe $<
ALL_TARGETS += $(SPY_PROBE)
