// Stand-in for ESP-IDF 5.x's components/esp_system/include/esp_task_wdt.h: only what
// esp32/esp32.ino uses. (esp_err_t and TaskHandle_t are esp_err.h's and FreeRTOS's.)
#pragma once
#include <stdint.h>

typedef int esp_err_t;
#define ESP_ERR_INVALID_STATE 0x103  // components/esp_common/include/esp_err.h
typedef void* TaskHandle_t;
typedef struct {
  uint32_t timeout_ms;
  uint32_t idle_core_mask;
  bool trigger_panic;
} esp_task_wdt_config_t;

extern "C" {
// Both in every 5.x: init when the watchdog is not running (ESP_ERR_INVALID_STATE
// otherwise), reconfigure when it is (the core may have started it).
esp_err_t esp_task_wdt_init(const esp_task_wdt_config_t* config);
esp_err_t esp_task_wdt_reconfigure(const esp_task_wdt_config_t* config);
esp_err_t esp_task_wdt_add(TaskHandle_t task_handle);
esp_err_t esp_task_wdt_reset(void);
}
