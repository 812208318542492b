# The C API from plain C: plans the five OGBench tasks of a pack and prints outcome and plan hash.
add_executable(xd_plan_tasks main.c)
xd_c_target_defaults(xd_plan_tasks)
target_link_libraries(xd_plan_tasks PRIVATE xd_plan_tasks_lib)
