// MissionLink: the operator's side of a planner's link, whatever carries it: mission commands in,
// plan status and this node's heartbeat out. Two backends: the CAN VehicleLink (vehicle_link.h:
// MissionCommand, PlanStatus, Heartbeat frames) and the MAVLink MavlinkLink (mavlink_link.h:
// COMMAND_LONG / COMMAND_ACK, STATUSTEXT, HEARTBEAT). Both carry the vehicle too (hal::Vehicle),
// so read() of one object reads both sides.
//
// All calls are real-time (no heap, no blocking). Not thread-safe: one owner thread.
#pragma once
#include <stdint.h>

#include "xd/hal/can_protocol.h"
#include "xd/hal/vehicle.h"
#include "xd/rtcore/status.h"

namespace xd::hal {

class MissionLink {
 public:
  // Takes in what arrived up to now_us. Errors: kNotConfigured; kIoError (the link stays usable).
  virtual Status read(uint64_t now_us) = 0;
  // Oldest queued mission command, kEmpty when there is none. An abort clears every command
  // queued before it.
  virtual Status pop_command(can::MissionCommand* out) = 0;
  // The planner's state, at its status rate and on every change. Errors: kNotConfigured,
  // kOutOfRange, kCapacityExceeded (transmit queue full), kIoError.
  virtual Status write_status(const can::PlanStatus& status, uint64_t now_us) = 0;
  // This node's heartbeat if its period passed (or always when force). Errors as write_status.
  virtual Status write_heartbeat(can::NodeState node_state, uint64_t now_us, bool force = false) = 0;
  // A planar plan's trajectory chunk, where the link carries them (CAN); kUnsupported otherwise.
  virtual Status write_chunk(const can::TrajectoryChunk& chunk, uint64_t now_us) {
    (void)chunk;
    (void)now_us;
    return Status::kUnsupported;
  }
  // The vehicle this same object carries (its read() reads the vehicle side too), or null.
  virtual const Vehicle* carried_vehicle() const { return nullptr; }

 protected:
  ~MissionLink() = default;  // not deletable through the interface: no operator delete pulled in
};

}  // namespace xd::hal
