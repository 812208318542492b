# xdtool's eval area: closed-loop evaluation (eval) and the planner benchmark (bench --pack).
# The closed loop itself is a library (xd_eval), shared with the shipped-pack tests.
add_library(xd_eval STATIC closed_loop.cc car_closed_loop.cc eval_common.cc eval_summary.cc deadline_sweep.cc map_dataset.cc map_problems.cc multi_agent_loop.cc optimal_steps.cc path_metrics.cc)
xd_target_defaults(xd_eval)
target_include_directories(xd_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
target_link_libraries(xd_eval PUBLIC xd_planners xd_sim xd_car_sim xd_hal xd_host xd_alloc_counter
  nlohmann_json::nlohmann_json)

target_sources(xdtool PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_eval.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_map.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_gen_data_map.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/multi_agent_eval.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/plan_bench.cc)
target_include_directories(xdtool PRIVATE ${PROJECT_SOURCE_DIR}/tools/sim)
target_compile_definitions(xdtool PRIVATE XD_TOOL_EVAL=1)
target_link_libraries(xdtool PRIVATE xd_eval xd_graph_bench)
