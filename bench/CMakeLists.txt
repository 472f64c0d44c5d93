# Benchmark programs: built only on demand (bench/*-run scripts build the targets they need).
add_executable(asmplan-contacts-bench EXCLUDE_FROM_ALL contacts_bench.cpp)
target_link_libraries(asmplan-contacts-bench PRIVATE asmplan_contacts)
