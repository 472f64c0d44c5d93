# Constraints (paper, 8): connectivity, fasteners, tool access with the tool library (tools/), user rules.
# Links FCL directly for the tool and fastener-path checks; hooks.h of ndbg/ is header-only.
find_package(fcl REQUIRED)
asmplan_stage(constraints DEPS fcl asmplan_geom asmplan_tools $<TARGET_NAME_IF_EXISTS:asmplan_ndbg>)

# GLPK for the stability LPs (constraints/stability_lp.cpp, issue 14); Debian libglpk-dev has no CMake package.
find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
find_library(GLPK_LIBRARY glpk REQUIRED)
target_include_directories(asmplan_constraints PRIVATE ${GLPK_INCLUDE_DIR})
target_link_libraries(asmplan_constraints PUBLIC ${GLPK_LIBRARY})
