# Closed-loop functional tests of every shipped planner pack (packs/*.xdp): plans on fixed
# problems must reach the goal in the Box2D maze, allocate nothing, and be deterministic.
file(GLOB xd_shipped_packs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/packs/*.xdp)
if(TARGET xd_eval AND xd_shipped_packs)
  xd_add_test(shipped_pack_closed_loop_test SOURCES shipped_pack_closed_loop_test.cc LIBS xd_eval LABELS "planners;packs;asan")
  target_compile_definitions(shipped_pack_closed_loop_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()

# Several agents on the shipped medium pack in one Box2D world.
if(TARGET xd_eval AND EXISTS ${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp)
  xd_add_test(multi_agent_closed_loop_test SOURCES multi_agent_closed_loop_test.cc LIBS xd_eval LABELS "planners;packs")
  target_compile_definitions(multi_agent_closed_loop_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()

# The evaluator's map-aware optimum of a problem (steps-to-goal ratios in xdtool eval).
if(TARGET xd_eval)
  xd_add_test(optimal_steps_test SOURCES optimal_steps_test.cc LIBS xd_eval LABELS "sim")
endif()

# A user's map as the evaluator's world (docs/maps.md): optimum, expert closed loop, problems,
# pictures, and the shipped large pack on a map of its own maze.
if(TARGET xd_eval)
  xd_add_test(map_world_test SOURCES map_world_test.cc LIBS xd_eval LABELS "sim")
  target_compile_definitions(map_world_test PRIVATE XD_TEST_MAP_DIR="${PROJECT_SOURCE_DIR}/tests/maps"
                                                    XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()

# `xdtool map` and `xdtool eval --map` on the shipped test maze, and every bad map of tests/maps/bad.
if(TARGET xdtool AND EXISTS ${PROJECT_SOURCE_DIR}/packs/pointmaze-large-stitch.xdp)
  add_test(NAME map_cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/map_cli_test.sh $<TARGET_FILE:xdtool> ${PROJECT_SOURCE_DIR}/tests/maps
            ${PROJECT_SOURCE_DIR}/packs/pointmaze-large-stitch.xdp)
  set_tests_properties(map_cli PROPERTIES LABELS "tools;sim" TIMEOUT 300)
endif()

# The host programs on hostile input: every defect the hostile-input probe found (docs/hardening.md).
if(TARGET xdtool AND TARGET xdiffuserd AND EXISTS ${PROJECT_SOURCE_DIR}/packs/pointmaze-giant-stitch.xdp)
  add_test(NAME cli_hardening
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_hardening_test.sh $<TARGET_FILE:xdtool> $<TARGET_FILE:xdiffuserd>
            ${PROJECT_SOURCE_DIR}/packs/pointmaze-giant-stitch.xdp)
  set_tests_properties(cli_hardening PROPERTIES LABELS "tools" TIMEOUT 300)
endif()

# Every integer option of xdtool, xdiffuserd and xd_vehicle_sim is decimal and range-checked.
if(TARGET xdtool AND TARGET xdiffuserd AND TARGET xd_vehicle_sim AND EXISTS ${PROJECT_SOURCE_DIR}/packs/pointmaze-giant-stitch.xdp)
  add_test(NAME integer_options
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integer_options_test.sh $<TARGET_FILE:xdtool> $<TARGET_FILE:xdiffuserd>
            $<TARGET_FILE:xd_vehicle_sim> ${PROJECT_SOURCE_DIR}/packs/pointmaze-giant-stitch.xdp)
  set_tests_properties(integer_options PROPERTIES LABELS "tools" TIMEOUT 120)
endif()

# The tools' outputs (atomic, checked, valid JSON) and the inputs that were ignored or crashed.
if(TARGET xdtool AND TARGET xdiffuserd AND EXISTS ${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp
   AND EXISTS ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp)
  add_test(NAME host_outputs
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/host_outputs_test.sh $<TARGET_FILE:xdtool> $<TARGET_FILE:xdiffuserd>
            ${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp
            ${CMAKE_CURRENT_SOURCE_DIR}/inputs/mission-for-another-graph.xdim)
  set_tests_properties(host_outputs PROPERTIES LABELS "tools" TIMEOUT 600)
endif()

# The operator tools: `xdtool can encode | decode` (docs/can-protocol.md).
if(TARGET xdtool)
  add_test(NAME can_operator_tools
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/can_tool_test.sh $<TARGET_FILE:xdtool> ${PROJECT_SOURCE_DIR}/hal/can/xdiffuser.dbc)
  set_tests_properties(can_operator_tools PROPERTIES LABELS "tools;hal" TIMEOUT 60)
endif()

# `xdtool unpack`: a pack's networks back to float files and re-exported (docs/learning.md).
if(TARGET xdtool AND TARGET xd_learn_torch)
  add_test(NAME unpack_roundtrip
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unpack_roundtrip_test.sh $<TARGET_FILE:xdtool>)
  set_tests_properties(unpack_roundtrip PROPERTIES LABELS "tools;learn" TIMEOUT 120)
endif()

# `xdtool probe-denoiser`: the architecture probe's measurements hold their invariants.
if(TARGET xdtool AND TARGET xd_learn_torch)
  add_test(NAME probe_denoiser
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/probe_denoiser_test.sh $<TARGET_FILE:xdtool>)
  set_tests_properties(probe_denoiser PROPERTIES LABELS "tools;learn" TIMEOUT 120)
endif()

# The car evaluation's pieces: Reeds-Shepp joiner, knot curvature, plan shapes, closed loop, JSON.
if(TARGET xd_eval)
  xd_add_test(car_eval_test SOURCES car_eval_test.cc LIBS xd_eval LABELS "sim;tools")
endif()

# `xdtool make-pack`'s budget and its run-state file (tools/make_pack).
if(TARGET xd_make_pack)
  xd_add_test(make_pack_budget_test SOURCES make_pack_budget_test.cc LIBS xd_make_pack LABELS "tools;learn")
endif()

# `xdtool make-pack` end to end on a tiny map with a tiny budget: the plumbing, the resume
# paths and the refusals (docs/maps.md).
if(TARGET xdtool AND TARGET xd_learn_torch AND TARGET xd_eval)
  add_test(NAME make_pack
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make_pack_test.sh $<TARGET_FILE:xdtool>)
  set_tests_properties(make_pack PROPERTIES LABELS "tools;learn" TIMEOUT 900)
endif()
