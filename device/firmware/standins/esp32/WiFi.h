// Stand-in for arduino-esp32 3.x's WiFi.h (libraries/WiFi, libraries/Network): only
// what esp32/esp32.ino uses, with the 3.x signatures. Declarations only.
#pragma once
#include <stddef.h>
#include <stdint.h>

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
using WiFiClient = NetworkClient;

class NetworkServer {
 public:
  explicit NetworkServer(uint16_t port = 80, uint8_t max_clients = 4);
  void begin(uint16_t port = 0);
  void setNoDelay(bool nodelay);
  bool hasClient();
  void end();
  NetworkClient accept();
};
using WiFiServer = NetworkServer;

class WiFiClass {
 public:
  bool softAP(const char* ssid, const char* passphrase = nullptr, int channel = 1,
              int ssid_hidden = 0, int max_connection = 4, bool ftm_responder = false);
  bool softAPdisconnect(bool wifioff = false);
  void persistent(bool persistent);
};
extern WiFiClass WiFi;
