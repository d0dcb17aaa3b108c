# firmware_iface/: portable C99, no malloc. Sources in firmware_iface/src/, headers in include/,
# LCM message types in msg/*.lcm (package gtmsg). `make` generates their C code into
# $(BUILD)/gen (compiled into libfwi.a) and a Java jar of the types for lcm-spy.
FWI_MSGS := $(sort $(wildcard firmware_iface/msg/*.lcm))
FWI_GEN_C := $(patsubst firmware_iface/msg/%.lcm,$(FWI_GEN)/gtmsg_%.c,$(FWI_MSGS))
FWI_GEN_H := $(FWI_GEN_C:.c=.h)
GEN_STAMP := $(FWI_GEN)/.stamp

$(GEN_STAMP): $(FWI_MSGS) firmware_iface/firmware_iface.mk
	@mkdir -p $(FWI_GEN)
	lcm-gen -c --c-cpath $(FWI_GEN) --c-hpath $(FWI_GEN) $(FWI_MSGS)
	@touch $@

$(FWI_GEN_C) $(FWI_GEN_H): $(GEN_STAMP) ;

# lcm-gen 1.3.1 leaves an unused parameter in every *_decode_array_cleanup.
$(FWI_GEN_C:%.c=$(OBJ)/%.o): CFLAGS += -Wno-unused-parameter

FWI_SRCS := $(wildcard firmware_iface/src/*.c)
# firmware_iface/ sees itself and its generated types only (INC_FWI).
$(OBJ)/firmware_iface/%.o $(OBJ)/$(FWI_GEN)/%.o: INC := $(INC_FWI)

$(LIB_FWI): $(FWI_SRCS:%.c=$(OBJ)/%.o) $(FWI_GEN_C:%.c=$(OBJ)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

# fwi-tool: test vectors of PROTOCOL.md §5, tags of given bytes, the rig's flash key block.
FWI_TOOL := $(BIN)/fwi-tool
$(FWI_TOOL): $(OBJ)/firmware_iface/tools/fwi_tool.o $(LIB_FWI)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LCM_LIBS) -lm -o $@
ALL_TARGETS += $(FWI_TOOL)

# Java classes of the same types for lcm-spy (`make spy` puts this jar on the class path).
FWI_JAR := $(BUILD)/share/gaintune_types.jar
LCM_JAR ?= /usr/share/java/lcm.jar

$(FWI_JAR): $(FWI_MSGS)
	@rm -rf $(BUILD)/java && mkdir -p $(BUILD)/java/src $(BUILD)/java/classes $(dir $@)
	lcm-gen -j --jpath $(BUILD)/java/src $(FWI_MSGS)
	javac -nowarn -cp $(LCM_JAR) -d $(BUILD)/java/classes $$(find $(BUILD)/java/src -name '*.java')
	jar cf $@ -C $(BUILD)/java/classes .

ALL_TARGETS += $(LIB_FWI) $(FWI_JAR)

# ---- make firmware-check: the same sources cross-compiled for a Cortex-M4F (newlib-nano) ----
# lcm-gen runs again with --c-no-pubsub (no lcm.h, no sockets); lcm_coretypes.h is header-only
# and is copied next to it so the cross compiler never sees the host's /usr/include.
ARM_CC   ?= arm-none-eabi-gcc
ARM_NM   ?= arm-none-eabi-nm
ARM_SIZE ?= arm-none-eabi-size
FW_DIR   := $(BUILD)/fw
FW_GEN   := $(FW_DIR)/gen
FW_ARCH  := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
FW_CFLAGS := $(FW_ARCH) -std=c99 -Os -g -Wall -Wextra -ffunction-sections -fdata-sections \
             -fstack-usage -MMD -MP -Ifirmware_iface/include -I$(FW_GEN) -I$(FW_DIR)/inc
FW_GEN_C := $(patsubst firmware_iface/msg/%.lcm,$(FW_GEN)/gtmsg_%.c,$(FWI_MSGS))
FW_SRCS  := $(FWI_SRCS) $(wildcard firmware_iface/fw/*.c)
FW_OBJS  := $(patsubst %.c,$(FW_DIR)/obj/%.o,$(FW_SRCS) $(FW_GEN_C))
FW_ELF   := $(FW_DIR)/fwi_m4.elf

$(FW_DIR)/.gen-stamp: $(FWI_MSGS) firmware_iface/firmware_iface.mk
	@mkdir -p $(FW_GEN) $(FW_DIR)/inc/lcm
	lcm-gen -c --c-no-pubsub --c-cpath $(FW_GEN) --c-hpath $(FW_GEN) $(FWI_MSGS)
	cp /usr/include/lcm/lcm_coretypes.h $(FW_DIR)/inc/lcm/
	@touch $@

$(FW_GEN_C): $(FW_DIR)/.gen-stamp ;

$(patsubst %.c,$(FW_DIR)/obj/%.o,$(FW_GEN_C)): FW_EXTRA := -Wno-unused-parameter

$(FW_DIR)/obj/%.o: %.c | $(FW_DIR)/.gen-stamp
	@mkdir -p $(dir $@)
	$(ARM_CC) $(FW_CFLAGS) $(FW_EXTRA) -c $< -o $@

$(FW_ELF): $(FW_OBJS) firmware_iface/fw/cortex_m4.ld
	$(ARM_CC) $(FW_ARCH) -T firmware_iface/fw/cortex_m4.ld -nostartfiles --specs=nano.specs \
	  --specs=nosys.specs -Wl,--gc-sections -Wl,-Map=$(FW_DIR)/fwi_m4.map $(FW_OBJS) -lm -o $@

firmware-check: $(FW_ELF)
	@ARM_NM=$(ARM_NM) ARM_SIZE=$(ARM_SIZE) firmware_iface/fw/check.sh $(FW_ELF) $(FW_DIR)/obj

-include $(shell find $(FW_DIR)/obj -name '*.d' 2>/dev/null)

# ---- make fuzz: libFuzzer + ASan/UBSan harnesses, FUZZ_TIME seconds each (`make test` runs them for a
# fixed number of inputs instead: tests/sys_fuzz_short.sh) ----
FUZZ_DIR  ?= build-fuzz
FUZZ_TIME ?= 30
FUZZ_CC   ?= clang-14
FUZZ_NAMES := frame isotp ctrl
FUZZ_FLAGS := -std=c99 -g -O1 -Wall -Wextra -Wno-unused-parameter -D_POSIX_C_SOURCE=200809L \
              -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
              -Ifirmware_iface/include -I$(FW_GEN)

$(FUZZ_DIR)/fuzz_%: firmware_iface/fuzz/fuzz_%.c $(FWI_SRCS) $(FW_GEN_C) | $(FW_DIR)/.gen-stamp
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_FLAGS) $^ -lm -o $@

fuzz: $(FUZZ_NAMES:%=$(FUZZ_DIR)/fuzz_%)
	@firmware_iface/fuzz/run.sh $(FUZZ_TIME) $(FUZZ_DIR) $(FUZZ_NAMES)

# ---- make bench: host timings of the firmware_iface hot paths ----
$(BIN)/fwi_bench: $(OBJ)/firmware_iface/bench/fwi_bench.o $(LIB_FWI)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LCM_LIBS) -lm -o $@

.PHONY: bench-fwi
bench-fwi: $(BIN)/fwi_bench
	$(BIN)/fwi_bench

BENCH_TARGETS += bench-fwi
