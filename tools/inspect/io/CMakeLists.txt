# xd_inspect_io: the inspect commands' inputs and outputs without CGAL, CBC or Box2D: the IRIS
# files, the POI lists and option checks (inputs.h), the atomic output file (on the host writer). It builds in every
# configuration, the fuzz preset included (tests/fuzz: fuzz_iris, fuzz_inspect_inputs).
add_library(xd_inspect_io STATIC
  src/iris.cc
  src/inputs.cc)
xd_target_defaults(xd_inspect_io)
target_include_directories(xd_inspect_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(xd_inspect_io PUBLIC xd_planners xd_rtcore xd_host)
