# xdtool's eval area: closed-loop evaluation (eval) and the planner benchmark (bench --pack).
# Needs the maze world (sim) and the planners; the heap counter checks every plan() call.
target_sources(xdtool PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/eval_common.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_eval.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/plan_bench.cc)
target_include_directories(xdtool PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tools/sim)
target_compile_definitions(xdtool PRIVATE XD_TOOL_EVAL=1)
target_link_libraries(xdtool PRIVATE xd_planners xd_sim xd_hal xd_alloc_counter)
