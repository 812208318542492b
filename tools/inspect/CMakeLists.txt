# xdtool's inspect area: the drone bridge world's gen-data, `mission` and `tour`,
# and xd_inspect, the host references of the covering tour (Held-Karp, CBC MILP); the IRIS files
# and the commands' input checks are in io/ (xd_inspect_io, built and fuzzed everywhere).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CBC REQUIRED IMPORTED_TARGET cbc osi-clp)

add_library(xd_inspect STATIC
  src/exact_tour.cc
  src/scf_milp.cc
  src/viewpoints.cc
  src/viewpoints_cgal.cc
  src/mission_file.cc
  src/survey.cc
  src/survey_pictures.cc)
xd_target_defaults(xd_inspect)
target_include_directories(xd_inspect PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(xd_inspect PUBLIC xd_inspect_io xd_planners xd_drone_sim xd_rtcore PRIVATE PkgConfig::CBC xd_hal xd_host xd_sim_io
  xd_alloc_counter)
# CGAL stays in one translation unit (about 12 s and 1.1 GB to compile).
find_package(CGAL 5.5 REQUIRED)
target_link_libraries(xd_inspect PRIVATE CGAL::CGAL)
# CBC's headers trip the project's warnings; they are third-party.
set_source_files_properties(src/scf_milp.cc PROPERTIES COMPILE_OPTIONS "-Wno-shadow;-Wno-unused-parameter;-Wno-cast-align")

target_sources(xdtool PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_gen_data_drone.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_tour.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_mission.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_survey.cc)
target_include_directories(xdtool PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../sim)
target_compile_definitions(xdtool PRIVATE XD_TOOL_INSPECT=1)
find_package(nlohmann_json 3.10 CONFIG REQUIRED)  # survey's JSON
target_link_libraries(xdtool PRIVATE xd_drone_sim xd_inspect xd_host_cli nlohmann_json::nlohmann_json)
