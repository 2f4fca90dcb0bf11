# Firmware builds that run on this machine. `make host` (g++); `make qemu` comes next.
BUILD ?= build
CORE := core/checksum.cpp core/cobs.cpp core/device.cpp core/reference_model.cpp
CXXFLAGS_CORE := -std=c++17 -O2 -Wall -Wextra -Werror -fno-exceptions -fno-rtti

.PHONY: host clean

host: $(BUILD)/host/ocs-device-host

$(BUILD)/host/ocs-device-host: host/main.cpp $(CORE) $(wildcard core/*.h)
	mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS_CORE) -o $@ host/main.cpp $(CORE) -lm

clean:
	rm -rf $(BUILD)
