# Benchmark programs: built only on demand (bench/*-run scripts build the targets they need).
add_executable(asmplan-contacts-bench EXCLUDE_FROM_ALL contacts_bench.cpp)
target_link_libraries(asmplan-contacts-bench PRIVATE asmplan_contacts asmplan_geom)
# Independent collision replay of a plan (inward-offset sweeps, FCL collide); see replay_check.cpp.
find_package(fcl REQUIRED)
add_executable(asmplan-replay-check replay_check.cpp)   # built by default: the property test runs it
target_link_libraries(asmplan-replay-check PRIVATE asmplan_core fcl)
# Data preparation: BREP/IGES/STEP -> STEP assembly with one component per solid (tests/data/occt-*).
find_package(OpenCASCADE REQUIRED)
add_executable(asmplan-occ2step EXCLUDE_FROM_ALL occ2step.cpp)
target_include_directories(asmplan-occ2step SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
target_compile_options(asmplan-occ2step PRIVATE -Wno-deprecated-declarations)
target_link_libraries(asmplan-occ2step PRIVATE TKXDESTEP TKSTEP TKIGES TKXCAF TKLCAF TKCAF TKBRep TKTopAlgo TKShHealing TKernel TKMath TKG3d TKGeomBase TKXSBase)
# The reference of bench/import-run's STEP row: OpenCASCADE's own read + mesh of a STEP file, one thread.
add_executable(asmplan-occ-readmesh EXCLUDE_FROM_ALL occ_readmesh.cpp)
target_include_directories(asmplan-occ-readmesh SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
target_link_libraries(asmplan-occ-readmesh PRIVATE TKSTEP TKMesh TKBRep TKTopAlgo TKernel TKMath TKG3d TKGeomBase TKXSBase)
