# tools/make_pack: `xdtool make-pack`, a user's map to a planner pack in one command. It runs
# the learning area's trainers and exporter and the eval area's data, problems and closed loop
# in one process, so it needs both (and LibTorch).
add_library(xd_make_pack STATIC make_pack_budget.cc run_state.cc)
xd_target_defaults(xd_make_pack)
target_include_directories(xd_make_pack PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(xd_make_pack PUBLIC xd_host)

if(TARGET xd_learn_torch AND TARGET xd_eval)
  target_sources(xdtool PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cmd_make_pack.cc)
  target_compile_definitions(xdtool PRIVATE XD_TOOL_MAKE_PACK=1)
  target_link_libraries(xdtool PRIVATE xd_make_pack)
endif()
