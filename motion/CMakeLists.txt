# Rigid motions beyond one translation (issue 12; paper, 5 and 6): path collisions and the SE(3) path search
# with OMPL, linked by what needs it (the plan executable, its tests).
find_package(ompl REQUIRED CONFIG PATHS /usr/share/ompl/cmake)
asmplan_stage(motion DEPS asmplan_geom)
# omplConfig.cmake lists Boost's development symlinks (libboost_filesystem.so, ...), which Debian's
# libompl-dev does not pull in; libompl.so carries its own dependencies, so link it alone.
list(GET OMPL_LIBRARIES 0 ASMPLAN_OMPL_LIBRARY)
target_include_directories(asmplan_motion SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(asmplan_motion PRIVATE ${ASMPLAN_OMPL_LIBRARY})
