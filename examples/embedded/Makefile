# Build the paper arm's generated float solver for a Cortex-M4 and for 32-bit ARM Linux (run it
# under qemu-arm). Needs fpik-gen on PATH (pip install .), arm-none-eabi-gcc with newlib, and
# arm-linux-gnueabihf-gcc + qemu-user for the emulated run:
#   apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi gcc-arm-linux-gnueabihf qemu-user
#
#   make            generate, build both targets, print code sizes
#   make run        run the 32-bit ARM build under qemu-arm (prints the tracked trajectory)
#   make host       build and run the same program on this machine

FPIK_GEN ?= fpik-gen
ARM_FILE ?= ../paper_arm.yaml
BUILD ?= build
GEN := $(BUILD)/gen
SOURCES := $(GEN)/paper_arm_kinematics.c $(GEN)/paper_arm_solver.c

WARNINGS := -std=c99 -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wdouble-promotion
M4_CC ?= arm-none-eabi-gcc
M4_SIZE ?= arm-none-eabi-size
M4_FLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -ffunction-sections -fdata-sections
ARMHF_CC ?= arm-linux-gnueabihf-gcc
QEMU ?= qemu-arm
HOST_CC ?= cc

.PHONY: all m4 armhf run host size clean

all: m4 armhf size

$(GEN)/paper_arm_solver.c: $(ARM_FILE)
	mkdir -p $(BUILD)
	$(FPIK_GEN) -q --precision float $(ARM_FILE) -o $(GEN)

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
