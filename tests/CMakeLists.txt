# A fuzz build (preset "fuzz", clang) builds only the libFuzzer targets.
if(XD_BUILD_FUZZERS)
  add_subdirectory(fuzz)
  return()
endif()

find_package(GTest 1.12 CONFIG REQUIRED)
include(GoogleTest)

# The heap counter (xd_alloc_counter, top-level CMakeLists) is linked into every test binary.
add_library(xd_test_support INTERFACE)
target_link_libraries(xd_test_support INTERFACE xd_alloc_counter)

# xd_add_test(name SOURCES ... LIBS ... LABELS ...): one GoogleTest binary, its tests
# discovered by CTest. Label "asan": the binary also runs in the ASan/UBSan pass of
# tools/run_tests.sh, which builds only the target xd_asan_tests and runs every binary listed
# in <build>/asan_tests.txt.
function(xd_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  xd_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} xd_test_support GTest::gtest_main)
  # Only the first label reaches the discovered tests (gtest_discover_tests flattens the list),
  # so the sanitizer pass does not select by label: it runs the binaries in asan_tests.txt.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
  if("asan" IN_LIST ARG_LABELS)
    set_property(GLOBAL APPEND PROPERTY XD_ASAN_TESTS ${name})
  endif()
endfunction()

xd_add_test(rtcore_test
  SOURCES rtcore/arena_test.cc rtcore/containers_test.cc rtcore/clock_budget_test.cc
          rtcore/random_hash_test.cc rtcore/blob_test.cc rtcore/nn_kernels_test.cc
  LIBS xd_rtcore LABELS "rtcore;asan")

xd_add_test(rtcore_no_heap_test SOURCES rtcore/no_heap_test.cc LIBS xd_rtcore LABELS "rtcore;noheap;asan")

xd_add_test(rtcore_eigen_trap_test SOURCES rtcore/eigen_no_malloc_test.cc LIBS xd_rtcore LABELS "rtcore;noheap;asan")
target_include_directories(rtcore_eigen_trap_test SYSTEM PRIVATE ${EIGEN3_INCLUDE_DIR})

# The installed package works for a firmware project: install to a temporary prefix, then
# configure and build a consumer that calls find_package(xdiffuser).
add_test(NAME install_find_package
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install_consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_check
    -DGENERATOR=${CMAKE_GENERATOR}
    "-DCONSUMER_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
    "-DCONSUMER_LINK_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/check_install.cmake)
set_tests_properties(install_find_package PROPERTIES LABELS "package" TIMEOUT 300)

# planners/ tests build in every configuration (the plan-call tests need the torch-free pack
# writer, tools/learn, so they come with XD_BUILD_HOST); the host layers' tests need XD_BUILD_HOST.
set(xd_test_dirs planners)
if(XD_BUILD_HOST)
  list(APPEND xd_test_dirs host sim hal learn tools inspect targets)
endif()
foreach(dir ${xd_test_dirs})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The sanitizer pass's binaries: the real-time core, the whole plan call on synthetic and
# shipped packs (planner, sampler, int8 networks), the vehicle link and the daemon.
get_property(xd_asan_tests GLOBAL PROPERTY XD_ASAN_TESTS)
add_custom_target(xd_asan_tests DEPENDS ${xd_asan_tests})
set(xd_asan_files "")
foreach(t ${xd_asan_tests})
  string(APPEND xd_asan_files "$<TARGET_FILE:${t}>\n")
endforeach()
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/asan_tests.txt CONTENT "${xd_asan_files}")
