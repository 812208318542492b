#include "plan_tasks.h"

#include "ogbench_tasks.h"

#define XD_LINE_BYTES 256

void xd_append_text(char* buf, size_t size, size_t* pos, const char* text) {
  while (*text != '\0' && *pos + 1 < size) buf[(*pos)++] = *text++;
  buf[*pos] = '\0';
}

void xd_append_u64(char* buf, size_t size, size_t* pos, unsigned long long value) {
  char digits[24];
  int n = 0;
  do {
    digits[n++] = (char)('0' + (int)(value % 10u));
    value /= 10u;
  } while (value != 0u);
  while (n > 0 && *pos + 1 < size) buf[(*pos)++] = digits[--n];
  buf[*pos] = '\0';
}

void xd_append_hex64(char* buf, size_t size, size_t* pos, unsigned long long value) {
  static const char kHex[] = "0123456789abcdef";
  int shift;
  for (shift = 60; shift >= 0 && *pos + 1 < size; shift -= 4) buf[(*pos)++] = kHex[(value >> shift) & 0xfu];
  buf[*pos] = '\0';
}

static void field_u64(char* line, size_t* pos, const char* name, unsigned long long value) {
  xd_append_text(line, XD_LINE_BYTES, pos, name);
  xd_append_u64(line, XD_LINE_BYTES, pos, value);
}

static int fail(const xd_task_run* run, const char* what, xd_status status) {
  char line[XD_LINE_BYTES];
  size_t pos = 0;
  xd_append_text(line, sizeof(line), &pos, "xd-error ");
  xd_append_text(line, sizeof(line), &pos, what);
  xd_append_text(line, sizeof(line), &pos, ": ");
  xd_append_text(line, sizeof(line), &pos, xd_status_name(status));
  run->write_line(line);
  return 1;
}

static void write_plan_lines(const xd_task_run* run, const char* env, int task, const xd_plan_result* r) {
  char line[XD_LINE_BYTES];
  size_t pos = 0;
  const xd_plan_stats* s = &r->stats;
  xd_append_text(line, sizeof(line), &pos, "xd-plan env=");
  xd_append_text(line, sizeof(line), &pos, env);
  field_u64(line, &pos, " task=", (unsigned long long)task);
  xd_append_text(line, sizeof(line), &pos, " outcome=");
  xd_append_text(line, sizeof(line), &pos, xd_plan_outcome_name(r->outcome));
  field_u64(line, &pos, " steps=", r->steps);
  xd_append_text(line, sizeof(line), &pos, " hash=");
  xd_append_hex64(line, sizeof(line), &pos, xd_plan_hash(r));
  run->write_line(line);

  pos = 0;
  field_u64(line, &pos, "xd-stages task=", (unsigned long long)task);
  xd_append_text(line, sizeof(line), &pos, " unit=");
  xd_append_text(line, sizeof(line), &pos, run->clock_unit != NULL ? run->clock_unit : "none");
  field_u64(line, &pos, " validate=", s->validate_us);
  field_u64(line, &pos, " insert=", s->insert_us);
  field_u64(line, &pos, " search=", s->search_us);
  field_u64(line, &pos, " waypoints=", s->waypoints_us);
  field_u64(line, &pos, " denoise=", s->denoise_us);
  field_u64(line, &pos, " total=", s->total_us);
  run->write_line(line);
}

/* The sampler the pack carries: "xd-sampler pack_version=V ddim_steps=S schedule=uniform|fixed
 * guidance=pair|folded rows_per_step=R". */
static void write_sampler_line(const xd_task_run* run, const xd_planner* planner) {
  char line[XD_LINE_BYTES];
  size_t pos = 0;
  xd_sampler_info info;
  if (xd_planner_sampler(planner, &info) != XD_STATUS_OK) return;
  field_u64(line, &pos, "xd-sampler pack_version=", info.pack_version);
  field_u64(line, &pos, " ddim_steps=", info.ddim_steps);
  xd_append_text(line, sizeof(line), &pos, info.fixed_schedule ? " schedule=fixed" : " schedule=uniform");
  xd_append_text(line, sizeof(line), &pos, info.guidance_folded ? " guidance=folded" : " guidance=pair");
  field_u64(line, &pos, " rows_per_step=", info.rows_per_step);
  run->write_line(line);
}

int xd_plan_ogbench_tasks(const xd_task_run* run) {
  xd_planner_config config;
  xd_planner* planner = NULL;
  size_t needed = 0;
  xd_status status;
  const xd_ogbench_task* tasks;
  const char* env;
  int t;
  char line[XD_LINE_BYTES];
  size_t pos = 0;

  xd_planner_config_default(&config);
  config.max_candidates = 1; /* the onboard xdiffuser setting: one sample */
  config.batch_segments = run->batch_segments;
  status = xd_planner_arena_bytes(run->pack, run->pack_bytes, &config, &needed);
  if (status != XD_STATUS_OK) return fail(run, "arena_bytes", status);
  if (run->pack_weights && needed < run->arena_bytes) {
    config.packed_weight_bytes_max = run->arena_bytes - needed;
    status = xd_planner_arena_bytes(run->pack, run->pack_bytes, &config, &needed);
    if (status != XD_STATUS_OK) return fail(run, "arena_bytes", status);
  }
  if (needed > run->arena_bytes) return fail(run, "arena buffer too small", XD_STATUS_ARENA_FULL);
  status = xd_planner_create(run->arena, run->arena_bytes, run->pack, run->pack_bytes, &config, run->clock,
                             run->clock_context, &planner);
  if (status != XD_STATUS_OK) return fail(run, "create", status);
  env = xd_planner_env(planner);
  write_sampler_line(run, planner);
  tasks = xd_ogbench_tasks_for_env(env);
  if (tasks == NULL) return fail(run, "no OGBench task table for this env", XD_STATUS_NOT_FOUND);

  for (t = 0; t < XD_OGBENCH_TASKS; ++t) {
    xd_plan_request request;
    xd_budget budget = {0, 0};
    xd_plan_result result;
    xd_plan_request_default(&request);
    xd_ogbench_cell_center(tasks[t].init_i, tasks[t].init_j, &request.start[0], &request.start[1]);
    xd_ogbench_cell_center(tasks[t].goal_i, tasks[t].goal_j, &request.goal[0], &request.goal[1]);
    request.seed = (uint64_t)(t + 1);
    if (run->plan_hook != NULL) run->plan_hook(run, t + 1, NULL);
    status = xd_planner_plan(planner, &request, &budget, &result);
    if (status != XD_STATUS_OK) return fail(run, "plan", status);
    write_plan_lines(run, env, t + 1, &result);
    if (run->plan_hook != NULL) run->plan_hook(run, t + 1, &result);
  }
  field_u64(line, &pos, "xd-memory arena_bytes=", needed);
  field_u64(line, &pos, " high_water_bytes=", xd_planner_arena_high_water(planner));
  run->write_line(line);
  return 0;
}
