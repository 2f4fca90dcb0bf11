// What every build does with its bytes the same way: bounded frame writes that
// resynchronise after a cut, and the TCP transport's sessions (the host build's
// --tcp and the ESP32 share this code, so the tests here cover both).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "device.h"

namespace ocs {

// One byte channel as the glue sees it: a socket, a tty, a UART. Nothing here
// blocks but wait_writable(), and that for at most the time it is given.
class Channel {
 public:
  // Bytes now available, up to n: > 0 read, 0 none now, < 0 the channel closed.
  virtual long read_some(uint8_t* buf, size_t n) = 0;
  // Bytes the channel takes now, up to n: >= 0 taken (0: no room now), < 0 the
  // channel is closed or reset (a write can never succeed on it again).
  virtual long write_some(const uint8_t* data, size_t n) = 0;
  // Waits until there may be room to write, at most max_us.
  virtual void wait_writable(uint32_t max_us) = 0;
  virtual void shutdown_write() {}
  virtual void close() {}

 protected:
  ~Channel() = default;
};

using Clock = uint64_t (*)();  // the board's monotonic microseconds

// A Sink over a Channel: each frame is written whole within timeout_us (0: only
// what the channel takes at once) or given up. A frame cut short makes the next
// write start with a 0x00, where the reader resynchronises. A reader that let a
// frame go for the whole bound is not waited on again: until a frame fits whole,
// each gets only what the channel takes at once (so a peer that stops reading
// costs the unit one bound, not one per reply). A closed or reset channel fails
// every write at once (no wait on a dead socket).
class ChannelSink : public Sink {
 public:
  ChannelSink(Clock clock, uint64_t timeout_us) : clock_(clock), timeout_us_(timeout_us) {}
  void attach(Channel* channel);
  bool write(const uint8_t* data, size_t n) override;
  bool failed() const { return failed_; }  // a frame was given up since attach()
  bool broken() const { return broken_; }  // the channel is closed or reset
  // The last frame was given up: the peer has not read since.
  bool stalled() const { return given_up_in_a_row_ >= 1; }
  // A frame was given up while the one before was too: the peer does not read.
  bool unread() const { return given_up_in_a_row_ >= 2; }

 private:
  bool put(const uint8_t* data, size_t n, uint64_t deadline, size_t& done);
  bool give_up();

  Clock clock_;
  uint64_t timeout_us_;
  Channel* channel_ = nullptr;
  bool cut_ = false;
  bool failed_ = false;
  bool broken_ = false;
  int given_up_in_a_row_ = 0;
};

// The TCP transport's sessions. One connection holds the unit: its stream is its
// own and ends with it. A second connection meanwhile is a guest: its HELLO and
// STATUS are answered without ever waiting on it (a guest that does not read is
// closed at its first reply that does not fit), anything else NAK busy (then it is
// shut and drained), for kGuestTimeoutS and kGuestMaxReplies at most. A holder
// silent for kIdleTimeoutS while nothing runs is closed, and so is one that does not
// read (a reply given up after the write bound, then another: it kept the unit
// from answering anyone else for one bound at most) or whose connection broke.
// When the holder leaves, a guest not refused becomes the holder, its partial
// frame kept.
class TcpSessions {
 public:
  static constexpr int kGuestMaxReplies = 32;
  static constexpr int kReadsPerServe = 4;  // then the device's poll() runs again

  // `holder_sink` is the Device's sink; `guest_sink` has timeout 0. `idle_timeout_us`:
  // kIdleTimeoutS on a board (the host build takes another for its tests).
  TcpSessions(Device& device, ChannelSink& holder_sink, ChannelSink& guest_sink, Clock clock,
              uint64_t idle_timeout_us = static_cast<uint64_t>(proto::model::kIdleTimeoutS * 1e6))
      : device_(device),
        holder_sink_(holder_sink),
        guest_sink_(guest_sink),
        clock_(clock),
        idle_timeout_us_(idle_timeout_us) {}

  bool wants_connection() const { return holder_ == nullptr || guest_ == nullptr; }
  // A new connection: the holder if there is none, else the guest (call only when
  // wants_connection(); the glue leaves later ones waiting in its backlog).
  void connected(Channel* channel);
  // Reads what arrived, answers, polls the device, applies the limits.
  void serve();
  // Microseconds until serve() has timed work (a paced sample, a deadline), for
  // the glue's wait; -1: none but incoming bytes.
  int64_t next_due_us() const;

  // Closes both connections (the glue takes its network down).
  void end_all();

  Channel* holder() const { return holder_; }
  Channel* guest() const { return guest_; }

 private:
  void end_holder();
  void end_guest();
  void serve_holder(uint64_t now);
  void serve_guest(uint64_t now);

  Device& device_;
  ChannelSink& holder_sink_;
  ChannelSink& guest_sink_;
  Clock clock_;
  uint64_t idle_timeout_us_;
  Channel* holder_ = nullptr;
  Channel* guest_ = nullptr;
  uint64_t active_us_ = 0;
  uint64_t guest_deadline_us_ = 0;
  bool guest_refused_ = false;
  int guest_replies_ = 0;
  FrameBuffer guest_rx_;
};

}  // namespace ocs
