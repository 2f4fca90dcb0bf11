// Stand-in for arduino-esp32 3.x's libraries/WiFi/src/WiFi.h: only what
// esp32/esp32.ino uses, with the 3.x signatures. Declarations only, each class beside
// the upstream file it must match.
#pragma once
#include <stddef.h>
#include <stdint.h>

// libraries/Network/src/NetworkClient.h
class NetworkClient {
 public:
  NetworkClient();
  NetworkClient(const NetworkClient&);
  NetworkClient& operator=(const NetworkClient&);
  ~NetworkClient();
  int available();
  int read(uint8_t* buf, size_t size);
  uint8_t connected();
  int fd() const;
  void stop();
  int setNoDelay(bool nodelay);
  operator bool();
};
using WiFiClient = NetworkClient;  // libraries/WiFi/src/WiFi.h

// libraries/Network/src/NetworkServer.h
class NetworkServer {
 public:
  explicit NetworkServer(uint16_t port = 80, uint8_t max_clients = 4);
  void begin(uint16_t port = 0);
  void setNoDelay(bool nodelay);
  bool hasClient();
  void end();
  NetworkClient accept();
};
using WiFiServer = NetworkServer;  // libraries/WiFi/src/WiFi.h

// libraries/WiFi/src/WiFi.h, with softAP from libraries/WiFi/src/WiFiAP.h
class WiFiClass {
 public:
  // Only the leading parameters every 3.x release has: the trailing ones (channel,
  // hidden, connections, FTM, then the auth mode and cipher of later releases) differ,
  // so a call that passes them fails here.
  bool softAP(const char* ssid, const char* passphrase = nullptr);
  bool softAPdisconnect(bool wifioff = false);  // libraries/WiFi/src/WiFiAP.h
  void persistent(bool persistent);  // libraries/WiFi/src/WiFiGeneric.h
};
extern WiFiClass WiFi;
