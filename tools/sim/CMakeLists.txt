# xdtool's sim area: gen-data, plot, demo.
target_sources(xdtool PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cli_args.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_gen_data.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_plot.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_demo.cc)
target_compile_definitions(xdtool PRIVATE XD_TOOL_SIM=1)
target_link_libraries(xdtool PRIVATE xd_sim xd_car_sim)
