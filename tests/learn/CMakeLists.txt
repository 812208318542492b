# Learning pipeline tests. learn_pack_test needs no LibTorch; learn_smoke_test trains tiny
# models end to end (seconds) and runs the int8-vs-LibTorch parity check on them;
# pack_parity_test checks every shipped pack in packs/ against its golden rows.
if(NOT TARGET xd_learn)
  return()
endif()

xd_add_test(learn_pack_test SOURCES pack_test.cc LIBS xd_learn LABELS learn)
xd_add_test(learn_data_test SOURCES learn_data_test.cc LIBS xd_learn LABELS learn)

xd_add_test(pack_parity_test SOURCES pack_parity_test.cc LIBS xd_planners LABELS "learn;parity")
target_compile_definitions(pack_parity_test PRIVATE XD_PACKS_DIR="${PROJECT_SOURCE_DIR}/packs")

if(TARGET xd_learn_torch)
  xd_add_test(learn_smoke_test SOURCES smoke_test.cc LIBS xd_learn_torch LABELS "learn;parity")
endif()

# Data-parallel training (c10d: TCPStore + Gloo) with real processes on loopback: 2 ranks equal
# one process on the same global batch, repeat bit for bit, and fail fast when a rank dies.
if(TARGET xd_learn_torch AND TARGET xdtool)
  add_executable(float_net_diff float_net_diff.cc)
  xd_target_defaults(float_net_diff)
  target_link_libraries(float_net_diff PRIVATE xd_learn)
  add_test(NAME learn_data_parallel
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/data_parallel_test.sh $<TARGET_FILE:xdtool> $<TARGET_FILE:float_net_diff>)
  set_tests_properties(learn_data_parallel PROPERTIES LABELS learn TIMEOUT 300)
  # The same for xdtool distill, with a stop mid-round and a resume on 1 and 2 ranks.
  add_test(NAME learn_distill_data_parallel
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/distill_data_parallel_test.sh $<TARGET_FILE:xdtool> $<TARGET_FILE:float_net_diff>)
  set_tests_properties(learn_distill_data_parallel PROPERTIES LABELS learn TIMEOUT 300)
endif()

# GCC 12 reports -Wnull-dereference false positives through std::vector::data() in these tests.
foreach(t learn_pack_test learn_data_test pack_parity_test learn_smoke_test)
  if(TARGET ${t})
    target_compile_options(${t} PRIVATE -Wno-null-dereference)
  endif()
endforeach()

# The onboard cost of one denoiser pass (not a test: run it by hand, numbers in docs/learning.md).
find_package(benchmark 1.7 REQUIRED)
add_executable(learn_denoiser_bench denoiser_bench.cc)
xd_target_defaults(learn_denoiser_bench)
target_compile_options(learn_denoiser_bench PRIVATE -Wno-null-dereference)
target_link_libraries(learn_denoiser_bench PRIVATE xd_learn benchmark::benchmark)

# The TDR evaluator (knows the maze map; the learners do not). Run by hand on a trained run.
if(TARGET xd_sim)
  add_executable(learn_tdr_maze_eval tdr_maze_eval.cc)
  xd_target_defaults(learn_tdr_maze_eval)
  target_compile_options(learn_tdr_maze_eval PRIVATE -Wno-null-dereference)
  target_link_libraries(learn_tdr_maze_eval PRIVATE xd_learn xd_sim xd_sim_io)
endif()
