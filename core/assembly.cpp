// Queries on the assembly model (see assembly.h).
#include "core/assembly.h"

namespace asmplan {

Aabb Assembly::box() const {
  Aabb b;
  for (const auto& p : parts) b.extend(p.box);
  return b;
}

int Assembly::find(const std::string& n) const {
  for (const auto& p : parts)
    if (p.name == n) return p.id;
  return -1;
}

}  // namespace asmplan
