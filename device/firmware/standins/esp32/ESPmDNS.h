// Stand-in for arduino-esp32 3.x's ESPmDNS.h (libraries/ESPmDNS): only what
// esp32/esp32.ino uses. Declarations only.
#pragma once
#include <stdint.h>

class MDNSResponder {
 public:
  bool begin(const char* hostName);
  void end();
  bool addService(const char* service, const char* proto, uint16_t port);
  bool addServiceTxt(const char* name, const char* proto, const char* key, const char* value);
};
extern MDNSResponder MDNS;
