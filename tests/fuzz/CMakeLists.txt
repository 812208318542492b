# libFuzzer targets (clang). Each runs as a bounded CTest test: XD_FUZZ_SECONDS per target.
set(XD_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs under CTest")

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
# Seeded with the shipped packs (1.3-1.6 MB each): configure() and plan() on real networks.
xd_add_fuzzer(fuzz_planner_pack SOURCES planner_pack_fuzz.cc LIBS xd_planners
  SEEDS ${PROJECT_SOURCE_DIR}/packs ARGS -max_len=2097152 -timeout=60)
xd_add_fuzzer(fuzz_sim_io SOURCES sim_io_fuzz.cc LIBS xd_sim_io)
xd_add_fuzzer(fuzz_inspection_mission SOURCES inspection_mission_fuzz.cc LIBS xd_planners)
# The inspect commands' inputs (tools/inspect/io): IRIS files; POI lists, counts, envs and
# the mission's k-NN options as parsed.
xd_add_fuzzer(fuzz_iris SOURCES iris_fuzz.cc LIBS xd_inspect_io)
xd_add_fuzzer(fuzz_inspect_inputs SOURCES inspect_inputs_fuzz.cc LIBS xd_inspect_io)

# The map readers (ROS map_server YAML + PGM/PNG, MovingAI .map) and the world built from a map.
xd_add_fuzzer(fuzz_map_reader SOURCES map_reader_fuzz.cc LIBS xd_map)
# The MAVLink 2 stream parser (hal/mavlink.h), as a serial port or datagrams hand it bytes.
xd_add_fuzzer(fuzz_mavlink_parser SOURCES mavlink_parser_fuzz.cc LIBS xd_mavlink)
