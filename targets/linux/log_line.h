// One log line per event, on stdout, in a form people and grep can follow:
//   (000012.345678) xdiffuserd plan mission=7 outcome=exact steps=412 latency_ms=85.2
// The stamp is seconds on CLOCK_MONOTONIC in candump's "(sec.usec)" shape, so a line can be
// placed next to a `candump -L` log of the same machine (candump stamps wall time; the first
// line of each program prints both clocks: "clock monotonic_s=... realtime_s=..."). Lines are
// flushed one by one. formats into a stack buffer: no heap after the first line.
#pragma once
#include <stdint.h>
#include <stdio.h>
#include <time.h>

#include "event_sink.h"

namespace xd::targets {

class StdoutLog final : public EventSink {
 public:
  explicit StdoutLog(const char* program) : program_(program) {}
  void on_event(uint64_t now_us, const char* name, const char* detail) override {
    printf("(%06llu.%06llu) %s %s %s\n", static_cast<unsigned long long>(now_us / 1000000u),
           static_cast<unsigned long long>(now_us % 1000000u), program_, name, detail);
    fflush(stdout);
  }
  // The first line: both clocks, to line the log up with candump's wall-clock stamps.
  void clocks(uint64_t now_us) {
    timespec rt;
    clock_gettime(CLOCK_REALTIME, &rt);
    char detail[96];
    snprintf(detail, sizeof(detail), "monotonic_s=%.6f realtime_s=%lld.%06ld", static_cast<double>(now_us) / 1e6,
             static_cast<long long>(rt.tv_sec), rt.tv_nsec / 1000);
    on_event(now_us, "clock", detail);
  }

 private:
  const char* program_;
};

}  // namespace xd::targets
