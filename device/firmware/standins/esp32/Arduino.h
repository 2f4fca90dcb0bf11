// Stand-in for arduino-esp32 3.x's Arduino.h: only what esp32/esp32.ino uses.
// Declarations only (esp32-hal.h).
#pragma once
#include <stddef.h>
#include <stdint.h>

void delay(uint32_t ms);
