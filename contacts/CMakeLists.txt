find_package(fcl REQUIRED)
asmplan_stage(contacts DEPS asmplan_geom fcl)
