cmake_minimum_required(VERSION 3.25)
project(xdiffuser VERSION 0.1.0 LANGUAGES C CXX)

# Layers, bottom up. The arrows point down only:
#   tools/ targets/ -> sim/ hal/ -> host/ planners/ -> rtcore/
# rtcore/ and planners/ are the no-heap real-time core: no exceptions, no RTTI,
# nothing allocated after configure. They never link sim/, hal/ or tools/.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(XD_BUILD_HOST "Build the host side: sim/, hal/, tools/, targets/linux" ON)
option(XD_BUILD_TESTS "Build the tests" ON)
option(XD_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(XD_ENABLE_SIMD "Compile the AVX2 kernel paths on x86-64 (picked at run time)" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(XdTargets)
include(GNUInstallDirs)

# Eigen (header-only) is used privately by rtcore/planners (no-malloc mode) and by host code.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(rtcore)
add_subdirectory(planners)

# The heap-call counter (interposes malloc/new in the binary that links it): the tests' proof
# of zero allocations, and `xdtool eval`'s count inside every plan() call.
if(NOT XD_BUILD_FUZZERS)
  add_library(xd_alloc_counter STATIC tests/support/alloc_counter.cc)
  target_include_directories(xd_alloc_counter PUBLIC tests/support)
  xd_target_defaults(xd_alloc_counter)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC sees the malloc/free forwarding and would warn about mismatched pairs.
    target_compile_options(xd_alloc_counter PRIVATE -Wno-mismatched-new-delete)
  endif()
endif()
# host/ (file reader and writer, integer options) always builds: sim/'s file parsers use it.
add_subdirectory(host)
# hal/ always builds: its protocol codec is portable (and fuzzed in the fuzz preset);
# its Linux backends are switched on by XD_BUILD_HOST inside hal/CMakeLists.txt.
add_subdirectory(hal)
# sim/ always builds its file parsers (xd_sim_io, fuzzed); Box2D parts need XD_BUILD_HOST.
add_subdirectory(sim)
# The inspect tools' readers (IRIS files, POI lists) build everywhere too: they are fuzzed.
add_subdirectory(tools/inspect/io)

if(XD_BUILD_HOST)
  add_subdirectory(tools)
  add_subdirectory(targets)
endif()

if(XD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# ---- installable CMake package: find_package(xdiffuser) -> xd::rtcore, xd::planners, ...
include(CMakePackageConfigHelpers)
install(EXPORT xdiffuserTargets NAMESPACE xd:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/xdiffuser)
configure_package_config_file(cmake/xdiffuserConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/xdiffuserConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/xdiffuser)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/xdiffuserConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/xdiffuserConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/xdiffuserConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/xdiffuser)
