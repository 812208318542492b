# targets/linux: the onboard planner daemon and the vehicle-simulator node.
#
#   xd_daemon_core       DaemonCore: mission logic, safety, planning, tracking (no I/O, no heap
#                        after configure; built with the real-time flags), InlinePlanWorker;
#                        FleetCore (--vehicles N: joint plans for a fleet), InlineFleetWorker;
#                        DroneCore (--mission FILE: a drone flies an inspection mission), InlineDroneWorker
#   xd_plan_thread       ThreadPlanWorker / ThreadFleetWorker: xdiffuserd's planner thread (host flags)
#   xd_vehicle_sim_core  VehicleSimCore: the Box2D maze point behind a CAN transport (host);
#                        CarSimCore: a car in a maze (sim::CarWorld) behind one (host);
#                        DroneSimCore: the 3-D drone (sim::DroneVehicle) behind one (host)
#   xdiffuserd           the daemon on SocketCAN          (docs/daemon.md)
#   xd_vehicle_sim       the vehicle simulator on SocketCAN

add_library(xd_daemon_core STATIC vehicle_session.cc daemon_core.cc core_output.cc mission_rules.cc plan_worker.cc
  fleet_core.cc fleet_worker.cc
  drone_core.cc drone_worker.cc)
xd_realtime_target(xd_daemon_core)
target_include_directories(xd_daemon_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(xd_daemon_core PUBLIC xd_vehicle_link xd_planners xd_rtcore)

add_library(xd_vehicle_sim_core STATIC vehicle_sim_core.cc car_sim_core.cc)
xd_target_defaults(xd_vehicle_sim_core)
target_include_directories(xd_vehicle_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(xd_vehicle_sim_core PUBLIC xd_vehicle_link xd_can_protocol xd_sim xd_car_sim)

add_library(xd_drone_sim_core STATIC drone_sim_core.cc mavlink_drone_sim_core.cc)
xd_target_defaults(xd_drone_sim_core)
target_include_directories(xd_drone_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(xd_drone_sim_core PUBLIC xd_can_protocol xd_mavlink xd_drone_sim)

find_package(Threads REQUIRED)
add_library(xd_plan_thread STATIC plan_thread.cc)
xd_target_defaults(xd_plan_thread)
target_link_libraries(xd_plan_thread PUBLIC xd_daemon_core Threads::Threads)

add_executable(xdiffuserd xdiffuserd_main.cc xdiffuserd_run.cc xdiffuserd_fleet.cc xdiffuserd_drone.cc
  drone_link_backend.cc mavlink_key.cc cli.cc)
xd_target_defaults(xdiffuserd)
target_link_libraries(xdiffuserd PRIVATE xd_plan_thread xd_hal xd_host_cli)

add_executable(xd_vehicle_sim vehicle_sim_main.cc vehicle_sim_mavlink.cc drone_sim_run.cc mavlink_key.cc cli.cc)
xd_target_defaults(xd_vehicle_sim)
target_link_libraries(xd_vehicle_sim PRIVATE xd_vehicle_sim_core xd_drone_sim_core xd_hal xd_host_cli)

install(TARGETS xdiffuserd xd_vehicle_sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
