// The C API (xd/c/xdiffuser.h) over xd::planners::Planner. Everything lives in the caller's
// buffer: the handle (arena object, planner, clock adaptor, cancel flag) at its aligned start,
// the planner's arena after it.
#include "xd/c/xdiffuser.h"

#include <stdint.h>
#include <string.h>

#include <atomic>
#include <new>
#include <type_traits>

#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/hash.h"

namespace {

using xd::Status;
namespace P = xd::planners;

// The C enums mirror the C++ ones value for value.
static_assert(XD_MAX_SAMPLER_STEPS == xd::planners::kMaxSamplerSteps, "sampler steps");
static_assert(XD_PACK_GUIDANCE == xd::planners::kPackGuidance, "pack guidance sentinel");
static_assert(XD_STATUS_OK == static_cast<int>(Status::kOk), "status");
static_assert(XD_STATUS_INVALID_ARGUMENT == static_cast<int>(Status::kInvalidArgument), "status");
static_assert(XD_STATUS_OUT_OF_RANGE == static_cast<int>(Status::kOutOfRange), "status");
static_assert(XD_STATUS_ARENA_FULL == static_cast<int>(Status::kArenaFull), "status");
static_assert(XD_STATUS_ARENA_SEALED == static_cast<int>(Status::kArenaSealed), "status");
static_assert(XD_STATUS_CAPACITY_EXCEEDED == static_cast<int>(Status::kCapacityExceeded), "status");
static_assert(XD_STATUS_EMPTY == static_cast<int>(Status::kEmpty), "status");
static_assert(XD_STATUS_CORRUPT == static_cast<int>(Status::kCorrupt), "status");
static_assert(XD_STATUS_TRUNCATED == static_cast<int>(Status::kTruncated), "status");
static_assert(XD_STATUS_BAD_MAGIC == static_cast<int>(Status::kBadMagic), "status");
static_assert(XD_STATUS_UNSUPPORTED_VERSION == static_cast<int>(Status::kUnsupportedVersion), "status");
static_assert(XD_STATUS_NOT_FOUND == static_cast<int>(Status::kNotFound), "status");
static_assert(XD_STATUS_DEADLINE_EXCEEDED == static_cast<int>(Status::kDeadlineExceeded), "status");
static_assert(XD_STATUS_ITERATION_LIMIT == static_cast<int>(Status::kIterationLimit), "status");
static_assert(XD_STATUS_CANCELLED == static_cast<int>(Status::kCancelled), "status");
static_assert(XD_STATUS_NOT_CONFIGURED == static_cast<int>(Status::kNotConfigured), "status");
static_assert(XD_STATUS_IO_ERROR == static_cast<int>(Status::kIoError), "status");
static_assert(XD_STATUS_UNSUPPORTED == static_cast<int>(Status::kUnsupported), "status");
static_assert(XD_OUTCOME_EXACT == static_cast<int>(P::PlanOutcome::kExact), "outcome");
static_assert(XD_OUTCOME_APPROXIMATE == static_cast<int>(P::PlanOutcome::kApproximate), "outcome");
static_assert(XD_OUTCOME_TIMEOUT == static_cast<int>(P::PlanOutcome::kTimeout), "outcome");
static_assert(XD_OUTCOME_UNREACHABLE == static_cast<int>(P::PlanOutcome::kUnreachable), "outcome");
static_assert(XD_OUTCOME_INVALID_START == static_cast<int>(P::PlanOutcome::kInvalidStart), "outcome");
static_assert(XD_OUTCOME_INVALID_GOAL == static_cast<int>(P::PlanOutcome::kInvalidGoal), "outcome");
static_assert(XD_ROUTE_FEEDBACK_NONE == static_cast<int>(P::RouteFeedback::kNone), "feedback");
static_assert(XD_ROUTE_FEEDBACK_NEW_MISSION == static_cast<int>(P::RouteFeedback::kNewMission), "feedback");
static_assert(XD_ROUTE_FEEDBACK_BLOCKED_AHEAD == static_cast<int>(P::RouteFeedback::kBlockedAhead),
              "feedback");
static_assert(sizeof(xd_plan_request::start) / sizeof(float) == P::kMaxStateDim, "state width");

xd_status to_c(Status s) { return static_cast<xd_status>(static_cast<int32_t>(s)); }

// The C clock callback behind xd::Clock.
class CallbackClock final : public xd::Clock {
 public:
  CallbackClock(xd_now_us_fn fn, void* context) : fn_(fn), context_(context) {}
  uint64_t now_us() const override { return fn_(context_); }

