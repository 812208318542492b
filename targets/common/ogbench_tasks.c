#include "ogbench_tasks.h"

#include <string.h>

static const xd_ogbench_task kMedium[XD_OGBENCH_TASKS] = {
    {1, 1, 6, 6}, {6, 1, 1, 6}, {5, 3, 4, 2}, {6, 5, 6, 1}, {2, 6, 1, 1}};
static const xd_ogbench_task kLarge[XD_OGBENCH_TASKS] = {
    {1, 1, 7, 10}, {5, 4, 7, 1}, {7, 4, 1, 10}, {3, 8, 5, 4}, {1, 1, 5, 4}};
static const xd_ogbench_task kGiant[XD_OGBENCH_TASKS] = {
    {1, 1, 10, 14}, {1, 14, 10, 1}, {8, 14, 1, 1}, {8, 3, 5, 12}, {5, 9, 3, 8}};

static int has_prefix(const char* s, const char* prefix) { return strncmp(s, prefix, strlen(prefix)) == 0; }

const xd_ogbench_task* xd_ogbench_tasks_for_env(const char* env) {
  if (env == NULL) return NULL;
  if (has_prefix(env, "pointmaze-medium")) return kMedium;
  if (has_prefix(env, "pointmaze-large")) return kLarge;
  if (has_prefix(env, "pointmaze-giant")) return kGiant;
  return NULL;
}

void xd_ogbench_cell_center(int i, int j, float* x_m, float* y_m) {
  *x_m = 4.0f * (float)j - 4.0f;
  *y_m = 4.0f * (float)i - 4.0f;
}
