# sim: host-side simulators and dataset generators (Box2D mazes, drones, CGAL geometry).
# May allocate; never linked into rtcore/ or planners/.
