find_package(fcl REQUIRED)
find_package(CGAL REQUIRED)
asmplan_stage(contacts DEPS fcl CGAL::CGAL)