 private:
  xd_now_us_fn fn_;
  void* context_;
};

// 16 bytes of slack: the handle is placed at the first aligned address of the buffer.
constexpr size_t kHandleSlack = alignof(max_align_t);

}  // namespace

struct xd_planner {
  xd_planner(uint8_t* arena_begin, size_t arena_size, xd_now_us_fn fn, void* context)
      : arena(arena_begin, arena_size), clock(fn, context), has_clock(fn != nullptr) {}
  xd::Arena arena;
  CallbackClock clock;
  bool has_clock;
  std::atomic<bool> cancel{false};
  P::Planner planner;
};

namespace {

size_t handle_bytes() { return sizeof(xd_planner) + kHandleSlack; }

bool to_cpp(const xd_planner_config* c, P::PlannerConfig* out) {
  if (c == nullptr) return false;
  out->max_segments = c->max_segments;
  out->max_candidates = c->max_candidates;
  out->max_waypoints = c->max_waypoints;
  out->max_link_k = c->max_link_k;
  out->required_env_prefix = c->required_env_prefix;
  out->batch_segments = c->batch_segments != 0;
  out->packed_weight_bytes_max = c->packed_weight_bytes_max;
  return true;
}

// A C enum field of the request, read as the integer type the compiler stores it in (int on
// the host ABIs; the smallest type that fits on arm-none-eabi, whose enums are short), so that
// a value outside the enumerators is seen as it is instead of being loaded as the enum type.
template <typename Enum>
int32_t enum_field(const Enum* field) {
  using Stored = std::underlying_type_t<Enum>;
  static_assert(sizeof(Stored) <= sizeof(int32_t), "a C enum is at most int-sized");
  Stored value = 0;
  memcpy(&value, field, sizeof(value));
  return static_cast<int32_t>(value);
}

bool pack_span(const void* pack, size_t pack_bytes, xd::ByteSpan* out) {
  if (pack == nullptr || pack_bytes == 0 || reinterpret_cast<uintptr_t>(pack) % 4 != 0) return false;
  *out = xd::ByteSpan(static_cast<const uint8_t*>(pack), pack_bytes);
  return true;
}

}  // namespace

