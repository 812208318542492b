/* xdiffuser C API: the onboard planner for firmware written in C (C99 and C++).
 *
 * One planner = one caller-owned buffer. The handle, the planner object and every buffer the
 * planner needs live inside it: nothing is allocated, ever, and no exception crosses this API
 * (the library is built without them).
 *
 *   size_t bytes;
 *   xd_planner_config cfg;   xd_planner_config_default(&cfg);
 *   xd_planner_arena_bytes(pack, pack_size, &cfg, &bytes);          size the buffer (any time)
 *   xd_planner_create(buf, bytes, pack, pack_size, &cfg, clk, ctx, &p);  not real-time: O(V^2)
 *   xd_planner_plan(p, &request, &budget, &result);                  real-time, any number of times
 *
 * Ownership: the pack bytes (4-byte aligned) and the arena buffer (any alignment) stay owned by
 * the caller and must outlive the planner, unchanged. There is no destroy call: when done, the
 * caller simply reuses or frees its buffer. A planner is not thread-safe; xd_planner_cancel is
 * the one call that may come from another thread or an interrupt.
 *
 * Errors are xd_status values (negative, mirroring xd::Status); outcomes of a plan that ran
 * (exact, approximate, timeout, ...) are xd_plan_outcome values in the result, never errors.
 */
#ifndef XD_C_XDIFFUSER_H
#define XD_C_XDIFFUSER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Mirrors xd::Status (xd/rtcore/status.h) value for value; checked at compile time. */
typedef enum xd_status {
  XD_STATUS_OK = 0,
  XD_STATUS_INVALID_ARGUMENT = -1,
  XD_STATUS_OUT_OF_RANGE = -2,
  XD_STATUS_ARENA_FULL = -3,
  XD_STATUS_ARENA_SEALED = -4,
  XD_STATUS_CAPACITY_EXCEEDED = -5,
  XD_STATUS_EMPTY = -6,
  XD_STATUS_CORRUPT = -7,
  XD_STATUS_TRUNCATED = -8,
  XD_STATUS_BAD_MAGIC = -9,
  XD_STATUS_UNSUPPORTED_VERSION = -10,
  XD_STATUS_NOT_FOUND = -11,
  XD_STATUS_DEADLINE_EXCEEDED = -12,
  XD_STATUS_ITERATION_LIMIT = -13,
  XD_STATUS_CANCELLED = -14,
  XD_STATUS_NOT_CONFIGURED = -15,
  XD_STATUS_IO_ERROR = -16,
  XD_STATUS_UNSUPPORTED = -17
} xd_status;

/* Mirrors xd::planners::PlanOutcome. */
typedef enum xd_plan_outcome {
  XD_OUTCOME_EXACT = 0,         /* a full plan from start to goal */
  XD_OUTCOME_APPROXIMATE = 1,   /* toward the nearest reachable point, or denoising cut short */
  XD_OUTCOME_TIMEOUT = 2,       /* the budget ran out before any route existed: no plan */
  XD_OUTCOME_UNREACHABLE = 3,   /* goal not connected: plan to the nearest vertex */
  XD_OUTCOME_INVALID_START = 4, /* NaN/inf, outside the data range, or off the data */
  XD_OUTCOME_INVALID_GOAL = 5
} xd_plan_outcome;

typedef enum xd_method {
  XD_METHOD_XDIFFUSER = 0,     /* graph search, waypoints, guided compositional DDIM */
  XD_METHOD_COMPOSITIONAL = 1, /* CompDiffuser baseline: no graph, best-of-N */
  XD_METHOD_GRAPH_ONLY = 2     /* the route's waypoints, linearly interpolated */
} xd_method;

typedef enum xd_precision { XD_PRECISION_INT8 = 0, XD_PRECISION_FLOAT = 1 } xd_precision;

/* Route feedback (planners/edge_blocks.h): what the vehicle found while following the last plan. */
typedef enum xd_route_feedback {
  XD_ROUTE_FEEDBACK_NONE = 0,         /* plan with the route blocks in effect */
  XD_ROUTE_FEEDBACK_NEW_MISSION = 1,  /* forget every block first (a new goal) */
  XD_ROUTE_FEEDBACK_BLOCKED_AHEAD = 2 /* the vehicle, now at start, could not get away along the
                                         last plan: block the last route's edge it is stuck on */
} xd_route_feedback;

