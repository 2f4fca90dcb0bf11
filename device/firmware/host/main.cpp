// Host build of the firmware: the portable core served on a pseudo-terminal (the
// Due's USB serial) or a TCP port (the ESP32's WiFi transport), on this machine.
//
//   ocs-device-host --pty            prints the slave tty path, serves it
//   ocs-device-host --tcp PORT       prints socket://127.0.0.1:PORT (PORT 0: any free)
//
// The first line on stdout is the URL to connect to; then it serves until killed.
// TCP: one connection holds the unit; a second one meanwhile is answered NAK busy.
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

constexpr uint64_t kWriteTimeoutUs = static_cast<uint64_t>(ocs::proto::model::kWriteTimeoutS * 1e6);
constexpr uint64_t kIdleTimeoutUs = static_cast<uint64_t>(ocs::proto::model::kIdleTimeoutS * 1e6);
constexpr uint64_t kGuestTimeoutUs = static_cast<uint64_t>(ocs::proto::model::kGuestTimeoutS * 1e6);
constexpr int kSendBufferBytes = 16384;  // Linux doubles it: 32 KB in flight at most

// Writes whole frames to a non-blocking fd, waiting for room until a deadline
// (kWriteTimeoutS per frame): a reader that stops reading costs the unit that
// long once, then its stream is dropped. A frame cut short marks the link, and the
// next write starts with a 0x00 so that the reader resynchronises there.
class FdSink : public ocs::Sink {
 public:
  int fd = -1;
  bool cut = false;

  bool write(const uint8_t* data, size_t n) override {
    if (fd < 0) return false;
    const uint64_t deadline = now_us() + kWriteTimeoutUs;
    if (cut) {
      static const uint8_t delimiter = 0;
      size_t done = 0;
      if (!put(&delimiter, 1, deadline, done)) return false;
      cut = false;
    }
    size_t done = 0;
    const bool ok = put(data, n, deadline, done);
    if (!ok && done > 0) cut = true;
    return ok;
  }

 private:
  bool put(const uint8_t* data, size_t n, uint64_t deadline, size_t& done) {
    while (done < n) {
      const ssize_t w = ::write(fd, data + done, n - done);
      if (w > 0) { done += static_cast<size_t>(w); continue; }
      if (w < 0 && errno != EAGAIN && errno != EINTR) return false;
      const uint64_t now = now_us();
      if (now >= deadline) return false;  // the reader is gone or stuck: drop
      pollfd p{fd, POLLOUT, 0};
      poll(&p, 1, static_cast<int>((deadline - now + 999) / 1000));
    }
    return true;
  }
};

