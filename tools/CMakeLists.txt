# tools: the host-side CLI xdtool (data generation, training, export, evaluation, plots, bench).
find_package(benchmark 1.7 REQUIRED)

# Kernel benchmarks, shared by the standalone binary and `xdtool bench`.
add_library(xd_kernel_bench STATIC bench/kernel_bench.cc)
xd_target_defaults(xd_kernel_bench)
target_include_directories(xd_kernel_bench PUBLIC bench)
target_link_libraries(xd_kernel_bench PUBLIC xd_rtcore benchmark::benchmark)

# The route search against Boost Graph Library's Dijkstra (`xdtool bench --pack`).
find_package(Boost 1.74 REQUIRED)
add_library(xd_graph_bench STATIC bench/graph_search_bench.cc)
xd_target_defaults(xd_graph_bench)
target_include_directories(xd_graph_bench PUBLIC bench)
target_link_libraries(xd_graph_bench PUBLIC xd_planners PRIVATE Boost::headers)

add_executable(xd_bench_kernels bench/kernel_bench_main.cc)
xd_target_defaults(xd_bench_kernels)
target_link_libraries(xd_bench_kernels PRIVATE xd_kernel_bench)

add_executable(xdtool
  xdtool/main.cc
  xdtool/commands.cc
  xdtool/cmd_bench.cc
  xdtool/cmd_inspect.cc
  xdtool/cmd_can.cc)
xd_target_defaults(xdtool)
target_include_directories(xdtool PRIVATE xdtool)
find_package(nlohmann_json 3.10 CONFIG REQUIRED)  # every JSON xdtool writes
target_link_libraries(xdtool PRIVATE xd_rtcore xd_hal xd_host_cli xd_kernel_bench nlohmann_json::nlohmann_json)
install(TARGETS xdtool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Areas of xdtool: each tools/<area>/CMakeLists.txt adds its sources with target_sources(xdtool ...)
# and defines XD_TOOL_<AREA> on xdtool, which switches its entries on in commands.cc.
foreach(area sim learn eval inspect make_pack)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
