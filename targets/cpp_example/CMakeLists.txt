# The C++ API in a few lines (the README's example): configure a Planner on a pack, plan once.
add_executable(xd_plan_once plan_once.cc)
xd_target_defaults(xd_plan_once)
target_link_libraries(xd_plan_once PRIVATE xd_planners)
