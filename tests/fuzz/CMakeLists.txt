# libFuzzer targets (clang). Each runs as a bounded CTest test: XD_FUZZ_SECONDS per target.
set(XD_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs under CTest")

# The CRC loops are a checksum: their comparisons teach the fuzzer nothing, and their trace-cmp
# callbacks took over 60 % of the pack fuzzer's time (perf, every input CRC'd 3-6 times). Edge
# coverage and the sanitizers stay on.
set_source_files_properties(${PROJECT_SOURCE_DIR}/rtcore/src/hash.cc DIRECTORY ${PROJECT_SOURCE_DIR}/rtcore
  PROPERTIES COMPILE_OPTIONS "-fno-sanitize-coverage=trace-cmp")

# xd_add_fuzzer(name SOURCES ... LIBS ... [SEEDS dir] [ARGS libFuzzer flags]): SEEDS is an extra
# read-only corpus (e.g. the shipped packs), ARGS extra flags (e.g. -max_len for big inputs).
function(xd_add_fuzzer name)
  cmake_parse_arguments(ARG "" "SEEDS" "SOURCES;LIBS;ARGS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  # libFuzzer writes new inputs into the first corpus directory: a build-tree one, so that the
  # committed seeds (second directory, read only) stay as they are.
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  add_test(NAME ${name}
    COMMAND ${name} -max_total_time=${XD_FUZZ_SECONDS} -rss_limit_mb=2048 -print_final_stats=1 ${ARG_ARGS}
            ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${ARG_SEEDS})
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 600)
endfunction()

xd_add_fuzzer(fuzz_blob_reader SOURCES blob_reader_fuzz.cc LIBS xd_rtcore)
xd_add_fuzzer(fuzz_can_decoder SOURCES can_decoder_fuzz.cc LIBS xd_can_protocol)
xd_add_fuzzer(fuzz_candump_parse SOURCES candump_parse_fuzz.cc LIBS xd_can_protocol)
# Seeded with synthetic packs of 5-12 KB and one of 38 KB (tests/fuzz/corpus/fuzz_planner_pack/
# synthetic-*.xdp, written by tests/planners/fuzz_pack_seeds.cc): open(), configure() and three
# plans run thousands of times per second. The shipped packs (1.3-1.6 MB) ran ~1.4 times per
# second; they can be given as an extra corpus directory for a run on real networks
# (docs/hardening.md). max_len keeps the 159 KB regression input whole.
xd_add_fuzzer(fuzz_planner_pack SOURCES planner_pack_fuzz.cc LIBS xd_planners ARGS -max_len=262144 -timeout=60)
xd_add_fuzzer(fuzz_sim_io SOURCES sim_io_fuzz.cc LIBS xd_sim_io)
# Every input through the mission parser; the covering-tour solver only on small missions (the
# small-*.xdim seeds, written by tests/planners/fuzz_mission_seeds.cc): ~17,000 runs per CPU s.
xd_add_fuzzer(fuzz_inspection_mission SOURCES inspection_mission_fuzz.cc LIBS xd_planners)
# The inspect commands' inputs (tools/inspect/io): IRIS files; POI lists, counts, envs and
# the mission's k-NN options as parsed.
xd_add_fuzzer(fuzz_iris SOURCES iris_fuzz.cc LIBS xd_inspect_io)
xd_add_fuzzer(fuzz_inspect_inputs SOURCES inspect_inputs_fuzz.cc LIBS xd_inspect_io)

# The map readers (ROS map_server YAML + PGM/PNG, MovingAI .map) and the world built from a map.
xd_add_fuzzer(fuzz_map_reader SOURCES map_reader_fuzz.cc LIBS xd_map)
# The MAVLink 2 stream parser (hal/mavlink.h), as a serial port or datagrams hand it bytes.
xd_add_fuzzer(fuzz_mavlink_parser SOURCES mavlink_parser_fuzz.cc LIBS xd_mavlink)
# make-pack's run-state file (tools/ is not in the fuzz build: its one reader is compiled in).
xd_add_fuzzer(fuzz_make_pack_state SOURCES make_pack_state_fuzz.cc ${PROJECT_SOURCE_DIR}/tools/make_pack/run_state.cc
              LIBS xd_host)
target_include_directories(fuzz_make_pack_state PRIVATE ${PROJECT_SOURCE_DIR}/tools/make_pack)
