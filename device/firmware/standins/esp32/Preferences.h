// Stand-in for arduino-esp32 3.x's libraries/Preferences/src/Preferences.h (NVS): only
// what esp32/esp32.ino uses. Declarations only.
#pragma once
#include <stddef.h>

class Preferences {
 public:
  Preferences();
  ~Preferences();
  bool begin(const char* name, bool readOnly = false, const char* partition_label = nullptr);
  size_t putBytes(const char* key, const void* value, size_t len);
  size_t getBytesLength(const char* key);
  size_t getBytes(const char* key, void* buf, size_t maxLen);
};
