# ndbg/ is pure combinatorics and geometry of directions; only the plan executable links the geometry.
asmplan_stage(ndbg EXE_DEPS $<TARGET_NAME_IF_EXISTS:asmplan_geom> $<TARGET_NAME_IF_EXISTS:asmplan_motion> $<TARGET_NAME_IF_EXISTS:asmplan_constraints>)
# The twist linear programs (ndbg/twist.cpp, issue 12) use GLPK (Debian libglpk-dev).
find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
find_library(GLPK_LIBRARY glpk REQUIRED)
target_include_directories(asmplan_ndbg PRIVATE ${GLPK_INCLUDE_DIR})
target_link_libraries(asmplan_ndbg PUBLIC ${GLPK_LIBRARY})
