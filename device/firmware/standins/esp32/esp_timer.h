// Stand-in for ESP-IDF 5.x's components/esp_timer/include/esp_timer.h: only what
// esp32/esp32.ino uses.
#pragma once
#include <stdint.h>

extern "C" int64_t esp_timer_get_time(void);
