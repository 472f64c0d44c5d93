find_package(Threads REQUIRED)
add_library(asmplan_core geometry.h mesh.h mesh.cpp assembly.h assembly.cpp contact_set.h part_set.h plan.h error.h io.h
            files.h files.cpp format.h format.cpp json_read.h json_read.cpp assembly_io.h assembly_io.cpp
            contacts_io.h contacts_io.cpp plan_io.h plan_io.cpp mesh_store.h mesh_store.cpp progress.h progress.cpp
            pose.h pose.cpp plan_check.h plan_check.cpp)
target_link_libraries(asmplan_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
