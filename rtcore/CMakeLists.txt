# rtcore: the no-heap real-time foundation. Freestanding-friendly: no exceptions, no RTTI,
# no allocation, Eigen only in no-malloc mode (xd/rtcore/eigen.h).
xd_add_library(xd_rtcore STATIC ALIAS rtcore
  src/status.cc
  src/check.cc
  src/arena.cc
  src/random.cc
  src/det_math.cc
  src/hash.cc
  src/blob.cc
  src/stage_profile.cc
  src/nn/quantization.cc
  src/nn/fully_connected.cc
  src/nn/fully_connected_avx2.cc
  src/nn/fully_connected_arm_dsp.cc
  src/nn/elementwise.cc
  src/nn/float_reference.cc
  src/nn/float_gemv_avx2.cc)
xd_realtime_target(xd_rtcore)
target_include_directories(xd_rtcore PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Eigen is used inside .cc files only; it is not part of the public interface.
target_include_directories(xd_rtcore SYSTEM PRIVATE ${EIGEN3_INCLUDE_DIR})
target_link_libraries(xd_rtcore PRIVATE m)
if(XD_ENABLE_SIMD AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_definitions(xd_rtcore PRIVATE XD_HAVE_AVX2_PATH=1)
endif()
set_target_properties(xd_rtcore PROPERTIES POSITION_INDEPENDENT_CODE ON)

install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
