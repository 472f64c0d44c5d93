# The pipeline driver: library asmplan_pipeline (stage cache, metrics, report, run, batch, and the plan
# stage: plan_stage.cpp wires the NDBG planner to the contacts and constraints geometry), the executable
# asmplan-plan (plan_main.cpp) and the executable `asmplan` (asmplan.cc, deliberately not *_main.cpp so
# that it is not named asmplan-*).
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
asmplan_stage(pipeline DEPS $<TARGET_NAME_IF_EXISTS:asmplan_ndbg> $<TARGET_NAME_IF_EXISTS:asmplan_geom> $<TARGET_NAME_IF_EXISTS:asmplan_motion> $<TARGET_NAME_IF_EXISTS:asmplan_contacts>
              $<TARGET_NAME_IF_EXISTS:asmplan_constraints>)
target_include_directories(asmplan_pipeline PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(asmplan_pipeline PUBLIC ${XXHASH_LIBRARY})

add_executable(asmplan asmplan.cc)
target_link_libraries(asmplan PRIVATE asmplan_pipeline asmplan_core CLI11::CLI11)
# No build dependency on the stage executables (only on the libraries asmplan_pipeline links): the driver
# builds even while a stage's executable does not, and says which executable is missing when it is run
# (`make build` builds them all).

# The DFA table (handling and insertion codes and times) is data, embedded like the tool library: the JSON
# becomes a raw string literal in a generated header (pipeline/dfa_table_data.h, kBuiltinDfaTable).
asmplan_embed_json(asmplan_pipeline dfa-table.json dfa_table_data.h.in)
