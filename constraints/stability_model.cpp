// The stability model (paper, 8.3): mass properties, the contact points per part thinned, floors, units
// and fastener joints, derived once per product; the base of a subassembly; the plan's annotation.
#include "constraints/stability.h"

#include "geom/mesh_props.h"
#include "ndbg/hooks.h"   // FastenerSpec

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace asmplan::constraints {

MassProperties mass_properties(const Mesh& m) {
  MassProperties mp;
  VolumeIntegrals vi = volume_integrals(m);
  if (std::fabs(vi.volume) > 1e-12) {
    mp.volume = std::fabs(vi.volume);
    mp.com = vi.first / vi.volume;
    return mp;
  }
  mp.com = vertex_mean(m);
  return mp;
}

namespace {

// Sorts one part's contact points by the other part and thins them: per (other part, normal rounded to
// 0.1 per component) only the extreme points along 8 directions of the plane across the normal, at least
// h apart. Tessellated fits give thousands of nearly coincident points with nearly equal
// normals; every kept point is a real contact point, so the support polygon only shrinks (to the octagon
// of its extreme points), which keeps a "stable" answer sound.
void thin_contacts(std::vector<ContactPoint>& cs, double h) {
  using Key = std::array<long long, 4>;
  auto key = [](const ContactPoint& c) {
    return Key{c.other, std::llround(c.n.x() * 10), std::llround(c.n.y() * 10), std::llround(c.n.z() * 10)};
  };
  std::vector<std::pair<Key, std::size_t>> keys;
  for (std::size_t i = 0; i < cs.size(); ++i) keys.push_back({key(cs[i]), i});
  std::sort(keys.begin(), keys.end());
  std::vector<ContactPoint> out;
  for (std::size_t i = 0, j; i < keys.size(); i = j) {
    for (j = i; j < keys.size() && keys[j].first == keys[i].first; ++j) {}
    Vec3 n = cs[keys[i].second].n, u = n.unitOrthogonal(), v = n.cross(u);
    std::vector<std::size_t> keep;
    for (int d = 0; d < 8; ++d) {
      Vec3 e = std::cos(M_PI * d / 4) * u + std::sin(M_PI * d / 4) * v;
      std::size_t best = keys[i].second;
      for (std::size_t q = i; q < j; ++q)
        if (cs[keys[q].second].at.dot(e) > cs[best].at.dot(e) + 1e-12) best = keys[q].second;
      keep.push_back(best);
    }
    std::sort(keep.begin(), keep.end());
    keep.erase(std::unique(keep.begin(), keep.end()), keep.end());
    std::size_t group = out.size();
    for (std::size_t q : keep) {
      bool near = false;   // one point per cell of side h
      for (std::size_t o = group; o < out.size(); ++o)
        if ((out[o].at - cs[q].at).cwiseAbs().maxCoeff() < h) near = true;
      if (!near) out.push_back(cs[q]);
    }
  }
  cs = std::move(out);
}

}  // namespace

StabilityModel make_stability_model(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& c,
                                    const std::vector<ndbg::FastenerSpec>& fasteners, const std::vector<int>& unit,
                                    const StabilitySettings& s) {
  StabilityModel m;
  int n = static_cast<int>(a.parts.size());
  m.up = a.up.normalized();
  m.settings = s;
  m.contacts.assign(n, {});
  m.is_fastener.assign(n, 0);
  m.unit = unit.size() == static_cast<std::size_t>(n) ? unit : std::vector<int>(n);
  if (unit.size() != static_cast<std::size_t>(n)) std::iota(m.unit.begin(), m.unit.end(), 0);
  for (int k = 0; k < n; ++k) {
    MassProperties mp = k < static_cast<int>(meshes.size()) ? constraints::mass_properties(meshes[k]) : MassProperties{};
    double vol = mp.volume > 0 ? mp.volume : std::max(a.parts[k].volume, 1e-9);
    // The base choice compares assembly.json's volumes, as the planner does (ndbg::Problem::volume): the
    // mesh's own sum may differ in the last bits and pick another of equal parts.
    m.volume.push_back(a.parts[k].volume > 0 ? a.parts[k].volume : vol);
    m.mass.push_back(vol * a.parts[k].density);
    m.com.push_back(mp.com);
    double low = std::numeric_limits<double>::infinity();
    if (k < static_cast<int>(meshes.size()))
      for (const auto& v : meshes[k].vertices) low = std::min(low, v.dot(m.up));
    m.low.push_back(low);
  }
  m.table_tol = std::max(a.tolerance, 1e-4 * a.box().size().norm());
  for (const auto& pr : c.pairs)
    for (const auto& p : pr.patches)
      for (const auto& q : p.points) {
        m.contacts[pr.a].push_back({pr.b, q, p.normal.normalized()});
        m.contacts[pr.b].push_back({pr.a, q, -p.normal.normalized()});
      }
  m.length = std::max(1e-6, a.box().size().norm());
  m.total_mass = 0;
  for (double x : m.mass) m.total_mass += x;
  if (!(m.total_mass > 0)) m.total_mass = 1;
  for (auto& cs : m.contacts) thin_contacts(cs, m.length / 500);
  // A floor: normal within 60 degrees of up (where friction grips, kGripCos) or within the friction cone
  // of a tilted gravity, whichever is wider.
  double cone = std::atan(s.friction * std::cos(M_PI / s.pyramid_facets)) + s.tilt_deg * M_PI / 180;
  double floor_cos = m.floor_cos = std::min(0.5, std::cos(std::min(cone, M_PI / 2)));
  m.floors.assign(n, {});
  for (int k = 0; k < n; ++k)
    for (std::size_t i = 0; i < m.contacts[k].size(); ++i)
      if (m.contacts[k][i].n.dot(m.up) >= floor_cos - 1e-12) m.floors[k].push_back(static_cast<int>(i));
  for (const auto& f : fasteners) {
    if (f.part < 0 || f.part >= n) continue;
    m.is_fastener[f.part] = 1;
    m.fasteners.push_back({f.part, f.fastens, f.after});
  }
  for (auto& f : m.fasteners)   // partners both ways: a nut goes in after its bolt, the bolt needs the nut
    for (const auto& g : m.fasteners)
      if (std::find(g.partners.begin(), g.partners.end(), f.part) != g.partners.end() &&
          std::find(f.partners.begin(), f.partners.end(), g.part) == f.partners.end())
        f.partners.push_back(g.part);
  m.base_part = a.find(a.rules.base_part);
  return m;
}

int stability_base(const StabilityModel& m, const PartSet& S) {
  if (m.base_part >= 0 && std::binary_search(S.begin(), S.end(), m.base_part)) return m.base_part;
  int best = -1;
  for (int pass = 0; pass < 2 && best < 0; ++pass)   // fasteners only when S holds nothing else
    for (int k : S)
      if ((pass == 1 || !m.is_fastener[k]) && (best < 0 || m.volume[k] > m.volume[best])) best = k;
  return best;
}

void annotate_stability(Plan& plan, const std::vector<std::string>& names, const StabilityModel& m,
                        const std::function<std::vector<int>(const PartSet&, int)>& hold) {
  std::unordered_map<std::string, int> id;
  for (std::size_t k = 0; k < names.size(); ++k) id.emplace(names[k], static_cast<int>(k));
  auto ids = [&](std::initializer_list<const std::vector<std::string>*> sides) {
    PartSet S;
    for (const auto* side : sides)
      for (const auto& nm : *side) {
        auto it = id.find(nm);
        if (it != id.end()) S.push_back(it->second);
      }
    std::sort(S.begin(), S.end());
    S.erase(std::unique(S.begin(), S.end()), S.end());
    return S;
  };
  for (auto& st : plan.steps) {
    PartSet base = ids({&st.base}), moving = ids({&st.moving}), S;
    std::set_union(base.begin(), base.end(), moving.begin(), moving.end(), std::back_inserter(S));
    // S rests on its base side's base part, as the AND/OR search asks (ndbg/andor.cpp hold_base): the same
    // (S, base) pairs, so the post-pass finds the search's answers in the check's memo.
    std::vector<int> h = hold(S, stability_base(m, base.empty() ? S : base));
    st.hold.clear();
    for (int k : h) st.hold.push_back(names[k]);
    st.stable = st.hold.empty();
  }
}

}  // namespace asmplan::constraints