/* Capacities fixed at create time; they size the arena. Get defaults from
 * xd_planner_config_default (K <= 12, 40 candidates, 512 waypoints, kNN 64, segments unbatched). */
typedef struct xd_planner_config {
  uint32_t max_segments;           /* K cap, 1 .. 16 */
  uint32_t max_candidates;         /* best-of-N cap, >= 1 (1 for onboard xdiffuser) */
  uint32_t max_waypoints;          /* >= 2 */
  uint32_t max_link_k;             /* kNN cap for start/goal insertion, >= 1 */
  const char* required_env_prefix; /* NULL, or refuse a pack whose env does not start with it */
  int batch_segments;              /* nonzero: one denoiser call per DDIM step for all K segments
                                      (the same plans, bit for bit; ~100 KB more arena), 0: K calls */
  size_t packed_weight_bytes_max;  /* arena for the denoiser's weights in the int8 kernel's packed
                                      form (2 bytes per weight, ~3x faster on Cortex-M DSP; layers
                                      in order while they fit; the same plans). 0 (default): none.
                                      Costs nothing where no kernel uses it (x86) */
} xd_planner_config;

/* The platform's monotonic clock in microseconds (any origin, never decreasing). Must not
 * block. The planner times its stages with it and checks the budget's timeout against it. */
typedef uint64_t (*xd_now_us_fn)(void* context);

/* What one plan call may spend. Zero means "no limit" for each field. */
typedef struct xd_budget {
  uint64_t timeout_us;     /* from the start of the plan call; needs a clock at create */
  uint32_t max_expansions; /* A* expansion cap (the sampler is bounded by the timeout only) */
} xd_budget;

/* xd_plan_request.guidance_scale: take the pack's. */
#define XD_PACK_GUIDANCE (-1.0f)

typedef struct xd_plan_request {
  xd_method method;
  float start[8]; /* raw state, first state_dim used (metres for the point maze) */
  float goal[8];
  uint64_t seed;          /* same pack, request and seed -> bit-identical plan */
  xd_precision precision; /* INT8 is the onboard path and the bit-identical one */
  uint32_t link_k;        /* 0: the pack's graph k */
  uint32_t segments;      /* 0: the pack's default K */
  uint32_t ddim_steps;    /* 0: the pack's default */
  uint32_t candidates;    /* N, 1 .. max_candidates */
  float guidance_scale;   /* eta in [0, 1] (xdiffuser only), or XD_PACK_GUIDANCE (the default):
                             the value the pack's sampler was tuned for */
  xd_route_feedback route_feedback; /* NONE by default */
  float block_radius;               /* > 0, state units (metres): the blocked edge's balls; default 1 */
} xd_plan_request;

/* Per-stage figures of the last plan. The *_us fields are differences of the create-time
 * clock: microseconds for a real clock (an instruction-counting clock gives instructions). */
typedef struct xd_plan_stats {
  uint64_t validate_us, insert_us, search_us, waypoints_us, denoise_us, total_us;
  uint32_t expansions;
  uint32_t route_vertices;
  float route_cost_tdr;
  uint32_t waypoints;
  uint32_t segments;
  uint32_t network_calls;
  uint32_t ddim_steps_done;
} xd_plan_stats;

/* A plan: steps states from the start (index 0) to the goal, one per 0.1 s env step.
 * states/times_s point into the planner's arena and stay valid until its next plan call. */
typedef struct xd_plan_result {
  xd_plan_outcome outcome;
  uint32_t steps;
  uint32_t state_dim;
  const float* states;  /* steps x state_dim, row-major; NULL when steps == 0 */
  const float* times_s; /* steps */
  xd_plan_stats stats;
} xd_plan_result;

typedef struct xd_planner xd_planner; /* opaque; lives inside the caller's buffer */

#define XD_MAX_SAMPLER_STEPS 64

