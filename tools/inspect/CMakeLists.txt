# xdtool's inspect area (issue 10): the drone bridge world's gen-data, `mission` and `tour`.
target_sources(xdtool PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_gen_data_drone.cc)
target_include_directories(xdtool PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../sim)
target_compile_definitions(xdtool PRIVATE XD_TOOL_INSPECT=1)
target_link_libraries(xdtool PRIVATE xd_drone_sim)
