// Stand-in for ESP-IDF 5.x's esp_task_wdt.h: only what esp32/esp32.ino uses.
#pragma once
#include <stdint.h>

typedef int esp_err_t;
typedef void* TaskHandle_t;
typedef struct {
  uint32_t timeout_ms;
  uint32_t idle_core_mask;
  bool trigger_panic;
} esp_task_wdt_config_t;

extern "C" {
esp_err_t esp_task_wdt_reconfigure(const esp_task_wdt_config_t* config);
esp_err_t esp_task_wdt_add(TaskHandle_t task_handle);
esp_err_t esp_task_wdt_reset(void);
}
