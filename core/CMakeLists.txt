find_package(Threads REQUIRED)
add_library(asmplan_core geometry.h mesh.h mesh.cpp assembly.h assembly.cpp contact_set.h part_set.h plan.h error.h io.h io.cpp
            progress.h progress.cpp pose.h pose.cpp plan_check.h plan_check.cpp)
target_link_libraries(asmplan_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