extern "C" {

void xd_planner_config_default(xd_planner_config* config) {
  if (config == nullptr) return;
  const P::PlannerConfig d;
  config->max_segments = d.max_segments;
  config->max_candidates = d.max_candidates;
  config->max_waypoints = d.max_waypoints;
  config->max_link_k = d.max_link_k;
  config->required_env_prefix = d.required_env_prefix;
  config->batch_segments = d.batch_segments ? 1 : 0;
  config->packed_weight_bytes_max = d.packed_weight_bytes_max;
}

void xd_plan_request_default(xd_plan_request* request) {
  if (request == nullptr) return;
  const P::PlanRequest d;
  memset(request, 0, sizeof(*request));
  request->method = XD_METHOD_XDIFFUSER;
  request->precision = XD_PRECISION_INT8;
  request->link_k = 0;
  request->candidates = d.candidates;
  request->guidance_scale = d.guidance_scale;
  request->route_feedback = XD_ROUTE_FEEDBACK_NONE;
  request->block_radius = d.block_radius;
}

xd_status xd_planner_arena_bytes(const void* pack, size_t pack_bytes, const xd_planner_config* config,
                                 size_t* arena_bytes) {
  xd::ByteSpan bytes;
  P::PlannerConfig cfg;
  if (arena_bytes == nullptr || !pack_span(pack, pack_bytes, &bytes) || !to_cpp(config, &cfg)) {
    return XD_STATUS_INVALID_ARGUMENT;
  }
  size_t planner_bytes = 0;
  const Status s = P::Planner::arena_bytes(bytes, cfg, &planner_bytes);
  if (s != Status::kOk) return to_c(s);
  *arena_bytes = planner_bytes + handle_bytes();
  return XD_STATUS_OK;
}

xd_status xd_planner_create(void* arena, size_t arena_bytes, const void* pack, size_t pack_bytes,
                            const xd_planner_config* config, xd_now_us_fn now_us, void* clock_context,
                            xd_planner** out) {
  xd::ByteSpan bytes;
  P::PlannerConfig cfg;
  if (arena == nullptr || out == nullptr || !pack_span(pack, pack_bytes, &bytes) || !to_cpp(config, &cfg)) {
    return XD_STATUS_INVALID_ARGUMENT;
  }
  if (arena_bytes < handle_bytes()) return XD_STATUS_ARENA_FULL;
  uint8_t* base = static_cast<uint8_t*>(arena);
  const uintptr_t misalign = reinterpret_cast<uintptr_t>(base) % alignof(xd_planner);
  uint8_t* handle_at = base + (misalign == 0 ? 0 : alignof(xd_planner) - misalign);
  uint8_t* arena_begin = base + handle_bytes();
  xd_planner* h =
      new (handle_at) xd_planner(arena_begin, arena_bytes - handle_bytes(), now_us, clock_context);
  const Status s = h->planner.configure(bytes, h->arena, cfg, h->has_clock ? &h->clock : nullptr);
  if (s != Status::kOk) return to_c(s);
  *out = h;
  return XD_STATUS_OK;
}

xd_status xd_planner_plan(xd_planner* planner, const xd_plan_request* request, const xd_budget* budget,
                          xd_plan_result* result) {
  if (result != nullptr) memset(result, 0, sizeof(*result));
  if (planner == nullptr || request == nullptr || budget == nullptr || result == nullptr) {
    return XD_STATUS_INVALID_ARGUMENT;
  }
  // The enum fields are read as the integers a C caller may have stored there (any int, negative
  // too): loading them as the enum type would be undefined for a value outside its range.
  const int32_t method = enum_field(&request->method), precision = enum_field(&request->precision),
                feedback = enum_field(&request->route_feedback);
  if (method < XD_METHOD_XDIFFUSER || method > XD_METHOD_GRAPH_ONLY || precision < XD_PRECISION_INT8 ||
      precision > XD_PRECISION_FLOAT || feedback < XD_ROUTE_FEEDBACK_NONE ||
      feedback > XD_ROUTE_FEEDBACK_BLOCKED_AHEAD) {
    return XD_STATUS_INVALID_ARGUMENT;
  }
  if (budget->timeout_us != 0 && !planner->has_clock) return XD_STATUS_INVALID_ARGUMENT;
  const P::PlannerPack& pack = planner->planner.pack();
  P::PlanRequest r;
  r.method = static_cast<P::Method>(method);
  r.precision = static_cast<P::Precision>(precision);
  memcpy(r.start, request->start, sizeof(r.start));
  memcpy(r.goal, request->goal, sizeof(r.goal));
  r.seed = request->seed;
  r.link_k = request->link_k == 0 ? pack.meta().graph_k : request->link_k;
  r.segments = request->segments;
  r.ddim_steps = request->ddim_steps;
  r.candidates = request->candidates;
  r.guidance_scale = request->guidance_scale;
  r.feedback = static_cast<P::RouteFeedback>(feedback);
  r.block_radius = request->block_radius;

  xd::Budget b;
  b.cancel = &planner->cancel;
  if (budget->max_expansions != 0) b.max_iterations = budget->max_expansions;
  if (budget->timeout_us != 0) {
    b.clock = &planner->clock;
    b.deadline = xd::Deadline::after(planner->clock, budget->timeout_us);
  }
  P::Plan plan;
  const Status s = planner->planner.plan(r, b, &plan);
  planner->cancel.store(false, std::memory_order_relaxed);
  result->outcome = static_cast<xd_plan_outcome>(plan.outcome);
  result->steps = plan.steps;
  result->state_dim = plan.state_dim;
  result->states = plan.steps == 0 ? nullptr : plan.states.data();
  result->times_s = plan.steps == 0 ? nullptr : plan.times_s.data();
  const P::PlanStats& st = plan.stats;
  // In xd_plan_stats' declaration order.
  result->stats =
      xd_plan_stats{st.validate_us, st.insert_us,     st.search_us,      st.waypoints_us,   st.denoise_us,
                    st.total_us,    st.expansions,    st.route_vertices, st.route_cost_tdr, st.waypoints,
                    st.segments,    st.network_calls, st.ddim_steps_done};
  return to_c(s);
}

void xd_planner_cancel(xd_planner* planner) {
  if (planner != nullptr) planner->cancel.store(true, std::memory_order_relaxed);
}

const char* xd_planner_env(const xd_planner* planner) {
  return planner == nullptr ? "" : planner->planner.pack().meta().env;
}

uint32_t xd_planner_state_dim(const xd_planner* planner) {
  return planner == nullptr ? 0 : planner->planner.pack().meta().state_dim;
}

xd_status xd_planner_sampler(const xd_planner* planner, xd_sampler_info* out) {
  if (planner == nullptr || out == nullptr) return XD_STATUS_INVALID_ARGUMENT;
  const xd::planners::PlannerPack& pack = planner->planner.pack();
  const xd::planners::PackSampler& s = pack.sampler();
  *out = xd_sampler_info{};
  out->pack_version = pack.format_version();
  out->ddim_steps = pack.meta().default_ddim_steps;
  out->fixed_schedule = s.fixed_schedule() ? 1u : 0u;
  out->guidance_folded = s.guidance_folded ? 1u : 0u;
  out->rows_per_step = s.guidance_folded ? 1u : 2u;
  for (uint32_t i = 0; i < s.step_count && i < XD_MAX_SAMPLER_STEPS; ++i) out->timesteps[i] = s.timesteps[i];
  out->guidance_scale = s.guidance_scale;
  return XD_STATUS_OK;
}

size_t xd_planner_arena_high_water(const xd_planner* planner) {
  return planner == nullptr ? 0 : planner->arena.high_water_bytes() + handle_bytes();
}

uint64_t xd_plan_hash(const xd_plan_result* result) {
  if (result == nullptr) return 0;
  // Fixed-width little-endian header, then the raw float bits: the same bytes on every target.
  uint8_t header[12];
  const uint32_t fields[3] = {static_cast<uint32_t>(result->outcome), result->steps, result->state_dim};
  for (int f = 0; f < 3; ++f) {
    for (int i = 0; i < 4; ++i) header[4 * f + i] = static_cast<uint8_t>(fields[f] >> (8 * i));
  }
  uint64_t h = xd::fnv1a64(header, sizeof(header));
  if (result->states != nullptr) {
    h = xd::fnv1a64(result->states, sizeof(float) * size_t{result->steps} * result->state_dim, h);
  }
  return h;
}

const char* xd_status_name(xd_status status) { return xd::status_name(static_cast<Status>(status)); }

const char* xd_plan_outcome_name(xd_plan_outcome outcome) {
  return P::plan_outcome_name(static_cast<P::PlanOutcome>(outcome));
}

}  // extern "C"
