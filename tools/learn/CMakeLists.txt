# tools/learn: the learning pipeline (LibTorch trainers, graph builder, quantizer, pack writer)
# and its xdtool commands. LibTorch is confined to trainers.cc and data_parallel.cc inside
# xd_learn_torch; everything else (xd_learn) builds and is tested without it.
find_package(Torch QUIET)

add_library(xd_learn STATIC
  float_net.cc
  quantizer.cc
  schedule.cc
  graph_builder.cc
  learn_data.cc
  pack_writer.cc
  pack_export.cc)
xd_target_defaults(xd_learn)
target_include_directories(xd_learn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# sim/ only for the Dataset struct (header-only): the learners never see a maze map.
target_include_directories(xd_learn PUBLIC ${PROJECT_SOURCE_DIR}/sim/include)
target_link_libraries(xd_learn PUBLIC xd_planners xd_rtcore PRIVATE xd_host)

# xdtool inspect understands planner packs whenever this folder is built.
target_link_libraries(xdtool PRIVATE xd_planners)
target_compile_definitions(xdtool PRIVATE XD_TOOL_PACKS=1)

if(Torch_FOUND)
  # data_parallel.cc: c10d (TCPStore, ProcessGroupGloo) of Debian's LibTorch; Gloo's headers
  # come from libgloo-dev.
  add_library(xd_learn_torch STATIC trainers.cc data_parallel.cc)
  xd_target_defaults(xd_learn_torch)
  # LibTorch's own headers warn under our flags; they are system headers here.
  target_include_directories(xd_learn_torch SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
  # xd_sim: the maze map of the architecture probe's evaluator (probe_denoiser), never the trainers'.
  find_library(XD_GLOO_LIBRARY gloo REQUIRED)
  target_link_libraries(xd_learn_torch PUBLIC xd_learn PRIVATE xd_sim xd_host ${TORCH_LIBRARIES} ${XD_GLOO_LIBRARY})
  target_compile_options(xd_learn_torch PRIVATE ${TORCH_CXX_FLAGS})

  target_sources(xdtool PRIVATE cmd_learn.cc local_ranks.cc)
  target_compile_definitions(xdtool PRIVATE XD_TOOL_LEARN=1)
  target_link_libraries(xdtool PRIVATE xd_learn_torch)
  if(TARGET xd_sim_io)
    target_link_libraries(xdtool PRIVATE xd_sim_io)
  endif()
else()
  message(STATUS "LibTorch not found: xdtool builds without train-tdr/build-graph/train-denoiser/export")
endif()
