// SimBus: an in-process CAN bus between two endpoints (A and B), wired through two fixed rings,
// with fault injection on each direction. Lets the link logic and the daemon (hal_daemon_test)
// be tested without a kernel. Deterministic: faults draw from a seeded Pcg32, time is the caller's now_us.
//
// Memory: 2 x kQueueFrames frames inline (~45 KiB), no heap. Not thread-safe: drive both
// endpoints from one thread (tests do).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/can_frame.h"
#include "xd/hal/can_transport.h"
#include "xd/rtcore/random.h"
#include "xd/rtcore/ring_buffer.h"

namespace xd::hal {

// Faults applied to the frames one endpoint sends. All default off.
struct SimFaults {
  uint32_t drop_every_n = 0;      // drop frames n, 2n, 3n, ... (0 = off)
  float drop_probability = 0.0f;  // in [0, 1]
  uint32_t corrupt_every_n = 0;   // flip one random data bit in frames n, 2n, ... (0 = off)
  uint32_t duplicate_every_n = 0; // deliver frames n, 2n, ... twice (0 = off)
  uint64_t delay_us = 0;          // added latency (delivery time = send time + delay)
  bool silent = false;            // the endpoint's transmitter is dead: sends vanish
};

struct SimDirectionStats {
  uint32_t sent = 0;        // send() calls that returned 1
  uint32_t delivered = 0;   // frames handed to the receiver (after filters)
  uint32_t dropped = 0;     // by drop_every_n / drop_probability / silent
  uint32_t corrupted = 0;
  uint32_t duplicated = 0;
  uint32_t filtered = 0;    // refused by the receiver's filters
  uint32_t queue_full = 0;  // send() calls that returned 0
};

class SimBus {
 public:
  static constexpr size_t kQueueFrames = 256;
  static constexpr size_t kMaxFilters = 16;

  class Endpoint final : public CanTransport {
   public:
    Status set_filters(Span<const CanFilter> filters) override;
    int send(const CanFrame& frame, uint64_t now_us) override;
    // timeout_us is ignored: simulated time only moves with the caller's now_us.
    int receive(CanFrame* frame, uint64_t now_us, uint64_t timeout_us) override;

   private:
    friend class SimBus;
    struct Queued {
      CanFrame frame;
      uint64_t deliver_at_us;
    };
    bool accepts(const CanFrame& f) const;

    Endpoint* peer_ = nullptr;
    SimFaults faults_;
    SimDirectionStats stats_;  // of frames this endpoint sends
    uint32_t send_index_ = 0;
    Pcg32 rng_;
    FixedRing<Queued, kQueueFrames> inbox_;
    CanFilter filters_[kMaxFilters];
    size_t filter_count_ = 0;
  };

  explicit SimBus(uint64_t seed = 1);
  SimBus(const SimBus&) = delete;
  SimBus& operator=(const SimBus&) = delete;

  Endpoint& a() { return a_; }
  Endpoint& b() { return b_; }

  // Faults on frames sent by `sender` (a() or b()). May change at any time between calls.
  static void set_faults(Endpoint& sender, const SimFaults& faults) { sender.faults_ = faults; }
  static const SimDirectionStats& stats(const Endpoint& sender) { return sender.stats_; }

 private:
  Endpoint a_;
  Endpoint b_;
};

}  // namespace xd::hal