/* The sampler the pack carries (its SMPL section; a version 1 pack has none and reads as a
 * teacher). A teacher: the uniform DDIM schedule, any ddim_steps per request, two network
 * rows (the guidance pair) per segment and step. A distilled student: a fixed schedule of
 * ddim_steps timesteps (requests must ask for 0 or exactly that many) with the guidance folded
 * in: one row per segment and step. */
typedef struct xd_sampler_info {
  uint32_t pack_version;                    /* 1 or 2 */
  uint32_t ddim_steps;                      /* the default (a fixed schedule's length) */
  uint32_t fixed_schedule;                  /* 1: timesteps[0 .. ddim_steps) is the only schedule accepted */
  uint32_t guidance_folded;                 /* 1: one network row per segment and step */
  uint32_t rows_per_step;                   /* 2 or 1: network rows per segment, candidate and DDIM step */
  uint32_t timesteps[XD_MAX_SAMPLER_STEPS]; /* fixed schedules only, decreasing; zeros after */
  float guidance_scale;                     /* the waypoint eta XD_PACK_GUIDANCE takes (teachers: 0.8) */
} xd_sampler_info;

void xd_planner_config_default(xd_planner_config* config);
/* Defaults: xdiffuser, int8, link_k/segments/ddim_steps/guidance eta from the pack, 1 candidate. */
void xd_plan_request_default(xd_plan_request* request);

/* Bytes xd_planner_create needs for this pack and config, handle included. O(pack bytes).
 * Errors: INVALID_ARGUMENT (null, misaligned pack), the pack's own (TRUNCATED, CORRUPT, ...). */
xd_status xd_planner_arena_bytes(const void* pack, size_t pack_bytes, const xd_planner_config* config,
                                 size_t* arena_bytes);

/* Validates the pack in full, builds the planner inside `arena` and seals it. now_us may be
 * NULL (then stage times are 0 and budgets with a timeout are refused). O(V^2) in the graph
 * size: not real-time. Errors: INVALID_ARGUMENT, ARENA_FULL (buffer smaller than
 * xd_planner_arena_bytes), the pack's own errors. *out is set only on XD_STATUS_OK. */
xd_status xd_planner_create(void* arena, size_t arena_bytes, const void* pack, size_t pack_bytes,
                            const xd_planner_config* config, xd_now_us_fn now_us, void* clock_context,
                            xd_planner** out);

/* Plans once. Always fills *result when planner and result are non-null; returns OK when the
 * outcome is determined, an error only for misuse (null arguments, request out of range).
 * No allocation; time bounded by the budget (and by the pack's sizes without one). */
xd_status xd_planner_plan(xd_planner* planner, const xd_plan_request* request, const xd_budget* budget,
                          xd_plan_result* result);

/* Asks a running (or the next) plan call to stop at its next budget poll; the plan returns its
 * best-so-far with outcome TIMEOUT/APPROXIMATE and clears the request. Interrupt-safe. */
void xd_planner_cancel(xd_planner* planner);

/* The pack's env name (e.g. "pointmaze-medium-stitch"), its state dimension, and the most
 * arena bytes ever in use (persistent + scratch), for sizing the buffer. */
const char* xd_planner_env(const xd_planner* planner);
uint32_t xd_planner_state_dim(const xd_planner* planner);
/* The pack's sampler. XD_STATUS_INVALID_ARGUMENT for a NULL planner or out. */
xd_status xd_planner_sampler(const xd_planner* planner, xd_sampler_info* out);
size_t xd_planner_arena_high_water(const xd_planner* planner);

/* FNV-1a 64 over the outcome, steps, state_dim and the state bits: the plan hash that is
 * pinned per pack (packs/plan_hashes.tsv) and compared across architectures. */
uint64_t xd_plan_hash(const xd_plan_result* result);

/* Static names, never NULL: "kArenaFull", "exact", ... */
const char* xd_status_name(xd_status status);
const char* xd_plan_outcome_name(xd_plan_outcome outcome);

#ifdef __cplusplus
}
#endif

#endif /* XD_C_XDIFFUSER_H */
