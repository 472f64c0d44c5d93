# ndbg/ is pure combinatorics and geometry of directions; only the plan executable links the geometry.
asmplan_stage(ndbg EXE_DEPS asmplan_contacts asmplan_constraints)
