# Firmware builds that run on this machine: `make host` (g++), `make qemu` (Cortex-M3 for QEMU),
# `make guards`, `make fuzz`, `make sketches`, `make due` (the real SAM core), and
# `make library` (the core as an Arduino library's ZIP).
BUILD ?= build
# The portable core is one Arduino library, OcsCore (library.properties, its sources in
# src/: the header OcsCore.h that names it, the rest in src/ocs/), and every build here
# compiles that one copy, with its src/ on the include path as the Arduino build puts it.
LIBRARY := OcsCore
LIB_SRC := $(LIBRARY)/src
CORE := $(addprefix $(LIB_SRC)/ocs/,checksum.cpp cobs.cpp device.cpp link.cpp \
	reference_model.cpp storage.cpp pairing.cpp sha256.cpp page_ring.cpp)
HEADER := $(LIB_SRC)/ocs/protocol_generated.h
CORE_HEADERS := $(sort $(LIB_SRC)/OcsCore.h $(wildcard $(LIB_SRC)/ocs/*.h) $(HEADER))

# In a clone (pyproject.toml two folders up, as device.emulator tells one), the header is
# generated again from ../spec.py before anything is compiled when spec.py, codegen.py or
# the sim modules spec.py reads its bounds, defaults and air from (../../sim/*.py) are
# newer than it: `python -m device.codegen` from the repository's root, with the
# clone's .venv if it has one (the top Makefile passes its own PYTHON). An installed
# package carries spec.py too, but no pyproject.toml there: its header is built as it
# is (REGENERATE= does the same in a clone).
REGENERATE ?= $(if $(wildcard ../../pyproject.toml),yes)
PYTHON ?= $(firstword $(wildcard $(abspath ../../.venv/bin/python)) python3)
# -ffp-contract=off: no fused multiply-add, so host and Cortex-M3 builds compute the same bits.
# WERROR: warnings are errors here; an installed package builds with the user's own g++,
# whose newer warnings must not stop the emulator (device.emulator passes WERROR=).
WERROR ?= -Werror
CXXFLAGS_CORE := -std=c++17 -O2 -Wall -Wextra $(WERROR) -fno-exceptions -fno-rtti -ffp-contract=off \
	-I $(LIB_SRC)

.PHONY: host clean

host: $(BUILD)/host/ocs-device-host

$(BUILD)/host/ocs-device-host: host/main.cpp $(CORE) $(CORE_HEADERS)
	mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS_CORE) -o $@ host/main.cpp $(CORE) -lm

clean:
	rm -rf $(BUILD)

# The header generated again (a clone only: REGENERATE above). codegen writes only what
# changed; the header is touched when it is older than one of its sources still, so the
# rule fires once per change of them.
ifneq ($(REGENERATE),)
$(HEADER): ../spec.py ../codegen.py $(wildcard ../../sim/*.py)
	@cd ../.. && if $(PYTHON) -c "import pydantic, numpy" 2>/dev/null; then \
		$(PYTHON) -m device.codegen; \
	else echo "warning: $(PYTHON) lacks the project's packages: the header is built as" \
		"committed (run make at the top of the clone first to check it)"; fi
	@for f in $^; do test $@ -nt $$f || { touch $@; break; }; done
endif

# The firmware's guards driven directly (sets no host can stage, a stalled link).
.PHONY: guards
guards: $(BUILD)/tests/guards

$(BUILD)/tests/guards: tests/guards.cpp $(CORE) $(CORE_HEADERS)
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
		$(CORE) $(CORE_HEADERS) qemu/board.h
	mkdir -p $(dir $@)
	$(ARM_CC) $(ARM_FLAGS) -O2 -c qemu/startup.c -o $(BUILD)/qemu/startup.o
	$(ARM_CXX) $(ARM_CXXFLAGS) $(ARM_LDFLAGS) -o $@ qemu/main.cpp qemu/board.cpp \
		$(CORE) $(BUILD)/qemu/startup.o -lm

$(BUILD)/qemu/ocs-bench.elf: qemu/bench_main.cpp qemu/board.cpp qemu/startup.c \
		qemu/mps2_an385.ld $(CORE) $(CORE_HEADERS) qemu/board.h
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

$(BUILD)/fuzz/fuzz_device: fuzz/fuzz_device.cpp $(CORE) $(CORE_HEADERS)
	mkdir -p $(dir $@)
	$(FUZZ_CXX) -std=c++17 -g -O1 -fno-exceptions -fno-rtti -ffp-contract=off -I $(LIB_SRC) \
		-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
		-o $@ fuzz/fuzz_device.cpp $(CORE)

fuzz: $(BUILD)/fuzz/fuzz_device
	mkdir -p $(BUILD)/fuzz/corpus
	$< -runs=$(FUZZ_RUNS) -max_len=512 -timeout=5 $(BUILD)/fuzz/corpus

# The ESP32 sketch compiled (not linked: nothing here implements the Arduino API)
# against stand-in headers that declare what it uses (standins/README.md), in
# arduino-esp32 3.x's dialect with the host compiler (no Xtensa compiler here), and
# the library's every source as the Arduino build compiles a library's (src/ and its
# folders, with the core's and the library's include paths). Warnings are errors.
# (The Due's is built whole against its real core: `make due`.)
SKETCH_FLAGS := -fno-exceptions -fno-rtti -Wall -Wextra -Werror
ESP32_CXX := $(CXX) -std=gnu++2b $(SKETCH_FLAGS) -I standins/esp32 -I $(LIB_SRC)
LIBRARY_SOURCES := $(sort $(wildcard $(LIB_SRC)/*.cpp $(LIB_SRC)/*/*.cpp))

