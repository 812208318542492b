#include "xd/hal/sim_bus.h"

namespace xd::hal {

SimBus::SimBus(uint64_t seed) {
  a_.peer_ = &b_;
  b_.peer_ = &a_;
  a_.rng_ = Pcg32(seed, 1);
  b_.rng_ = Pcg32(seed, 2);
}

Status SimBus::Endpoint::set_filters(Span<const CanFilter> filters) {
  if (filters.size() > kMaxFilters) return Status::kCapacityExceeded;
  for (size_t i = 0; i < filters.size(); ++i) filters_[i] = filters[i];
  filter_count_ = filters.size();
  return Status::kOk;
}

bool SimBus::Endpoint::accepts(const CanFrame& f) const {
  if (filter_count_ == 0) return true;
  for (size_t i = 0; i < filter_count_; ++i) {
    if (can_filter_accepts(filters_[i], f)) return true;
  }
  return false;
}

int SimBus::Endpoint::send(const CanFrame& frame, uint64_t now_us) {
  if (!can_frame_valid(frame)) return transport_error(Status::kInvalidArgument);
  if (peer_->inbox_.full()) {
    ++stats_.queue_full;
    return 0;
  }
  ++stats_.sent;
  const uint32_t index = ++send_index_;
  const bool drop = faults_.silent || (faults_.drop_every_n != 0 && index % faults_.drop_every_n == 0) ||
                    (faults_.drop_probability > 0.0f && rng_.uniform_f() < faults_.drop_probability);
  if (drop) {
    ++stats_.dropped;
    return 1;  // the sender cannot tell: the frame left and never arrived
  }
  Queued q{frame, now_us + faults_.delay_us};
  q.frame.timestamp_us = 0;
  if (faults_.corrupt_every_n != 0 && index % faults_.corrupt_every_n == 0 && frame.len > 0) {
    const uint32_t bit = rng_.bounded(frame.len * 8u);
    q.frame.data[bit / 8] = static_cast<uint8_t>(q.frame.data[bit / 8] ^ (1u << (bit % 8)));
    ++stats_.corrupted;
  }
  (void)peer_->inbox_.push(q);
  if (faults_.duplicate_every_n != 0 && index % faults_.duplicate_every_n == 0 &&
      peer_->inbox_.push(q) == Status::kOk) {
    ++stats_.duplicated;
  }
  return 1;
}

int SimBus::Endpoint::receive(CanFrame* frame, uint64_t now_us, uint64_t /*timeout_us*/) {
  if (frame == nullptr) return transport_error(Status::kInvalidArgument);
  SimDirectionStats& peer_stats = peer_->stats_;
  while (!inbox_.empty() && inbox_.front().deliver_at_us <= now_us) {
    Queued q;
    (void)inbox_.pop(&q);
    if (!accepts(q.frame)) {
      ++peer_stats.filtered;
      continue;
    }
    *frame = q.frame;
    frame->timestamp_us = q.deliver_at_us;
    ++peer_stats.delivered;
    return 1;
  }
  return 0;
}

}  // namespace xd::hal
