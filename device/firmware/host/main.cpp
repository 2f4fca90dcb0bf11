// Host build of the firmware: the portable core served on a pseudo-terminal (the
// Due's USB serial) or a TCP port (the ESP32's WiFi transport), on this machine.
//
//   ocs-device-host --pty [--storage FILE] [--pairing FILE]
//        prints the slave tty path, serves it: the USB serial link (PAIR, WIFI taken)
//   ocs-device-host --tcp PORT [IDLE_S] [--storage FILE] [--pairing FILE]
//        prints socket://127.0.0.1:PORT (PORT 0: any free): the network link; IDLE_S:
//        the idle holder's timeout (for tests)
//   --storage FILE: the unit's flash, its committed set across restarts
//   --pairing FILE: the unit's NVS, its pairing record. A paired record makes the TCP
//        link paired (COMMIT and START signed); without one the TCP link is unpaired.
//
// The first line on stdout is the URL to connect to; then it serves until killed.
// TCP: the sessions of ocs/link.h, the ESP32's too (one connection holds the unit).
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
#include <sys/random.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "ocs/device.h"
#include "ocs/link.h"

#ifndef OCS_FIRMWARE_VERSION
#define OCS_FIRMWARE_VERSION "0.2.0"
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
// A unit's TCP send buffer is small (lwIP on the ESP32: a few KB), not the megabytes
// Linux would grow it to: a reader that stops reading stalls the unit's writes
// within kilobytes here too, as it would there. (Linux doubles it: 32 KB.)
constexpr int kSendBufferBytes = 16384;
constexpr int kSegmentBytes = 1460;

