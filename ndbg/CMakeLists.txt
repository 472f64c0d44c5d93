# ndbg/ is pure combinatorics and geometry of directions, without a geometry library; the plan stage
# (pipeline/plan_stage.cpp, executable asmplan-plan) wires the contacts and constraints geometry into it.
asmplan_stage(ndbg)
# The twist linear programs (ndbg/twist.cpp, issue 12) use GLPK (Debian libglpk-dev).
find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
find_library(GLPK_LIBRARY glpk REQUIRED)
target_include_directories(asmplan_ndbg PRIVATE ${GLPK_INCLUDE_DIR})
target_link_libraries(asmplan_ndbg PUBLIC ${GLPK_LIBRARY})
