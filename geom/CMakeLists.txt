# The geometry kernel (paper, 3 and 4.3): triangle geometry, box trees, exact sweeps, containment, cavities,
# hulls, FCL models, mass properties (mesh_props). The one home of the FCL and CGAL queries; the stages link it.
find_package(fcl REQUIRED)
find_package(CGAL REQUIRED)
asmplan_stage(geom DEPS fcl CGAL::CGAL)
