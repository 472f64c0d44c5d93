# The contacts stage (paper, 4.3) on the geometry kernel of geom/.
asmplan_stage(contacts DEPS asmplan_geom)
