// The contacts stage on a work directory (paper, 4.3): reads assembly.json and meshes.bin, finds the
// contact patches and interferences, applies the interference policy, writes contacts.json atomically.
#include "contacts/contacts.h"
#include "geom/overlap.h"
#include "core/error.h"
#include "core/io.h"
#include "core/progress.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace asmplan {

namespace {
std::string num(double x) {
  std::ostringstream os;
  os.imbue(std::locale::classic());
  os.precision(6);
  os << x;
  return os.str();
}
}  // namespace

ContactStageResult run_contacts_stage(const ContactStageOptions& o) {
  namespace fs = std::filesystem;
  auto t0 = std::chrono::steady_clock::now();
  const std::string dir = o.work_dir.empty() ? std::string(".") : o.work_dir;
  const std::string assembly_path = (fs::path(dir) / kAssemblyFile).string();
  const std::string mesh_path = (fs::path(dir) / kMeshStoreFile).string();
  const std::string out_path = (fs::path(dir) / kContactsFile).string();
  // Progress at least every 2 s (the ticker repeats the state while find_contacts builds its trees);
  // lines go above the bar.
  Progress progress("contacts", o.verbosity >= 1);
  progress.set("reading " + assembly_path);
  auto say = [&](int level, const std::string& line) {
    if (o.verbosity >= level) progress.line(line);
  };

  Assembly a = assembly_from_json(read_json_file(assembly_path), assembly_path);
  ContactSettings s;
  if (o.tolerance) {
    if (!(*o.tolerance > 0) || !std::isfinite(*o.tolerance))
      throw InputError("--tolerance: must be a positive number of millimetres, got " + num(*o.tolerance));
    s.tolerance = *o.tolerance;
  } else {
    s.tolerance = a.tolerance;
    if (!(s.tolerance > 0) || !std::isfinite(s.tolerance))
      throw InputError(assembly_path + ": $.tolerance: must be a positive number, got " + num(s.tolerance));
  }
  s.angle_tolerance_deg = a.settings.angle_tolerance_deg;
  if (!(s.angle_tolerance_deg > 0 && s.angle_tolerance_deg < 90))
    throw InputError(assembly_path + ": $.settings.angle_tolerance_deg: must be in (0, 90), got " +
                     num(s.angle_tolerance_deg));
  s.interference = o.interference.empty() ? a.settings.interference : o.interference;
  if (s.interference != "join" && s.interference != "warn" && s.interference != "error")
    throw InputError((o.interference.empty() ? assembly_path + ": $.settings.interference" : std::string("--interference")) +
                     ": expected join, warn or error, got \"" + s.interference + "\"");
  s.threads = std::max(1, o.threads);

  progress.set("reading " + mesh_path);
  std::vector<Mesh> meshes = read_mesh_store(mesh_path, a);
  std::size_t tris = 0;
  for (const auto& m : meshes) tris += m.triangles.size();
  say(2, "read " + std::to_string(a.parts.size()) + " parts, " + std::to_string(tris) + " triangles; tolerance " +
             num(s.tolerance) + " mm");
  // find_contacts reports "pairs n/N" about once a second once its trees are built.
  if (o.verbosity >= 1) s.progress = [&](const std::string& line) { progress.set("finding contacts: " + line); };

  ContactStageResult r;
  progress.set("finding contacts: broadphase and triangle trees of " + std::to_string(a.parts.size()) + " parts, " +
               std::to_string(tris) + " triangles");
  r.contacts = find_contacts(a, meshes, s, &r.stats);
  progress.set("writing " + out_path);
  std::vector<const Interference*> unexplained;
  for (const auto& x : r.contacts.interferences) {
    std::string where = " at (" + num(x.at.x()) + ", " + num(x.at.y()) + ", " + num(x.at.z()) + ")";
    if (x.inserted >= 0) {   // an insertion (contacts/insertion.cpp): planned as a step, never joined or refused
      const std::string& in = x.inserted == x.a ? x.a_name : x.b_name;
      const std::string& host = x.inserted == x.a ? x.b_name : x.a_name;
      say(2, "\"" + in + "\" is inserted into \"" + host + "\" along (" + num(x.direction.x()) + ", " +
                 num(x.direction.y()) + ", " + num(x.direction.z()) + "): modelled overlap ~" + num(x.depth) + " mm" + where);
      continue;
    }
    if (x.is_sealed()) {   // no overlap: never refused, always one rigid unit
      say(1, "\"" + (x.sealed == x.a ? x.a_name : x.b_name) + "\" lies in a closed void of \"" +
                 (x.sealed == x.a ? x.b_name : x.a_name) + "\"" + where +
                 " (moulded or sealed in): the pair is planned as one rigid unit");
      continue;
    }
    unexplained.push_back(&x);
    std::string msg = "interference between \"" + x.a_name + "\" and \"" + x.b_name + "\": depth ~" + num(x.depth) +
                      " mm" + where + " exceeds the tolerance " + num(s.tolerance) + " mm and no straight insertion explains it";
    if (x.coincident) say(1, "warning: " + coincident_warning(x));
    if (s.interference == "warn") say(1, "warning: " + msg);
    if (s.interference == "join") say(1, msg + "; the pair is planned as one rigid unit (policy join)");
  }
  if (s.interference == "error" && !unexplained.empty()) {
    std::error_code ec;
    fs::remove(out_path, ec);   // a stale contacts.json must not be read by the next stage
    const auto& x = *unexplained.front();
    throw InputError(assembly_path + ": " + std::to_string(unexplained.size()) +
                     " interference(s) that no straight insertion explains, under policy \"error\"; first: \"" +
                     x.a_name + "\" and \"" + x.b_name + "\" overlap by ~" + num(x.depth) + " mm (tolerance " +
                     num(s.tolerance) + " mm); contacts.json not written");
  }
  write_json_file(out_path, to_json(r.contacts));
  r.path = out_path;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  say(2, "broadphase " + num(r.stats.seconds_broadphase) + " s, trees " + num(r.stats.seconds_trees) + " s, pairs " +
             num(r.stats.seconds_pairs) + " s; " + std::to_string(r.stats.triangle_pairs) + " triangle pairs");
  return r;
}

}  // namespace asmplan