.PHONY: sketches
sketches: $(BUILD)/sketches/esp32.ok

$(BUILD)/sketches/esp32.ok: esp32/esp32.ino $(LIBRARY_SOURCES) $(CORE_HEADERS) \
		$(wildcard standins/esp32/*) $(wildcard standins/esp32/*/*)
	mkdir -p $(BUILD)/sketches/libraries/$(LIBRARY)
	$(ESP32_CXX) -include Arduino.h -x c++ -c esp32/esp32.ino -o $(BUILD)/sketches/esp32.o
	for f in $(patsubst $(LIB_SRC)/%,%,$(LIBRARY_SOURCES)); do \
		mkdir -p $(BUILD)/sketches/libraries/$(LIBRARY)/$$(dirname $$f) && \
		$(ESP32_CXX) -c $(LIB_SRC)/$$f -o $(BUILD)/sketches/libraries/$(LIBRARY)/$$f.o \
		|| exit 1; done
	touch $@

# The library as the Arduino IDE's "Add .ZIP Library" and `arduino-cli lib install
# --zip-path` take it: one folder named after it, library.properties and src/ inside.
.PHONY: library
library: $(BUILD)/$(LIBRARY).zip

$(BUILD)/$(LIBRARY).zip: $(LIBRARY)/library.properties $(LIBRARY_SOURCES) $(CORE_HEADERS)
	mkdir -p $(dir $@)
	rm -f $@
	$(PYTHON) -m zipfile -c $@ $(LIBRARY)

# The Due image, linked against the real Arduino SAM core as its platform.txt and
# boards.txt build it (the Due's native USB port board, arduino_due_x): the core's
# sources and the variant archived, the sketch and the library OcsCore compiled as it
# compiles a sketch and a library (warnings from them are errors; the core's are its
# own, built as the IDE's default builds them), linked with libsam and the variant's
# flash.ld.
# SAM_CORE: the core's folder; by default the first that holds it of ../shared beside the
# clone and where the Arduino IDE's Boards Manager installs it (`make sam-core` says).
SAM_CORE_VERSION := 1.6.12
SAM_CORE_CANDIDATES := $(abspath ../../../shared/arduino-sam-$(SAM_CORE_VERSION)) \
	$(HOME)/.arduino15/packages/arduino/hardware/sam/$(SAM_CORE_VERSION)
