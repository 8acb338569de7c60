# Build the paper arm's generated float solver for a Cortex-M4 and for 32-bit ARM Linux (run it
# under qemu-arm). Needs fpik-gen on PATH (pip install .), arm-none-eabi-gcc with newlib, and
# arm-linux-gnueabihf-gcc + qemu-user for the emulated run:
#   apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi gcc-arm-linux-gnueabihf qemu-user
#
#   make            generate, build both targets, print code sizes and the deepest stack
#   make run        run the 32-bit ARM build under qemu-arm (prints the tracked trajectory)
#   make host       build and run the same program on this machine
#
# TARGET=embedded (the default) generates with fpik-gen --target embedded: the two-file drop-in
# <name>_kinematics.c + <name>_solver.c, inlining left to the compiler, built with -Os for the
# Cortex-M4. TARGET=host generates what a PC gets (the iteration forced inline; the batch file
# <name>_solver_batch.c, not needed here) and builds the Cortex-M4 objects with -O2.

FPIK_GEN ?= fpik-gen
ARM_FILE ?= ../paper_arm.yaml
TARGET ?= embedded
BUILD ?= build/$(TARGET)
GEN := $(BUILD)/gen
SOURCES := $(GEN)/paper_arm_kinematics.c $(GEN)/paper_arm_solver.c

WARNINGS := -std=c99 -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wdouble-promotion
M4_CC ?= arm-none-eabi-gcc
M4_SIZE ?= arm-none-eabi-size
ifeq ($(TARGET),embedded)
M4_OPT ?= -Os
else ifeq ($(TARGET),host)
M4_OPT ?= -O2
else
$(error TARGET must be embedded or host, not '$(TARGET)')
endif
M4_FLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 $(M4_OPT) \
	-ffunction-sections -fdata-sections -fstack-usage
ARMHF_CC ?= arm-linux-gnueabihf-gcc
QEMU ?= qemu-arm
HOST_CC ?= cc

.PHONY: all m4 armhf run host size stack clean

all: m4 armhf size stack

$(GEN)/paper_arm_solver.c: $(ARM_FILE)
	mkdir -p $(BUILD)
	$(FPIK_GEN) -q --precision float --target $(TARGET) $(ARM_FILE) -o $(GEN)

$(GEN)/paper_arm_kinematics.c: $(GEN)/paper_arm_solver.c

# Cortex-M4F bare metal: objects for your firmware, and a linked demo (newlib's nosys stubs).
m4: $(BUILD)/m4/tracker.elf

$(BUILD)/m4/%.o: $(GEN)/%.c
	mkdir -p $(BUILD)/m4
	$(M4_CC) $(M4_FLAGS) $(WARNINGS) -Werror -c $< -o $@

$(BUILD)/m4/tracker.elf: main.c $(BUILD)/m4/paper_arm_kinematics.o $(BUILD)/m4/paper_arm_solver.o
	$(M4_CC) $(M4_FLAGS) $(WARNINGS) -I$(GEN) --specs=nosys.specs -Wl,--gc-sections \
		-o $@ main.c $(BUILD)/m4/paper_arm_kinematics.o $(BUILD)/m4/paper_arm_solver.o -lm

size: $(BUILD)/m4/tracker.elf
	$(M4_SIZE) $(BUILD)/m4/paper_arm_kinematics.o $(BUILD)/m4/paper_arm_solver.o

# The deepest stack frames of the solver's functions (bytes, from -fstack-usage).
stack: $(BUILD)/m4/tracker.elf
	sort -t '	' -k 2 -n -r $(BUILD)/m4/paper_arm_solver.su | head -n 5

# 32-bit ARM Linux, hard float, static: runs under qemu-arm on any Linux machine.
armhf: $(BUILD)/armhf/tracker

$(BUILD)/armhf/tracker: main.c $(GEN)/paper_arm_solver.c
	mkdir -p $(BUILD)/armhf
	$(ARMHF_CC) -O2 -static -DFPIK_HOSTED $(WARNINGS) -I$(GEN) -o $@ main.c $(SOURCES) -lm

run: $(BUILD)/armhf/tracker
	$(QEMU) $(BUILD)/armhf/tracker

host: main.c $(GEN)/paper_arm_solver.c
	mkdir -p $(BUILD)/host
	$(HOST_CC) -O2 -DFPIK_HOSTED $(WARNINGS) -I$(GEN) -o $(BUILD)/host/tracker main.c $(SOURCES) -lm
	$(BUILD)/host/tracker

clean:
	rm -rf $(BUILD)
