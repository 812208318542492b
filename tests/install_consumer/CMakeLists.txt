# A stand-in for a firmware project that uses an installed xdiffuser.
cmake_minimum_required(VERSION 3.25)
project(xd_consumer LANGUAGES CXX)
find_package(xdiffuser 0.1 REQUIRED)
add_executable(consumer main.cc)
target_compile_options(consumer PRIVATE -fno-exceptions -fno-rtti)
target_link_libraries(consumer PRIVATE xd::rtcore)
