# Closed-loop functional tests of every shipped planner pack (packs/*.xdp): plans on fixed
# problems must reach the goal in the Box2D maze, allocate nothing, and be deterministic.
file(GLOB xd_shipped_packs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/packs/*.xdp)
if(TARGET xd_eval AND xd_shipped_packs)
  xd_add_test(shipped_pack_closed_loop_test SOURCES shipped_pack_closed_loop_test.cc LIBS xd_eval LABELS "planners;packs")
  target_compile_definitions(shipped_pack_closed_loop_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()

# Several agents on the shipped medium pack in one Box2D world (issue 11).
if(TARGET xd_eval AND EXISTS ${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp)
  xd_add_test(multi_agent_closed_loop_test SOURCES multi_agent_closed_loop_test.cc LIBS xd_eval LABELS "planners;packs")
  target_compile_definitions(multi_agent_closed_loop_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()

# The evaluator's map-aware optimum of a problem (steps-to-goal ratios in xdtool eval).
if(TARGET xd_eval)
  xd_add_test(optimal_steps_test SOURCES optimal_steps_test.cc LIBS xd_eval LABELS "sim")
endif()
