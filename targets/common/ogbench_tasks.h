/* The five OGBench evaluation tasks per PointMaze (ogbench/locomaze/maze.py: set_tasks) as
 * fixed cell pairs, for C programs that cannot link sim/. Starts and goals are the cell centres
 * (x = 4 j - 4, y = 4 i - 4 metres), without OGBench's +-1 m reset noise, so that a plan is a
 * pure function of the pack and the seed. tests/planners/c_api_test.cc checks these against
 * sim::ogbench_tasks. */
#ifndef XD_TARGETS_OGBENCH_TASKS_H
#define XD_TARGETS_OGBENCH_TASKS_H

#define XD_OGBENCH_TASKS 5

#ifdef __cplusplus
extern "C" {
#endif

typedef struct xd_ogbench_task {
  int init_i, init_j, goal_i, goal_j;
} xd_ogbench_task;

/* The task table of the maze named by an env such as "pointmaze-medium-stitch", or NULL. */
const xd_ogbench_task* xd_ogbench_tasks_for_env(const char* env);
/* A cell's centre in metres. */
void xd_ogbench_cell_center(int i, int j, float* x_m, float* y_m);

#ifdef __cplusplus
}
#endif

#endif
