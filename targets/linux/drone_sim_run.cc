#include "drone_sim_run.h"

namespace xd::targets {

int make_drone_world(uint64_t bridge_seed, sim::Vec3 start, sim::Bridge* bridge,
                     std::unique_ptr<sim::DroneWorld>* world) {
  sim::BridgeParams params;
  params.seed = bridge_seed;
  if (sim::generate_bridge(params, bridge) != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: cannot generate the bridge of seed %llu\n",
            static_cast<unsigned long long>(bridge_seed));
    return 2;
  }
  *world = std::make_unique<sim::DroneWorld>(*bridge, sim::DroneParams(), 1);
  const sim::Vec3 p = start;
  const float size = (*world)->world_size_m();
  if (p.x < 0 || p.y < 0 || p.z < 0 || p.x > size || p.y > size || p.z > size ||
      (*world)->collider().sphere_collides(p, (*world)->params().radius_m)) {
    fprintf(stderr, "xd_vehicle_sim: start %.3f,%.3f,%.3f is not free space in the [0, %g]^3 bridge world\n",
            static_cast<double>(p.x), static_cast<double>(p.y), static_cast<double>(p.z),
            static_cast<double>(size));
    return 2;
  }
  (*world)->set_state(0, sim::DroneState{p, sim::Vec3{}});
  return 0;
}

}  // namespace xd::targets