int set_nonblocking(int fd) { return fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

int poll_timeout_ms(const ocs::Device& dev) {
  const int64_t due = dev.next_due_us(now_us());
  if (due < 0) return 200;
  return static_cast<int>(due / 1000);
}

// Serves the pty until stopped: a serial line has no connections, the host's
// SESSION message starts a session.
void serve_pty(ocs::Device& dev, int fd) {
  uint8_t buf[512];
  while (!g_stop) {
    pollfd p{fd, POLLIN, 0};
    const int ready = poll(&p, 1, poll_timeout_ms(dev));
    if (ready < 0 && errno != EINTR) return;
    if (p.revents & POLLIN) {
      const ssize_t r = read(fd, buf, sizeof buf);
      if (r > 0) dev.feed(buf, static_cast<size_t>(r), now_us());
    }
    dev.poll(now_us());
  }
}

// A second TCP connection while one holds the unit: its reads (HELLO, STATUS) are
// answered, anything else NAK busy; after the first refusal it is shut for writing
// and drained until it closes (a close with unread bytes would reset it and lose
// the answer). It lasts kGuestTimeoutS at most.
struct Guest {
  int fd = -1;
  bool answered = false;  // refused once: nothing more is read from it
  uint64_t deadline_us = 0;
  ocs::FrameBuffer rx;
  FdSink sink;

  void open(int other, uint64_t now) {
    set_nonblocking(other);
    fd = sink.fd = other;
    sink.cut = false;
    answered = false;
    deadline_us = now + kGuestTimeoutUs;
    rx.clear();
  }
  void close_it() {
    if (fd < 0) return;
    uint8_t buf[512];
    while (read(fd, buf, sizeof buf) > 0) {
      // drained: a close with unread bytes would reset the connection, answer and all
    }
    close(fd);
    fd = sink.fd = -1;
  }
  void on_readable(ocs::Device& dev) {
    uint8_t buf[512];
    const ssize_t r = read(fd, buf, sizeof buf);
    if (r < 0 && (errno == EAGAIN || errno == EINTR)) return;
    if (r <= 0) return close_it();
    if (!answered && dev.serve_guest(rx, buf, static_cast<size_t>(r), sink) > 0) {
      answered = true;
      shutdown(fd, SHUT_WR);
    }
  }
};

// Serves one TCP connection until it hangs up, or stays silent for kIdleTimeoutS
// while nothing runs (a peer that vanished without closing cannot hold the unit).
// Returns a guest not answered yet: the next holder (its partial frame in `rx`).
int serve_tcp(ocs::Device& dev, int fd, int listen_fd, ocs::FrameBuffer& rx) {
  uint8_t buf[512];
  Guest guest;
  uint64_t active_us = now_us();
  while (!g_stop) {
    // While a guest is being answered, later connections wait in the backlog.
    pollfd fds[3] = {{fd, POLLIN, 0}, {guest.fd < 0 ? listen_fd : -1, POLLIN, 0},
                     {guest.fd, POLLIN, 0}};
    int timeout = poll_timeout_ms(dev);
    if (guest.fd >= 0) timeout = timeout < 50 ? timeout : 50;
    const int ready = poll(fds, 3, timeout);
    if (ready < 0 && errno != EINTR) break;
    uint64_t now = now_us();
    // The holder first: when it has just hung up, the next connection is its
    // successor, not a guest (it waits in the backlog for the accept loop).
    if (fds[0].revents & POLLIN) {
      const ssize_t r = read(fd, buf, sizeof buf);
      if (r == 0 || (r < 0 && errno != EAGAIN && errno != EINTR)) break;
      if (r > 0) {
        dev.feed(buf, static_cast<size_t>(r), now);
        active_us = now;
      }
    } else if (fds[0].revents & (POLLHUP | POLLERR)) {
      break;
    }
    if (guest.fd >= 0 && (fds[2].revents & (POLLIN | POLLHUP | POLLERR))) guest.on_readable(dev);
    if (guest.fd >= 0 && now >= guest.deadline_us) guest.close_it();
    if (fds[1].revents & POLLIN) {
      const int other = accept(listen_fd, nullptr, nullptr);
      if (other >= 0) guest.open(other, now);
    }
    dev.poll(now_us());
    now = now_us();
    if (dev.busy()) active_us = now;
    else if (now - active_us > kIdleTimeoutUs) break;
  }
  if (guest.fd >= 0 && !guest.answered && !g_stop) {
    rx = guest.rx;
    return guest.fd;
  }
  guest.close_it();
  return -1;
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
  serve_pty(dev, master);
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
  int next = -1;  // a guest left unanswered when its holder hung up: it holds the unit now
  ocs::FrameBuffer next_rx;
  while (!g_stop) {
    int client = next;
    next = -1;
    if (client < 0) {
      pollfd p{ls, POLLIN, 0};
      if (poll(&p, 1, 200) <= 0) continue;
      client = accept(ls, nullptr, nullptr);
      if (client < 0) continue;
      next_rx.clear();
    }
    setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    // A unit's TCP send buffer is small (lwIP on the ESP32: a few KB), not the
    // megabytes Linux would grow it to: a reader that stops reading stalls the
    // unit's writes within kilobytes here too, as it would there.
    const int sndbuf = kSendBufferBytes;
    setsockopt(client, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
    set_nonblocking(client);
    dev.reset_link();  // a connection starts with a clean parser (the ESP32 sketch too)
    if (next_rx.len > 0) dev.feed(next_rx.bytes, next_rx.len, now_us());  // (no delimiter yet)
    sink.fd = client;
    sink.cut = false;
    next = serve_tcp(dev, client, ls, next_rx);
    dev.reset_link();  // a stream belongs to its connection: it ends with it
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
