// EventSink: how the daemon and vehicle-simulator cores report what happened, without doing
// I/O themselves. The mains print one line per event (see log_line.h); tests record them.
// An event is a name plus a short preformatted detail ("key=value ..."), both owned by the
// caller and valid only during the call. Implementations must not block for long.
#pragma once
#include <stdint.h>

namespace xd::targets {

class EventSink {
 public:
  virtual void on_event(uint64_t now_us, const char* name, const char* detail) = 0;

 protected:
  ~EventSink() = default;
};

}  // namespace xd::targets
