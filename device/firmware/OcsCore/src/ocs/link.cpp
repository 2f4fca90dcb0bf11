#include "link.h"

namespace ocs {

namespace m = proto::model;

constexpr uint64_t kGuestTimeoutUs = static_cast<uint64_t>(m::kGuestTimeoutS * 1e6);

void ChannelSink::attach(Channel* channel) {
  channel_ = channel;
  cut_ = false;
  failed_ = false;
  broken_ = false;
  given_up_in_a_row_ = 0;
}

bool ChannelSink::put(const uint8_t* data, size_t n, uint64_t deadline, size_t& done) {
  while (done < n) {
    const long w = channel_->write_some(data + done, n - done);
    if (w < 0) return broken_ = true, false;  // closed or reset: no wait can help
    done += static_cast<size_t>(w);
    if (done >= n) break;
    const uint64_t now = clock_();
    if (now >= deadline) return false;  // the reader is gone or stuck
    const uint64_t left = deadline - now;
    channel_->wait_writable(left < 100000 ? static_cast<uint32_t>(left) : 100000u);
  }
  return true;
}

bool ChannelSink::write(const uint8_t* data, size_t n) {
  if (channel_ == nullptr || broken_) return false;
  // (After a frame given up, none is waited for until one fits whole again.)
  const uint64_t deadline = clock_() + (given_up_in_a_row_ > 0 ? 0 : timeout_us_);
  if (cut_) {
    static const uint8_t delimiter = 0;
    size_t done = 0;
    if (!put(&delimiter, 1, deadline, done)) return give_up();
    cut_ = false;
  }
  size_t done = 0;
  if (put(data, n, deadline, done)) {
    given_up_in_a_row_ = 0;
    return true;
  }
  if (done > 0) cut_ = true;
  return give_up();
}

bool ChannelSink::give_up() {
  failed_ = true;
  if (given_up_in_a_row_ < 2) ++given_up_in_a_row_;
  return false;
}

void TcpSessions::connected(Channel* channel) {
  const uint64_t now = clock_();
  if (holder_ == nullptr) {
    holder_ = channel;
    holder_sink_.attach(channel);
    device_.reset_link();  // a connection starts with a clean parser, nothing running
    active_us_ = now;
    return;
  }
  guest_ = channel;
  guest_sink_.attach(channel);
  guest_rx_.clear();
  guest_refused_ = false;
  guest_replies_ = 0;
  guest_deadline_us_ = now + kGuestTimeoutUs;
}

void TcpSessions::end_holder() {
  device_.reset_link();  // a stream belongs to its connection: it ends with it
  holder_sink_.attach(nullptr);
  holder_->close();
  holder_ = nullptr;
}

void TcpSessions::end_guest() {
  guest_sink_.attach(nullptr);
  guest_->close();
  guest_ = nullptr;
}

void TcpSessions::end_all() {
  if (guest_ != nullptr) end_guest();
  if (holder_ != nullptr) end_holder();
}

void TcpSessions::serve_holder(uint64_t now) {
  uint8_t buf[512];
  for (int i = 0; holder_ != nullptr && i < kReadsPerServe; ++i) {
    const long r = holder_->read_some(buf, sizeof buf);
    if (r < 0) return end_holder();
    if (r == 0) return;
    device_.feed(buf, static_cast<size_t>(r), now);
    if (holder_sink_.broken() || holder_sink_.unread()) return end_holder();
    active_us_ = now;
  }
}

void TcpSessions::serve_guest(uint64_t now) {
  uint8_t buf[512];
  const long r = guest_->read_some(buf, sizeof buf);
  if (r < 0) return end_guest();
  if (r > 0 && !guest_refused_) {  // (once refused, what it sends is read and dropped)
    if (device_.serve_guest(guest_rx_, buf, static_cast<size_t>(r), guest_sink_, guest_replies_) > 0) {
      guest_refused_ = true;
      guest_->shutdown_write();
    }
    if (guest_sink_.failed() || guest_replies_ >= kGuestMaxReplies) return end_guest();
  }
  if (now >= guest_deadline_us_) end_guest();
}

void TcpSessions::serve() {
  const uint64_t now = clock_();
  if (holder_ != nullptr) serve_holder(now);
  if (guest_ != nullptr) serve_guest(now);
  // A holder that has not read since a frame was given up makes way for a host that
  // wants the unit: it loses its session, the other is promoted below.
  if (holder_ != nullptr && guest_ != nullptr && holder_sink_.stalled()) end_holder();
  if (holder_ == nullptr && guest_ != nullptr && !guest_refused_) {
    // The holder left: the guest is its successor, not a stranger.
    Channel* next = guest_;
    guest_sink_.attach(nullptr);
    guest_ = nullptr;
    connected(next);
    if (guest_rx_.len > 0) device_.feed(guest_rx_.bytes, guest_rx_.len, now);  // no 0x00 yet
  }
  device_.poll(clock_());
  if (holder_ != nullptr && (holder_sink_.broken() || holder_sink_.unread())) end_holder();
  const uint64_t later = clock_();
  if (device_.busy()) active_us_ = later;
  else if (holder_ != nullptr && later - active_us_ > idle_timeout_us_) end_holder();
}

int64_t TcpSessions::next_due_us() const {
  int64_t due = device_.next_due_us(clock_());
  if (guest_ != nullptr) {
    const uint64_t now = clock_();
    const int64_t left = guest_deadline_us_ > now ? static_cast<int64_t>(guest_deadline_us_ - now) : 0;
    if (due < 0 || left < due) due = left;
  }
  if (holder_ != nullptr && !device_.busy()) {
    const uint64_t now = clock_();
    const uint64_t idle_at = active_us_ + idle_timeout_us_;
    const int64_t left = idle_at > now ? static_cast<int64_t>(idle_at - now) : 0;
    if (due < 0 || left < due) due = left;
  }
  return due;
}

}  // namespace ocs