SAM_CORE ?= $(firstword $(foreach d,$(SAM_CORE_CANDIDATES),$(if $(wildcard $(d)/platform.txt),$(d))) \
	$(lastword $(SAM_CORE_CANDIDATES)))
DUE_BUILD := $(BUILD)/due
ARM_AR ?= arm-none-eabi-ar
ARM_OBJCOPY ?= arm-none-eabi-objcopy
SAM_CORE_DIR := $(SAM_CORE)/cores/arduino
SAM_VARIANT := $(SAM_CORE)/variants/arduino_due_x
SAM_SYSTEM := $(SAM_CORE)/system
# runtime.ide.version: the Arduino IDE 1.8.19's, as arduino-cli passes it.
DUE_DEFINES := -mcpu=cortex-m3 -mthumb -DF_CPU=84000000L -DARDUINO=10819 -DARDUINO_SAM_DUE \
	-DARDUINO_ARCH_SAM -D__SAM3X8E__ -DUSB_VID=0x2341 -DUSB_PID=0x003e -DUSBCON \
	'-DUSB_MANUFACTURER="Arduino LLC"' '-DUSB_PRODUCT="Arduino Due"'
SAM_INCLUDE_DIRS = "$(SAM_SYSTEM)/libsam" "$(SAM_SYSTEM)/CMSIS/CMSIS/Include/" \
	"$(SAM_SYSTEM)/CMSIS/Device/ATMEL/" "$(SAM_CORE_DIR)" "$(SAM_VARIANT)"
# The core's headers are system headers to the project's files: their warnings are its own.
DUE_INCLUDES = $(addprefix -I,$(SAM_INCLUDE_DIRS))
DUE_OWN_INCLUDES = $(addprefix -isystem ,$(SAM_INCLUDE_DIRS))
DUE_C = arm-none-eabi-gcc -c -g -Os -std=gnu11 -ffunction-sections -fdata-sections -nostdlib \
	--param max-inline-insns-single=500 -Dprintf=iprintf -MMD $(DUE_DEFINES) $(DUE_INCLUDES)
DUE_CPP_FLAGS := -c -g -Os -std=gnu++11 -ffunction-sections -fdata-sections -nostdlib \
	-fno-threadsafe-statics --param max-inline-insns-single=500 -fno-rtti -fno-exceptions -MMD \
	$(DUE_DEFINES)
DUE_CPP = arm-none-eabi-g++ $(DUE_CPP_FLAGS) $(DUE_INCLUDES)
# -MP: a header of ours that moves or goes away leaves no dependency make cannot meet.
DUE_OWN_CPP = arm-none-eabi-g++ $(DUE_CPP_FLAGS) -MP $(DUE_OWN_INCLUDES) "-I$(LIB_SRC)" \
	-Wall -Wextra -Werror
DUE_S = arm-none-eabi-gcc -c -g -x assembler-with-cpp -MMD $(DUE_DEFINES) $(DUE_INCLUDES)
SAM_SOURCES = $(shell cd $(SAM_CORE) 2>/dev/null && find cores/arduino variants/arduino_due_x \
	\( -name '*.c' -o -name '*.cpp' -o -name '*.S' \) | sort)
SAM_OBJECTS = $(patsubst %,$(DUE_BUILD)/sam/%.o,$(SAM_SOURCES))
# The sketch's and the library's objects where the Arduino build puts them (sketch/,
# libraries/NAME/PATH.o), the library's linked as objects after the sketch's, as it links
# them.
DUE_OWN := $(DUE_BUILD)/sketch/due.ino.cpp.o \
	$(patsubst $(LIB_SRC)/%,$(DUE_BUILD)/libraries/$(LIBRARY)/%.o,$(LIBRARY_SOURCES))

