# Plain mesh geometry shared by the stages (Eigen only): mass properties of closed meshes.
asmplan_stage(geom)
