# planners: graph search, waypoints, the guided compositional sampler and the XDiffuser facade.
# Same rules as rtcore (xd_realtime_target). Sources arrive with the planner work (issue 5).
