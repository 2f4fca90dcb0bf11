// Host build of the firmware: the portable core served on a pseudo-terminal (the
// Due's USB serial) or a TCP port (the ESP32's WiFi transport), on this machine.
//
//   ocs-device-host --pty            prints the slave tty path, serves it
//   ocs-device-host --tcp PORT       prints socket://127.0.0.1:PORT (PORT 0: any free)
//
// The first line on stdout is the URL to connect to; then it serves until killed.
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "../core/device.h"

#ifndef OCS_FIRMWARE_VERSION
#define OCS_FIRMWARE_VERSION "0.1.0"
#endif

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

uint64_t now_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

// Writes whole frames to a non-blocking fd, waiting for room up to a second.
class FdSink : public ocs::Sink {
 public:
  int fd = -1;
  bool write(const uint8_t* data, size_t n) override {
    size_t done = 0;
    while (fd >= 0 && done < n) {
      const ssize_t w = ::write(fd, data + done, n - done);
      if (w > 0) { done += static_cast<size_t>(w); continue; }
      if (w < 0 && errno != EAGAIN && errno != EINTR) return false;
      pollfd p{fd, POLLOUT, 0};
      if (poll(&p, 1, 1000) <= 0) return false;  // the reader is gone or stuck: drop
    }
    return done == n;
  }
};

int set_nonblocking(int fd) { return fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

int poll_timeout_ms(const ocs::Device& dev) {
  const int64_t due = dev.next_due_us(now_us());
  if (due < 0) return 200;
  return static_cast<int>(due / 1000);
}

// Serves one open link until it closes (TCP) or forever (pty). Returns on hang-up.
void serve(ocs::Device& dev, int fd, int listen_fd) {
  uint8_t buf[512];
  while (!g_stop) {
    pollfd fds[2] = {{fd, POLLIN, 0}, {listen_fd, POLLIN, 0}};
    if (dev.streaming() && dev.next_due_us(now_us()) == 0) fds[0].events |= POLLOUT;
    const int ready = poll(fds, listen_fd >= 0 ? 2 : 1, poll_timeout_ms(dev));
    if (ready < 0 && errno != EINTR) return;
    if (listen_fd >= 0 && (fds[1].revents & POLLIN)) return;  // a new client replaces this one
    if (fds[0].revents & POLLIN) {
      const ssize_t r = read(fd, buf, sizeof buf);
      if (r == 0 || (r < 0 && errno != EAGAIN && errno != EINTR)) return;
      if (r > 0) dev.feed(buf, static_cast<size_t>(r), now_us());
    } else if (fds[0].revents & (POLLHUP | POLLERR)) {
      return;
    }
    dev.poll(now_us());
  }
}

int run_pty(ocs::Device& dev, FdSink& sink) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) return perror("pty"), 1;
  const char* path = ptsname(master);
  // Hold the slave open in raw mode: no line discipline may touch 0x0D, 0x03, 0x13...
  const int slave = open(path, O_RDWR | O_NOCTTY);
  termios tio;
  if (slave < 0 || tcgetattr(slave, &tio) != 0) return perror("pty slave"), 1;
  cfmakeraw(&tio);
  tcsetattr(slave, TCSANOW, &tio);
  set_nonblocking(master);
  printf("%s\n", path);
  fflush(stdout);
  sink.fd = master;
  while (!g_stop) serve(dev, master, -1);
  return 0;
}

int run_tcp(ocs::Device& dev, FdSink& sink, int port) {
  const int ls = socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  setsockopt(ls, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (bind(ls, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || listen(ls, 1) != 0)
    return perror("tcp"), 1;
  socklen_t len = sizeof addr;
  getsockname(ls, reinterpret_cast<sockaddr*>(&addr), &len);
  printf("socket://127.0.0.1:%d\n", ntohs(addr.sin_port));
  fflush(stdout);
  while (!g_stop) {
    pollfd p{ls, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const int client = accept(ls, nullptr, nullptr);
    if (client < 0) continue;
    setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    set_nonblocking(client);
    dev.reset_link();  // as the ESP32 sketch does for each new client
    sink.fd = client;
    serve(dev, client, ls);
    sink.fd = -1;
    close(client);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  signal(SIGPIPE, SIG_IGN);
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  setvbuf(stdout, nullptr, _IOLBF, 0);
  if (argc == 2 && strcmp(argv[1], "--pty") == 0) {
    static FdSink sink;
    static ocs::Device dev(OCS_FIRMWARE_VERSION, "host-pty", sink);
    return run_pty(dev, sink);
  }
  if (argc == 3 && strcmp(argv[1], "--tcp") == 0) {
    static FdSink sink;
    static ocs::Device dev(OCS_FIRMWARE_VERSION, "host-tcp", sink);
    return run_tcp(dev, sink, atoi(argv[2]));
  }
  fprintf(stderr, "usage: %s --pty | --tcp PORT\n", argv[0]);
  return 2;
}
