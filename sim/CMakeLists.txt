# sim: host-side simulators and dataset generators (Box2D mazes, the drone world); CGAL lives in tools/inspect.
# May allocate; never linked into rtcore/ or planners/.
#
# xd_sim_io (file formats: own dataset format, .npz/.npy via libzip, the JSON problem file via
# nlohmann-json) needs no Box2D, so it also builds in the fuzz configuration (XD_BUILD_HOST=OFF)
# for its fuzzers.
# xd_sim (maze layouts, Box2D world, tasks, oracle, generators, SVG) is host-only.
# .npz archives, stored and deflated (np.savez_compressed). Through pkg-config: Debian 12's
# libzip CMake config names /usr/bin/zipcmp (package zipcmp) and fails without it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip>=1.6)
find_package(nlohmann_json 3.10 CONFIG REQUIRED) # the JSON problem and plot files

xd_add_library(xd_sim_io STATIC ALIAS sim_io
  src/io/json.cc
  src/io/problems_json.cc
  src/io/npy.cc
  src/io/zip.cc
  src/io/dataset_io.cc)
xd_target_defaults(xd_sim_io)
target_include_directories(xd_sim_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(xd_sim_io PUBLIC xd_rtcore PRIVATE xd_host PkgConfig::LIBZIP nlohmann_json::nlohmann_json)

# xd_map: a user's occupancy-grid map (ROS map_server YAML + PGM/PNG, MovingAI .map) and its
# walls as merged boxes (WallMap). No Box2D, so its readers are fuzzed in the fuzz configuration
# too (libyaml and libpng are linked there as they are, not instrumented).
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1>=0.2)
find_package(PNG 1.6 REQUIRED)
xd_add_library(xd_map STATIC ALIAS map
  src/wall_map.cc
  src/map/occupancy_map.cc
  src/map/map_image.cc
  src/map/ros_map.cc
  src/map/movingai_map.cc
  src/map/map_file.cc)
xd_target_defaults(xd_map)
target_include_directories(xd_map PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(xd_map PUBLIC xd_rtcore PRIVATE xd_host PkgConfig::YAML PNG::PNG)

if(XD_BUILD_HOST)
  find_package(box2d 2.4 REQUIRED)
  xd_add_library(xd_sim STATIC ALIAS sim
    src/maze_layout.cc
    src/maze_world.cc
    src/maze_vehicle.cc
    src/tasks.cc
    src/oracle.cc
    src/dataset_gen.cc
    src/svg_plot.cc)
  xd_target_defaults(xd_sim)
  target_link_libraries(xd_sim PUBLIC xd_sim_io xd_map xd_rtcore xd_vehicle_link box2d::box2d)

  # The car world: kinematic bicycles in the mazes (Box2D), their footprint checks, the
  # map-aware Reeds-Shepp expert (OMPL, host only) and the car datasets.
  # Only libompl itself: the shared library names its own Boost dependencies, and Debian 12's
  # omplConfig also lists libboost_filesystem.so, which only libboost-filesystem-dev provides.
  find_package(ompl REQUIRED)
  find_library(XD_OMPL_LIBRARY NAMES ompl PATHS ${OMPL_LIBRARY_DIRS} REQUIRED)
  xd_add_library(xd_car_sim STATIC ALIAS car_sim
    src/car/car_footprint.cc
    src/car/car_world.cc
    src/car/car_expert.cc
    src/car/car_data.cc
    src/car/car_reference.cc
    src/car/car_rs_join.cc)
  xd_target_defaults(xd_car_sim)
  target_include_directories(xd_car_sim SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(xd_car_sim PUBLIC xd_sim xd_planners xd_rtcore box2d::box2d PRIVATE ${XD_OMPL_LIBRARY})

  # The drone inspection world: bridge mesh, point-mass drones, libccd collisions,
  # drone datasets and pictures. Its own target so that the maze build does not change.
  find_package(ccd 2.0 REQUIRED)
  xd_add_library(xd_drone_sim STATIC ALIAS drone_sim
    src/drone/bridge.cc
    src/drone/drone_world.cc
    src/drone/drone_data.cc
    src/drone/drone_svg.cc
    src/drone/drone_vehicle.cc)
  xd_target_defaults(xd_drone_sim)
  target_link_libraries(xd_drone_sim PUBLIC xd_sim xd_sim_io xd_rtcore PRIVATE ccd xd_host)
endif()

install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