# Checked before anything is compiled: one line, not a compiler's flood.
ifneq ($(filter due,$(MAKECMDGOALS)),)
ifneq ($(words $(wildcard $(SAM_CORE)/platform.txt $(SAM_VARIANT)/libsam_sam3x8e_gcc_rel.a)),2)
$(error SAM_CORE: no Arduino SAM core $(SAM_CORE_VERSION) at $(SAM_CORE) (give SAM_CORE=DIR, the folder with platform.txt))
endif
ifeq ($(shell grep -sx 'version=$(SAM_CORE_VERSION)' $(SAM_CORE)/platform.txt),)
$(error SAM_CORE: $(SAM_CORE) is not the Arduino SAM core $(SAM_CORE_VERSION) (its platform.txt says another version))
endif
endif

.PHONY: due sam-core
due: $(DUE_BUILD)/due.bin
	arm-none-eabi-size -A $(DUE_BUILD)/due.elf

sam-core:
	@echo $(SAM_CORE)

# Every object is built again when the core's folder or this Makefile (the flags)
# changes, and when a header it included changed (the compilers' -MMD files).
DUE_STAMP := $(DUE_BUILD)/sam-core.txt
$(DUE_STAMP): FORCE
	@mkdir -p $(dir $@)
	@printf '%s\n' "$(SAM_CORE)" | cmp -s - $@ || printf '%s\n' "$(SAM_CORE)" > $@
.PHONY: FORCE
FORCE:
-include $(SAM_OBJECTS:.o=.d) $(DUE_OWN:.o=.d)
$(SAM_OBJECTS) $(DUE_OWN): $(DUE_STAMP) Makefile

$(DUE_BUILD)/sam/%.c.o: $(SAM_CORE)/%.c
	@mkdir -p $(dir $@)
	$(DUE_C) "$<" -o "$@"
$(DUE_BUILD)/sam/%.cpp.o: $(SAM_CORE)/%.cpp
	@mkdir -p $(dir $@)
	$(DUE_CPP) "$<" -o "$@"
$(DUE_BUILD)/sam/%.S.o: $(SAM_CORE)/%.S
	@mkdir -p $(dir $@)
	$(DUE_S) "$<" -o "$@"

$(DUE_BUILD)/core.a: $(SAM_OBJECTS)
	rm -f $@
	for o in $^; do $(ARM_AR) rcs $@ $$o || exit 1; done

# The sketch as the Arduino builder compiles it: Arduino.h first, as C++; the library's
# sources as it compiles a library's, with the same flags.
$(DUE_BUILD)/sketch/due.ino.cpp.o: due/due.ino $(CORE_HEADERS)
	@mkdir -p $(dir $@)
	$(DUE_OWN_CPP) -include Arduino.h -x c++ due/due.ino -o $@
$(DUE_BUILD)/libraries/$(LIBRARY)/%.cpp.o: $(LIB_SRC)/%.cpp $(CORE_HEADERS)
	@mkdir -p $(dir $@)
	$(DUE_OWN_CPP) $< -o $@

$(DUE_BUILD)/due.elf: $(DUE_OWN) $(DUE_BUILD)/core.a
	arm-none-eabi-gcc -mcpu=cortex-m3 -mthumb -Os -Wl,--gc-sections \
		"-T$(SAM_VARIANT)/linker_scripts/gcc/flash.ld" "-Wl,-Map,$(DUE_BUILD)/due.map" \
		-o $@ "-L$(DUE_BUILD)" -Wl,--cref -Wl,--check-sections -Wl,--gc-sections \
		-Wl,--entry=Reset_Handler -Wl,--unresolved-symbols=report-all -Wl,--warn-common \
		-Wl,--warn-section-align -Wl,--start-group -u _sbrk -u link -u _close -u _fstat \
		-u _isatty -u _lseek -u _read -u _write -u _exit -u kill -u _getpid \
		$(DUE_OWN) "$(SAM_VARIANT)/libsam_sam3x8e_gcc_rel.a" $(DUE_BUILD)/core.a \
		-Wl,--end-group -lm -lgcc

$(DUE_BUILD)/due.bin: $(DUE_BUILD)/due.elf
	$(ARM_OBJCOPY) -O binary $< $@
