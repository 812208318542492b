# host: the host programs' small utilities, below sim/, hal/'s Linux backends, tools/ and targets/.
# Never linked into rtcore/ or planners/ (heap, exceptions in cli.h).
#
#   xd_host     (xd::host)      the bounded file reader, the atomic file writer, the decimal
#                               integer reader, the arena grower (arena_sizing.h). POSIX, no
#                               third-party library: builds in every configuration (sim_io's
#                               fuzzers use the reader).
#   xd_host_cli (xd::host_cli)  the one command-line style over CLI11 (cli.h); host builds only.

xd_add_library(xd_host STATIC ALIAS host
  src/file_reader.cc
  src/atomic_file.cc
  src/decimal.cc)
xd_target_defaults(xd_host)
target_include_directories(xd_host PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(xd_host PUBLIC xd_rtcore)

if(XD_BUILD_HOST)
  find_package(CLI11 2.1 CONFIG REQUIRED)
  add_library(xd_host_cli INTERFACE)
  target_link_libraries(xd_host_cli INTERFACE xd_host CLI11::CLI11)
endif()

install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
