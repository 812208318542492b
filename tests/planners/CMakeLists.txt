xd_add_test(planners_search_test
  SOURCES route_search_test.cc waypoints_test.cc plan_follower_test.cc
  LIBS xd_planners LABELS "planners;asan")

xd_add_test(planners_prioritized_test
  SOURCES prioritized_planner_test.cc
  LIBS xd_planners LABELS "planners;noheap")

# The plan call end to end, on a synthetic pack made by the real exporter (tools/learn).
if(TARGET xd_learn)
  xd_add_test(planners_planner_test
    SOURCES planner_test.cc synthetic_pack.cc
    LIBS xd_planners xd_learn LABELS "planners;asan")
  target_compile_definitions(planners_planner_test PRIVATE
    XD_FUZZ_PACK_CORPUS="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_planner_pack")
  # The onboard insertion of a mission's viewpoints, on a synthetic 6-D pack.
  xd_add_test(planners_viewpoint_graph_test
    SOURCES viewpoint_graph_test.cc synthetic_pack.cc
    LIBS xd_planners xd_learn LABELS "planners;noheap;drone")
endif()

# The planner-pack fuzzer's seeds (tests/fuzz/corpus/fuzz_planner_pack/synthetic-*.xdp): small
# synthetic packs from the real exporter; the committed ones must be what it writes today, and
# no other synthetic-* seed may linger.
if(TARGET xd_learn)
  add_executable(xd_fuzz_pack_seeds fuzz_pack_seeds.cc synthetic_pack.cc)
  xd_target_defaults(xd_fuzz_pack_seeds)
  target_include_directories(xd_fuzz_pack_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(xd_fuzz_pack_seeds PRIVATE xd_planners xd_learn xd_host)
  add_test(NAME fuzz_pack_seeds_current
    COMMAND bash -c "out=$(mktemp -d) && trap 'rm -rf $out' EXIT && $<TARGET_FILE:xd_fuzz_pack_seeds> $out >/dev/null && for f in $out/*.xdp; do cmp $f ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_planner_pack/$(basename $f) || exit 1; done && for f in ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_planner_pack/synthetic-*; do [ -e $out/$(basename $f) ] || { echo \"stale seed $f\"; exit 1; }; done")
  set_tests_properties(fuzz_pack_seeds_current PROPERTIES LABELS "planners;fuzz-seeds" TIMEOUT 60)
endif()

# The inspection-mission fuzzer's small seeds (tests/fuzz/corpus/fuzz_inspection_mission/small-*):
# written by the real encoder; the committed ones must be what it writes today, and no other
# small-* seed may linger.
add_executable(xd_fuzz_mission_seeds fuzz_mission_seeds.cc)
xd_target_defaults(xd_fuzz_mission_seeds)
target_link_libraries(xd_fuzz_mission_seeds PRIVATE xd_planners)
add_test(NAME fuzz_mission_seeds_current
  COMMAND bash -c "out=$(mktemp -d) && trap 'rm -rf $out' EXIT && $<TARGET_FILE:xd_fuzz_mission_seeds> $out >/dev/null && for f in $out/*.xdim; do cmp $f ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_inspection_mission/$(basename $f) || exit 1; done && for f in ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_inspection_mission/small-*; do [ -e $out/$(basename $f) ] || { echo \"stale seed $f\"; exit 1; }; done")
set_tests_properties(fuzz_mission_seeds_current PROPERTIES LABELS "planners;fuzz-seeds" TIMEOUT 60)

# The onboard covering-tour solver and the inspection mission file.
xd_add_test(planners_covering_tour_test
  SOURCES covering_tour_test.cc inspection_flight_test.cc
  LIBS xd_planners LABELS "planners;noheap;drone")

# Arena sizes from a measuring dry run of configure, against the shipped medium pack.
if(EXISTS ${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp)
  xd_add_test(planners_arena_sizing_test
    SOURCES arena_sizing_test.cc
    LIBS xd_planners xd_host LABELS "planners;asan;packs")
  target_compile_definitions(planners_arena_sizing_test PRIVATE XD_PACK_DIR="${PROJECT_SOURCE_DIR}/packs")
endif()
