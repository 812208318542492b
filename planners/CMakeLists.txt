# planners: graph search, waypoints, the guided compositional sampler and the XDiffuser facade.
# Same rules as rtcore (xd_realtime_target): no heap after configure, no exceptions, no RTTI.
# plan_follower.cc: the one tracking policy (daemon, xdtool eval, HIL).
# Keep the source list one file per line (two engineers add to it).
xd_add_library(xd_planners STATIC ALIAS planners
  src/planner_pack.cc
  src/quantized_mlp.cc
  src/route_search.cc
  src/edge_blocks.cc
  src/waypoints.cc
  src/compositional_sampler.cc
  src/xdiffuser_planner.cc
  src/reservation_table.cc
  src/prioritized_planner.cc
  src/xdiffuser_planner_along.cc
  src/multi_agent_planner.cc
  src/covering_tour.cc
  src/inspection_mission.cc
  src/part_clearance.cc
  src/inspection_flight.cc
  src/viewpoint_graph.cc
  src/plan_follower.cc
  src/car_tracker.cc
  src/c_api.cc
)
xd_realtime_target(xd_planners)
target_include_directories(xd_planners PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(xd_planners PUBLIC xd_rtcore)
set_target_properties(xd_planners PROPERTIES POSITION_INDEPENDENT_CODE ON)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
