# The pipeline driver: library asmplan_pipeline (stage cache, metrics, report, run, batch) and the
# executable `asmplan` (asmplan.cc, deliberately not *_main.cpp so that it is not named asmplan-*).
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
asmplan_stage(pipeline DEPS asmplan_geom)
target_include_directories(asmplan_pipeline PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(asmplan_pipeline PUBLIC ${XXHASH_LIBRARY})

add_executable(asmplan asmplan.cc)
target_link_libraries(asmplan PRIVATE asmplan_pipeline asmplan_core CLI11::CLI11)
# No build dependency on the stage executables: the driver builds even while a stage does not, and says
# which executable is missing when it is run (`make build` builds them all).

# The DFA table (handling and insertion codes and times) is data, embedded like the tool library: the JSON
# becomes a raw string literal in a generated header (pipeline/dfa_table_data.h, kBuiltinDfaTable).
set(dfa_table_json ${CMAKE_CURRENT_SOURCE_DIR}/dfa-table.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${dfa_table_json})
file(READ ${dfa_table_json} ASMPLAN_DFA_TABLE_JSON)
string(FIND "${ASMPLAN_DFA_TABLE_JSON}" ")asmplandfa" dfa_delimiter_at)
if(NOT dfa_delimiter_at EQUAL -1)
  message(FATAL_ERROR "dfa-table.json must not contain the raw-string delimiter )asmplandfa")
endif()
configure_file(dfa_table_data.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/pipeline/dfa_table_data.h @ONLY)
target_include_directories(asmplan_pipeline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
