xd_add_test(planners_search_test
  SOURCES route_search_test.cc waypoints_test.cc plan_follower_test.cc
  LIBS xd_planners LABELS "planners;asan")

xd_add_test(planners_prioritized_test
  SOURCES prioritized_planner_test.cc
  LIBS xd_planners LABELS "planners;noheap")

# The plan call end to end, on a synthetic pack made by the real exporter (tools/learn).
if(TARGET xd_learn)
  xd_add_test(planners_planner_test
    SOURCES planner_test.cc synthetic_pack.cc
    LIBS xd_planners xd_learn LABELS "planners;asan")
endif()

# The onboard covering-tour solver and the inspection mission file (issue 10).
xd_add_test(planners_covering_tour_test
  SOURCES covering_tour_test.cc inspection_flight_test.cc
  LIBS xd_planners LABELS "planners;noheap;drone")

# Arena sizes from a measuring dry run of configure, against the shipped medium pack.
if(EXISTS ${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp)
  xd_add_test(planners_arena_sizing_test
    SOURCES arena_sizing_test.cc
    LIBS xd_planners xd_host LABELS "planners;asan;packs")
  target_compile_definitions(planners_arena_sizing_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()
