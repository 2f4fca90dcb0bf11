// Stand-in for ESP-IDF 5.x's components/esp_hw_support/include/esp_random.h: only what
// esp32/esp32.ino uses.
#pragma once
#include <stddef.h>

extern "C" void esp_fill_random(void* buf, size_t len);
