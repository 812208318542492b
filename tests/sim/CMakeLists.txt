# sim: maze geometry, Box2D dynamics, tasks, dataset generators, file formats, pictures.
xd_add_test(sim_maze_test
  SOURCES maze_layout_test.cc maze_world_test.cc tasks_oracle_test.cc maze_vehicle_test.cc
  LIBS xd_sim LABELS "sim;asan")

xd_add_test(sim_dataset_test
  SOURCES dataset_gen_test.cc
  LIBS xd_sim LABELS sim)

xd_add_test(sim_io_test
  SOURCES dataset_io_test.cc npz_test.cc problems_json_test.cc svg_plot_test.cc
  LIBS xd_sim LABELS sim)
# The npz tests deflate archives themselves, as np.savez_compressed does.
find_package(ZLIB REQUIRED)
target_link_libraries(sim_io_test PRIVATE ZLIB::ZLIB)

# The drone inspection world: bridge, libccd collisions, dynamics, data, pictures.
xd_add_test(sim_drone_test
  SOURCES drone_world_test.cc drone_vehicle_test.cc
  LIBS xd_drone_sim LABELS "sim;drone")

# The car world: kinematics, limits, contacts, determinism; the expert and the car tracker
# closed loop on it.
xd_add_test(sim_car_test
  SOURCES car_world_test.cc car_tracker_test.cc car_data_test.cc
  LIBS xd_car_sim LABELS "sim;car")

# A user's map (docs/maps.md): image decoders, map_server YAML, MovingAI, box merging, the
# shipped test maze in tests/maps. libpng writes the PNG inputs of the decoder tests.
find_package(PNG 1.6 REQUIRED)
xd_add_test(sim_map_test
  SOURCES occupancy_map_test.cc
  LIBS xd_sim xd_map PNG::PNG LABELS "sim;asan")
target_compile_definitions(sim_map_test PRIVATE XD_TEST_MAP_DIR="${PROJECT_SOURCE_DIR}/tests/maps")
