# ndbg/ is pure combinatorics and geometry of directions; only the plan executable links the geometry.
asmplan_stage(ndbg EXE_DEPS $<TARGET_NAME_IF_EXISTS:asmplan_contacts> $<TARGET_NAME_IF_EXISTS:asmplan_constraints>)
