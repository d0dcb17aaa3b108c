# gaintune — the one build system. `make help` lists the targets.
# Each top-level folder adds its own rules in <folder>/<folder>.mk; this file holds what they share.

BUILD   ?= build
CC      ?= gcc
CXX     ?= g++
OPT     ?= -O2
SAN     ?=
ifeq ($(SAN),1)
  OPT      := -O1
  SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
endif

WARN     := -Wall -Wextra
CFLAGS   += -std=c99 $(OPT) -g $(WARN) $(SANFLAGS) -MMD -MP -D_POSIX_C_SOURCE=200809L
CXXFLAGS += -std=c++17 $(OPT) -g $(WARN) $(SANFLAGS) -MMD -MP \
            $(shell pkg-config --cflags eigen3) -DEIGEN_MPL2_ONLY
LDFLAGS  += $(SANFLAGS)
LDLIBS   += -lm

# LCM 1.3.1's lcm.pc requires glib's .pc; plain -llcm links.
LCM_LIBS   := -llcm
INIH_LIBS  := $(shell pkg-config --libs inih 2>/dev/null || echo -linih)
ODE_CFLAGS := $(shell pkg-config --cflags ode 2>/dev/null)
ODE_LIBS   := $(shell pkg-config --libs ode 2>/dev/null || echo -lode)
CMOCKA_LIBS := -lcmocka

OBJ := $(BUILD)/obj
BIN := $(BUILD)/bin
LIBDIR := $(BUILD)/lib

# The layers and what each may include. Every object is compiled with the include flags of its
# folder only ($(INC), set per folder below), so an include that crosses a layer upwards fails
# to compile: lib/ sees only lib/; firmware_iface/ itself and its generated types; sim/ those two
# and lib/; host/ rooms see the layers below and (except link/ and io/) the other rooms as
# "room/header.h". Executables compose libraries; no library reaches up.
FWI_GEN  := $(BUILD)/gen
INC_LIB  := -Ilib/include
INC_FWI  := -Ifirmware_iface/include -I$(FWI_GEN)
INC_SIM  := -Isim/include $(INC_FWI) $(INC_LIB)
INC_HOSTLOW := $(INC_FWI) $(INC_LIB)
INC_HOST := -Ihost $(INC_FWI) $(INC_LIB)
INC_TEST := -Itests $(INC_HOST) -Isim/include

# The libraries, lowest first; a program links the ones it needs, most dependent first.
LIB_GT     := $(LIBDIR)/libgaintune.a
LIB_FWI    := $(LIBDIR)/libfwi.a
LIB_SIM    := $(LIBDIR)/libsim.a
LIB_LINK   := $(LIBDIR)/libgt_link.a
LIB_IO     := $(LIBDIR)/libgt_io.a
LIB_DAEMON := $(LIBDIR)/libgt_daemon.a
LIB_STUDY  := $(LIBDIR)/libgt_study.a
HOST_LIBS  := $(LIB_DAEMON) $(LIB_STUDY) $(LIB_IO) $(LIB_LINK) $(LIB_SIM) $(LIB_FWI) $(LIB_GT)
HOST_EXT   := $(ODE_LIBS) $(LCM_LIBS) $(INIH_LIBS) -lpthread -lm

# Filled in by the fragments.
TEST_BINS :=        # cmocka executables, run by `make test`
SYSTEMS_TESTS :=    # shell scripts (sim-in-the-loop), run after the units
BENCH_TARGETS :=    # phony targets `make bench` depends on
ALL_TARGETS :=

.SECONDARY:
.PHONY: all deps test bench check-asan check-valgrind clean help run spy firmware-check fuzz
all: real-all

# Generated headers (lcm-gen) that every object may include: firmware_iface.mk sets it.
GEN_STAMP :=

include lib/lib.mk
include firmware_iface/firmware_iface.mk
include sim/sim.mk
include host/host.mk
include tests/tests.mk

real-all: $(ALL_TARGETS)

$(OBJ)/%.o: %.c | $(GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(INC) -c $< -o $@

$(OBJ)/%.o: %.cpp | $(GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(INC) -c $< -o $@

# Debian packages the project needs; `make deps` installs only the missing ones.
DEPS_PKGS := build-essential pkg-config libeigen3-dev liblcm-dev liblcm-bin liblcm-java \
             libode-dev libcmocka-dev can-utils libinih-dev valgrind \
             gcc-arm-none-eabi libnewlib-arm-none-eabi clang libclang-rt-14-dev \
             libjchart2d-java xvfb gnuplot-nox default-jdk-headless
deps:
	@tools/deps.sh $(DEPS_PKGS)

# The embedded claims are part of the suite: the Cortex-M4F image tests/sys_firmware_check.sh
# scans (make firmware-check's) and the libFuzzer harnesses tests/sys_fuzz_short.sh runs for a
# fixed number of inputs (make fuzz's, with their own FUZZ_DIR).
test: all $(TEST_BINS) $(FW_ELF) $(FUZZ_NAMES:%=$(FUZZ_DIR)/fuzz_%)
	@FUZZ_DIR=$(FUZZ_DIR) tools/run_tests.sh $(TEST_BINS) -- $(SYSTEMS_TESTS)

bench: all $(BENCH_TARGETS)

check-asan:
	$(MAKE) BUILD=build-asan SAN=1 test

check-valgrind: all $(TEST_BINS)
	@VALGRIND=1 tools/run_tests.sh $(TEST_BINS) --

clean:
	rm -rf build build-asan

help:
	@echo "make deps | all | test | bench | run | spy | check-asan | check-valgrind | firmware-check | fuzz | clean"

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
