# Benchmark programs: built only on demand (bench/*-run scripts build the targets they need).
add_executable(asmplan-contacts-bench EXCLUDE_FROM_ALL contacts_bench.cpp)
target_link_libraries(asmplan-contacts-bench PRIVATE asmplan_contacts)
# Independent collision replay of a plan (inward-offset sweeps, FCL collide); see replay_check.cpp.
find_package(fcl REQUIRED)
add_executable(asmplan-replay-check EXCLUDE_FROM_ALL replay_check.cpp)
target_link_libraries(asmplan-replay-check PRIVATE asmplan_core fcl)
