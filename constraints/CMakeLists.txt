# Constraints (paper, 8): connectivity, fasteners, tool access with the tool library, user rules.
# Links FCL directly for the tool and fastener-path checks; hooks.h of ndbg/ is header-only.
find_package(fcl REQUIRED)
asmplan_stage(constraints DEPS fcl $<TARGET_NAME_IF_EXISTS:asmplan_geom> $<TARGET_NAME_IF_EXISTS:asmplan_ndbg>)

# The tool library is data (tool-library.json), embedded at build time so that the installed executables
# need no source tree: the JSON becomes a raw string literal in a generated header.
set(tool_library_json ${CMAKE_CURRENT_SOURCE_DIR}/tool-library.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${tool_library_json})
file(READ ${tool_library_json} ASMPLAN_TOOL_LIBRARY_JSON)
string(FIND "${ASMPLAN_TOOL_LIBRARY_JSON}" ")asmplantools" delimiter_at)
if(NOT delimiter_at EQUAL -1)
  message(FATAL_ERROR "tool-library.json must not contain the raw-string delimiter )asmplantools")
endif()
configure_file(tool_library_data.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/constraints/tool_library_data.h @ONLY)
target_include_directories(asmplan_constraints PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# GLPK for the stability LPs (constraints/stability.cpp, issue 14); Debian libglpk-dev has no CMake package.
find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
find_library(GLPK_LIBRARY glpk REQUIRED)
target_include_directories(asmplan_constraints PRIVATE ${GLPK_INCLUDE_DIR})
target_link_libraries(asmplan_constraints PUBLIC ${GLPK_LIBRARY})
