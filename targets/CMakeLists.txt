# targets: executables per platform (Linux onboard daemon, vehicle simulator node,
# a freestanding Cortex-M build).
