// Stand-in for arduino-esp32 3.x's libraries/ESPmDNS/src/ESPmDNS.h: only what
// esp32/esp32.ino uses. Declarations only.
#pragma once
#include <stdint.h>

class MDNSResponder {
 public:
  bool begin(const char* hostName);
  void end();
  // Declared void here: with const char* arguments these return bool in some 3.x
  // releases and void in others, so the sketch must not use what they return.
  void addService(const char* service, const char* proto, uint16_t port);
  void addServiceTxt(const char* name, const char* proto, const char* key, const char* value);
};
extern MDNSResponder MDNS;
