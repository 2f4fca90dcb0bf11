# Firmware builds that run on this machine. `make host` (g++); `make qemu` comes next.
BUILD ?= build
CORE := core/checksum.cpp core/cobs.cpp core/device.cpp core/link.cpp core/reference_model.cpp \
	core/storage.cpp core/pairing.cpp core/sha256.cpp core/page_ring.cpp
# -ffp-contract=off: no fused multiply-add, so host and Cortex-M3 builds compute the same bits.
CXXFLAGS_CORE := -std=c++17 -O2 -Wall -Wextra -Werror -fno-exceptions -fno-rtti -ffp-contract=off

.PHONY: host clean

host: $(BUILD)/host/ocs-device-host

$(BUILD)/host/ocs-device-host: host/main.cpp $(CORE) $(wildcard core/*.h)
	mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS_CORE) -o $@ host/main.cpp $(CORE) -lm

clean:
	rm -rf $(BUILD)

# The firmware's guards driven directly (sets no host can stage, a stalled link).
.PHONY: guards
guards: $(BUILD)/tests/guards

$(BUILD)/tests/guards: tests/guards.cpp $(CORE) $(wildcard core/*.h)
	mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS_CORE) -o $@ tests/guards.cpp $(CORE) -lm

# Cortex-M3 (the Due's core), soft-float, for QEMU's mps2-an385 board.
ARM_CXX ?= arm-none-eabi-g++
ARM_CC ?= arm-none-eabi-gcc
ARM_SIZE ?= arm-none-eabi-size
ARM_FLAGS := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft -ffunction-sections -fdata-sections
ARM_CXXFLAGS := $(CXXFLAGS_CORE) $(ARM_FLAGS) -fno-threadsafe-statics -fno-use-cxa-atexit
ARM_LDFLAGS := -T qemu/mps2_an385.ld -nostartfiles --specs=nano.specs --specs=nosys.specs \
	-Wl,--gc-sections -Wl,-Map=$(BUILD)/qemu/ocs-device.map

.PHONY: qemu qemu-bench size icount

qemu: $(BUILD)/qemu/ocs-device.elf

$(BUILD)/qemu/ocs-device.elf: qemu/main.cpp qemu/board.cpp qemu/startup.c qemu/mps2_an385.ld \
		$(CORE) $(wildcard core/*.h) qemu/board.h
	mkdir -p $(dir $@)
	$(ARM_CC) $(ARM_FLAGS) -O2 -c qemu/startup.c -o $(BUILD)/qemu/startup.o
	$(ARM_CXX) $(ARM_CXXFLAGS) $(ARM_LDFLAGS) -o $@ qemu/main.cpp qemu/board.cpp \
		$(CORE) $(BUILD)/qemu/startup.o -lm

$(BUILD)/qemu/ocs-bench.elf: qemu/bench_main.cpp qemu/board.cpp qemu/startup.c \
		qemu/mps2_an385.ld $(CORE) $(wildcard core/*.h) qemu/board.h
	mkdir -p $(dir $@)
	$(ARM_CC) $(ARM_FLAGS) -O2 -c qemu/startup.c -o $(BUILD)/qemu/startup.o
	$(ARM_CXX) $(ARM_CXXFLAGS) $(subst ocs-device.map,ocs-bench.map,$(ARM_LDFLAGS)) -o $@ \
		qemu/bench_main.cpp qemu/board.cpp $(CORE) $(BUILD)/qemu/startup.o -lm

qemu-bench: $(BUILD)/qemu/ocs-bench.elf

size: $(BUILD)/qemu/ocs-device.elf
	$(ARM_SIZE) $<

# Instructions per RM step on the Cortex-M3 (QEMU -icount: 1 ns of virtual time per instruction).
icount: $(BUILD)/qemu/ocs-bench.elf
	timeout 120 qemu-system-arm -M mps2-an385 -nographic -monitor none -icount shift=0 \
		-semihosting-config enable=on,target=native -serial stdio -kernel $<

# libFuzzer + AddressSanitizer + UBSan on the parser and handlers (clang).
FUZZ_CXX ?= clang++
FUZZ_RUNS ?= 100000

.PHONY: fuzz fuzz-build

fuzz-build: $(BUILD)/fuzz/fuzz_device

$(BUILD)/fuzz/fuzz_device: fuzz/fuzz_device.cpp $(CORE) $(wildcard core/*.h)
	mkdir -p $(dir $@)
	$(FUZZ_CXX) -std=c++17 -g -O1 -fno-exceptions -fno-rtti -ffp-contract=off \
		-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
		-o $@ fuzz/fuzz_device.cpp $(CORE)

fuzz: $(BUILD)/fuzz/fuzz_device
	mkdir -p $(BUILD)/fuzz/corpus
	$< -runs=$(FUZZ_RUNS) -max_len=512 -timeout=5 $(BUILD)/fuzz/corpus

# The board sketches compiled (not linked: nothing here implements the Arduino API)
# against stand-in headers that declare what they use (standins/README.md): the Due
# as the SAM core builds it (gnu++11, Cortex-M3), the ESP32 in arduino-esp32 3.x's
# dialect with the host compiler (no Xtensa compiler here). Warnings are errors.
SKETCH_FLAGS := -fno-exceptions -fno-rtti -Wall -Wextra -Werror
DUE_CXX := $(ARM_CXX) -std=gnu++11 -mcpu=cortex-m3 -mthumb -mfloat-abi=soft $(SKETCH_FLAGS)
ESP32_CXX := $(CXX) -std=gnu++2b $(SKETCH_FLAGS)

.PHONY: sketches
sketches: $(BUILD)/sketches/due.ok $(BUILD)/sketches/esp32.ok

$(BUILD)/sketches/due.ok: due/due.ino $(wildcard due/src/core/*) $(wildcard standins/sam/*)
	mkdir -p $(dir $@)
	$(DUE_CXX) -I standins/sam -include Arduino.h -x c++ -c due/due.ino -o $(BUILD)/sketches/due.o
	for f in due/src/core/*.cpp; do \
		$(DUE_CXX) -c $$f -o $(BUILD)/sketches/due-$$(basename $$f .cpp).o || exit 1; done
	touch $@

$(BUILD)/sketches/esp32.ok: esp32/esp32.ino $(wildcard esp32/src/core/*) \
		$(wildcard standins/esp32/*) $(wildcard standins/esp32/*/*)
	mkdir -p $(dir $@)
	$(ESP32_CXX) -I standins/esp32 -include Arduino.h -x c++ -c esp32/esp32.ino \
		-o $(BUILD)/sketches/esp32.o
	for f in esp32/src/core/*.cpp; do \
		$(ESP32_CXX) -c $$f -o $(BUILD)/sketches/esp32-$$(basename $$f .cpp).o || exit 1; done
	touch $@
