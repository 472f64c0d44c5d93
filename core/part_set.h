// A set of parts (paper, 3 and 8): the sorted ids of the parts of a subassembly S, as the planner, the
// constraints and the stability test exchange them.
#pragma once
#include <vector>

namespace asmplan {

using PartSet = std::vector<int>;   // sorted part ids

}  // namespace asmplan
