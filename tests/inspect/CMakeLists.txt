# Covering-tour references and IRIS files.
xd_add_test(inspect_tour_test
  SOURCES tour_reference_test.cc viewpoints_test.cc
  LIBS xd_inspect LABELS "inspect;drone")

# The survey end to end on the shipped drone pack.
if(EXISTS ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp)
  xd_add_test(inspect_survey_test SOURCES survey_test.cc LIBS xd_inspect LABELS "inspect;drone")
  target_compile_definitions(inspect_survey_test PRIVATE
    XD_DRONE_PACK="${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp"
    XD_MAZE_PACK="${PROJECT_SOURCE_DIR}/packs/pointmaze-medium-stitch.xdp")
endif()
if(TARGET xdtool AND EXISTS ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp)
  add_test(NAME survey_cli_drone
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/survey_cli_test.sh $<TARGET_FILE:xdtool>
                   ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp)
  set_tests_properties(survey_cli_drone PROPERTIES LABELS "inspect;drone;tools" TIMEOUT 300)
endif()

# The inspect commands' inputs (IRIS text, POI lists, option checks, atomic outputs).
xd_add_test(inspect_inputs_test SOURCES inputs_test.cc LIBS xd_inspect_io LABELS "inspect;asan")
target_compile_definitions(inspect_inputs_test PRIVATE XD_INSPECT_INPUTS="${CMAKE_CURRENT_SOURCE_DIR}/inputs")
if(TARGET xdtool AND EXISTS ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp)
  add_test(NAME inspect_inputs_cli
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/inspect_inputs_cli_test.sh $<TARGET_FILE:xdtool>
                   ${PROJECT_SOURCE_DIR}/packs/drone/drone-bridge-s1.xdp ${CMAKE_CURRENT_SOURCE_DIR}/inputs)
  set_tests_properties(inspect_inputs_cli PROPERTIES LABELS "inspect;drone;tools" TIMEOUT 600)
endif()
