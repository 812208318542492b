// CarSimCore: the car on the other side of the bus (xd_vehicle_sim --world car), with no I/O of
// its own. The car is car 0 of a sim::CarWorld (the Box2D bicycle `xdtool eval` drives for car
// packs); this core is its drive-by-wire ECU:
//   - it consumes CarSetpoint (0x170 + vehicle: a signed speed target and a steering angle),
//     PlanStatus (logged on change) and the planner's heartbeat;
//   - every env_step_us of wall time it makes one env step (0.1 s of car time) with the newest
//     fresh setpoint's steering angle and a = clamp(speed_gain (target - v), +-max_accel): the
//     ECU's own speed loop, the same law and gain as the onboard tracker's (car_tracker.h), so
//     over the bus the car drives as it does in the evaluation's closed loop;
//   - if the newest setpoint is older than setpoint_timeout_us (or none came yet) it holds: it
//     brakes to rest (a = -v / 0.1 s within +-max_accel, so it reaches 0 instead of decaying
//     towards it), steering held where it is. So does a stop setpoint (speed 0, steering held);
//   - it publishes CarState (0x120 + vehicle, CAN FD 16 bytes) after every env step and at least
//     every state_period_us, with its contact count and flags (holding, contact in the last
//     step), and its heartbeat (node can::vehicle_node_id(vehicle)) every heartbeat_period_us.
// Frames are validated with the protocol decoder (CRC, counters, age, ranges) and counted.
// One car per core. Host only: Box2D allocates inside the world step. Not thread-safe.
#pragma once
#include <stdint.h>

#include "event_sink.h"
#include "xd/hal/can_protocol.h"
#include "xd/hal/can_transport.h"
#include "xd/sim/car_world.h"

namespace xd::targets {

struct CarSimConfig {
  uint64_t env_step_us = 100000;          // wall time per env step: 100 ms = real time
  uint64_t state_period_us = 20000;       // CarState at least at 50 Hz
  uint64_t heartbeat_period_us = 100000;  // 10 Hz
  uint64_t setpoint_timeout_us = 250000;  // older setpoints are not followed: hold
  float speed_gain_per_s = 4.0f;          // the ECU's speed loop (= CarTrackerParams::accel_gain_per_s)
  uint8_t vehicle = 0;                    // id offset 0 .. can::kMaxVehicles - 1
  uint8_t planner_node_id = hal::can::kNodePlanner;
  uint32_t max_frames_per_poll = 64;
  hal::can::DecoderConfig decoder;
};

struct CarSimStats {
  uint32_t env_steps = 0;
  uint32_t holding_steps = 0;     // steps without a fresh setpoint (speed target 0)
  uint32_t stop_steps = 0;        // steps on a stop setpoint (the planner's stop)
  uint32_t setpoints = 0;         // valid car setpoints received for this vehicle
  uint32_t holds = 0;             // fresh -> stale transitions
  uint32_t resumes = 0;           // stale -> fresh transitions
  uint32_t contact_steps = 0;     // env steps the world ended in contact (wall)
  uint32_t planner_restarts = 0;  // planner heartbeat uptime went backwards
  uint32_t tx_frames = 0;
  uint32_t tx_failures = 0;
  uint32_t rx_errors = 0;
  float max_speed_mps = 0.0f;  // largest |v| seen at the end of a step
  hal::can::DecodeStats decode;
};

class CarSimCore {
 public:
  CarSimCore() = default;
  CarSimCore(const CarSimCore&) = delete;
  CarSimCore& operator=(const CarSimCore&) = delete;

  // transport and world outlive the core; the world's car 0 is the car, already placed
  // (CarWorld::set_state). Installs the transport's filters. Errors: kInvalidArgument (null, zero
  // periods, a gain that is not positive and finite, vehicle out of range), set_filters' error.
  Status configure(hal::CanTransport* transport, sim::CarWorld* world, const CarSimConfig& config,
                   EventSink* sink, uint64_t now_us);

  // Reads every pending frame, steps the world when due, publishes. Errors: kIoError (the
  // transport failed; the call still stepped and published); kNotConfigured.
  Status poll(uint64_t now_us);
  // When poll() next has work of its own (the next step or publication).
  uint64_t next_due_us() const;

  sim::CarState state() const { return world_->state(0); }
  float steer_rad() const { return steer_rad_; }
  const CarSimStats& stats() const { return stats_; }
  bool following() const { return fresh_; }
  // The newest valid plan status from the planner (false until one came).
  bool planner_status(hal::can::PlanStatus* out) const;

 private:
  void handle(const hal::can::Message& msg, uint64_t now_us);
  void env_step(uint64_t now_us);
  void note_freshness(bool fresh, uint64_t now_us);
  void publish_state(uint64_t now_us);
  void emit(uint64_t now_us, const char* name, const char* detail);
  bool send(const hal::can::Message& msg, uint64_t now_us);

  hal::CanTransport* transport_ = nullptr;
  sim::CarWorld* world_ = nullptr;
  EventSink* sink_ = nullptr;
  CarSimConfig config_;
  CarSimStats stats_;
  hal::can::Decoder decoder_;
  hal::can::Encoder encoder_;

  hal::can::CarSetpoint setpoint_;
  bool have_setpoint_ = false;
  uint64_t setpoint_stamp_us_ = 0;
  bool fresh_ = false;
  float steer_rad_ = 0.0f;  // the steering angle held (the last one applied)
  bool have_status_ = false;
  hal::can::PlanStatus status_;
  bool have_planner_hb_ = false;
  uint32_t planner_uptime_ms_ = 0;

  uint64_t start_us_ = 0;
  uint64_t next_step_us_ = 0;
  uint64_t last_state_us_ = 0;
  uint64_t last_heartbeat_us_ = 0;
  bool published_once_ = false;
  bool heartbeat_once_ = false;
};

}  // namespace xd::targets
