xd_add_test(planners_search_test
  SOURCES route_search_test.cc waypoints_test.cc
  LIBS xd_planners LABELS planners)