int set_nonblocking(int fd) { return fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

// A non-blocking file descriptor: a TCP connection or the pty's master side.
class FdChannel : public ocs::Channel {
 public:
  int fd = -1;

  long read_some(uint8_t* buf, size_t n) override {
    const ssize_t r = read(fd, buf, n);
    if (r > 0) return static_cast<long>(r);
    if (r < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    return -1;  // end of file, or an error: closed
  }
  long write_some(const uint8_t* data, size_t n) override {
    const ssize_t w = ::write(fd, data, n);
    if (w >= 0) return static_cast<long>(w);
    // No room now, or closed (EPIPE, ECONNRESET): a dead socket is not waited on.
    return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
  }
  void wait_writable(uint32_t max_us) override {
    pollfd p{fd, POLLOUT, 0};
    poll(&p, 1, static_cast<int>((max_us + 999) / 1000));
  }
  void shutdown_write() override { shutdown(fd, SHUT_WR); }
  void close() override {
    uint8_t buf[512];
    for (int i = 0; i < 16 && read(fd, buf, sizeof buf) > 0; ++i) {
      // drained (bounded): a close with unread bytes resets the connection, answer and all
    }
    ::close(fd);
    fd = -1;
  }
};

// The board's flash, as a file: the record is written whole to FILE.tmp and renamed
// over FILE, so a kill mid-write leaves the old record (the CRC covers the rest).
class FileStorage : public ocs::Storage {
 public:
  const char* path = nullptr;

  bool read(uint8_t* data, size_t n) override {
    FILE* f = fopen(path, "rb");
    if (f == nullptr) return false;  // nothing stored
    const size_t got = fread(data, 1, n, f);
    const bool longer = fgetc(f) != EOF;
    fclose(f);
    if (got != n || longer) memset(data, 0, n);  // there, but not a record: discarded
    return true;
  }
  bool write(const uint8_t* data, size_t n) override {
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= static_cast<int>(sizeof tmp)) return false;
    FILE* f = fopen(tmp, "wb");
    if (f == nullptr) return false;
    const bool ok = fwrite(data, 1, n, f) == n && fflush(f) == 0 && fsync(fileno(f)) == 0;
    fclose(f);
    return ok && rename(tmp, path) == 0;
  }
};

void entropy(uint8_t* out, size_t n) {
  if (getrandom(out, n, 0) != static_cast<ssize_t>(n)) memset(out, 0, n);  // the counters remain
}

int wait_ms(int64_t due_us, int cap_ms) {
  if (due_us < 0) return cap_ms;
  const int64_t ms = (due_us + 999) / 1000;
  return ms < cap_ms ? static_cast<int>(ms) : cap_ms;
}

// A serial line has no connections: the host's SESSION message starts a session.
int run_pty(ocs::Device& dev, ocs::ChannelSink& sink) {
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
  static FdChannel pty;
  pty.fd = master;
  sink.attach(&pty);
  uint8_t buf[512];
  while (!g_stop) {
    pollfd p{master, POLLIN, 0};
    if (poll(&p, 1, wait_ms(dev.next_due_us(now_us()), 200)) < 0 && errno != EINTR) return 1;
    const long r = pty.read_some(buf, sizeof buf);
    if (r > 0) dev.feed(buf, static_cast<size_t>(r), now_us());
    dev.poll(now_us());
    if (sink.broken()) sink.attach(&pty);  // a serial line has no connection to end
  }
  return 0;
}

int fd_of(ocs::Channel* channel) {
  return channel ? static_cast<FdChannel*>(channel)->fd : -1;
}

int run_tcp(ocs::Device& dev, ocs::ChannelSink& sink, int port, double idle_s) {
  const int ls = socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  setsockopt(ls, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  // Segments as on WiFi (an Ethernet-sized MSS), not loopback's 64 KB: a host that
  // reads steadily but slowly (a lockstep HIL run) opens the window every couple of
  // KB, so the unit's writes never wait long, as they would not on a real link.
  setsockopt(ls, IPPROTO_TCP, TCP_MAXSEG, &kSegmentBytes, sizeof kSegmentBytes);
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
  static FdChannel slots[2];  // the holder and a guest: never more open at once
  static ocs::ChannelSink guest_sink(now_us, 0);  // a guest is never waited on
  static ocs::TcpSessions sessions(dev, sink, guest_sink, now_us,
                                   static_cast<uint64_t>(idle_s * 1e6));
  while (!g_stop) {
    // While both slots are taken, later connections wait in the backlog.
    const bool listening = sessions.wants_connection();
    pollfd fds[3] = {{listening ? ls : -1, POLLIN, 0},
                     {fd_of(sessions.holder()), POLLIN, 0},
                     {fd_of(sessions.guest()), POLLIN, 0}};
    if (poll(fds, 3, wait_ms(sessions.next_due_us(), 200)) < 0 && errno != EINTR) return 1;
    if (fds[0].revents & POLLIN) {
      const int client = accept(ls, nullptr, nullptr);
      if (client >= 0) {
        setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        setsockopt(client, SOL_SOCKET, SO_SNDBUF, &kSendBufferBytes, sizeof kSendBufferBytes);
        set_nonblocking(client);
        FdChannel* slot = slots[0].fd < 0 ? &slots[0] : &slots[1];
        slot->fd = client;
        sessions.connected(slot);
      }
    }
    sessions.serve();
  }
  return 0;
}

}  // namespace

int usage(const char* self) {
  fprintf(stderr,
          "usage: %s --pty | --tcp PORT [IDLE_S]  [--storage FILE] [--pairing FILE]\n", self);
  return 2;
}

int main(int argc, char** argv) {
  signal(SIGPIPE, SIG_IGN);
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  setvbuf(stdout, nullptr, _IOLBF, 0);
  static FileStorage storage;
  static FileStorage pairing;
  // The options after the mode's own arguments, in any order.
  while (argc >= 4 && (strcmp(argv[argc - 2], "--storage") == 0 ||
                       strcmp(argv[argc - 2], "--pairing") == 0)) {
    FileStorage& target = strcmp(argv[argc - 2], "--storage") == 0 ? storage : pairing;
    if (target.path) return usage(argv[0]);
    target.path = argv[argc - 1];
    argc -= 2;
  }
  static ocs::ChannelSink sink(now_us, kWriteTimeoutUs);
  const bool pty = argc == 2 && strcmp(argv[1], "--pty") == 0;
  const bool tcp = (argc == 3 || argc == 4) && strcmp(argv[1], "--tcp") == 0;
  if (!pty && !tcp) return usage(argv[0]);
  static ocs::Device dev(OCS_FIRMWARE_VERSION, pty ? "host-pty" : "host-tcp", sink);
  dev.set_entropy(entropy);
  dev.set_link(pty ? ocs::LinkKind::kUsb : ocs::LinkKind::kNetwork);
  if (storage.path) dev.boot_from(storage);
  if (pairing.path && tcp && access(pairing.path, R_OK) != 0) {
    // A network unit without its record would take unsigned commits: a typo in the
    // path must not mean no authentication. (Pairing is over USB: --pty creates it.)
    fprintf(stderr, "--pairing %s: %s: a network unit needs its pairing record (pair it over "
            "USB first: ocsbench device pair)\n", pairing.path, strerror(errno));
    return 2;
  }
  if (pairing.path && pty && access(pairing.path, F_OK) != 0) {
    fprintf(stderr, "--pairing %s: no pairing record yet: an empty NVS (PAIR writes it)\n",
            pairing.path);
  }
  if (pairing.path && !dev.pairing_from(pairing)) {
    // Not silently unpaired: on --tcp that would take unsigned commits.
    fprintf(stderr, "--pairing %s: not a pairing record (corrupt, or another format)\n",
            pairing.path);
    return 2;
  }
  if (pty) return run_pty(dev, sink);
  const double idle_s = argc == 4 ? atof(argv[3]) : ocs::proto::model::kIdleTimeoutS;
  if (!(idle_s > 0)) return fprintf(stderr, "IDLE_S: a number of seconds > 0\n"), 2;
  return run_tcp(dev, sink, atoi(argv[2]), idle_s);
}
