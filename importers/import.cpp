// The import stage (see import.h): resolves the product's parts from the manifest or the directory,
// reads each file once, places bodies in the product frame U in millimetres, normalises and checks
// every mesh, resolves the contact tolerance, and checks the manifest's annotations against the parts.
#include "importers/import.h"
#include "importers/specks.h"
#include "importers/manifest.h"
#include "importers/mesh_clean.h"
#include "importers/precheck.h"
#include "importers/readers.h"
#include "core/error.h"
#include "core/io.h"
#include "core/progress.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;

namespace asmplan {

double unit_scale(const std::string& u) {
  if (u == "mm") return 1;
  if (u == "cm") return 10;
  if (u == "m") return 1000;
  if (u == "in") return 25.4;
  if (u == "ft") return 304.8;
  if (u == "um") return 1e-3;
  return 0;
}

namespace {

const char* kManifestFile = "product.json";

std::string num(double x, int prec = 6) {
  std::ostringstream ss;
  ss.imbue(std::locale::classic());
  ss.precision(prec);
  ss << x;
  return ss.str();
}

// A part to build: from the manifest, or one body (or file) found in the directory.
struct PartSpec {
  std::string name;
  std::string file;        // relative to the product directory (generic form)
  std::string node;        // selector; empty: every body of the file
  std::optional<Rigid> transform;
  std::string where;       // manifest key path, empty for discovered parts
};

// The file `rel` inside `dir`, refusing anything that resolves outside the directory.
fs::path resolve_inside(const fs::path& dir, const std::string& rel, const std::string& manifest,
                        const std::string& where, const std::string& part) {
  const std::string at = manifest + ": " + where + ".file: part \"" + part + "\": \"" + rel + "\"";
  fs::path p(rel);
  if (p.is_absolute() || (!rel.empty() && (rel[0] == '/' || rel[0] == '\\')))
    throw InputError(at + " is an absolute path; part files must be inside the product directory");
  for (const auto& c : p)
    if (c == "..") throw InputError(at + " contains \"..\"; part files must be inside the product directory");
  fs::path full = dir / p;
  std::error_code ec;
  if (!fs::exists(full, ec)) throw InputError(at + ": no such file");
  if (!fs::is_regular_file(full, ec)) throw InputError(at + ": not a regular file");
  fs::path canon = fs::canonical(full, ec);
  fs::path cdir = fs::canonical(dir, ec);
  auto d = cdir.begin();
  auto c = canon.begin();
  for (; d != cdir.end(); ++d, ++c)
    if (c == canon.end() || *c != *d)
      throw InputError(at + " resolves (through a symbolic link) outside the product directory");
  if (fs::is_symlink(full, ec))
    throw InputError(at + " is a symbolic link; part files must be regular files inside the product directory "
                     "(copy the file in)");
  return full;
}

void check_finite(const Mesh& m, const std::string& file, const std::string& part) {
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (!m.vertices[v].allFinite())
      throw InputError(file + ": part \"" + part + "\": vertex " + std::to_string(v) +
                       " has a NaN or infinite coordinate");
}

// Stable de-duplication of names: the second "a" becomes "a_2", the third "a_3" (skipping taken names).
// Two part names are the same name when they agree after trimming spaces and ignoring ASCII letter case
// ("Bolt" and "bolt "): reports, file systems and people would confuse them.
std::string name_key(const std::string& n) {
  std::size_t b = n.find_first_not_of(" \t"), e = n.find_last_not_of(" \t");
  std::string k = b == std::string::npos ? std::string() : n.substr(b, e - b + 1);
  for (auto& ch : k) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return k;
}

// Stable de-duplication of names: the second "a" (or "A") becomes "a_2", the third "a_3" (skipping
// names taken, compared by name_key).
void uniquify(std::vector<std::string>& names) {
  std::set<std::string> taken;
  for (const auto& n : names) taken.insert(name_key(n));
  std::map<std::string, int> seen;
  for (auto& n : names) {
    int k = ++seen[name_key(n)];
    if (k == 1) continue;
    std::string c;
    do c = n + "_" + std::to_string(k++); while (taken.count(name_key(c)));
    taken.insert(name_key(c));
    n = c;
  }
}

std::string sanitize(std::string n) {
  for (auto& ch : n)
    if (ch == '#' || ch == '/' || ch == '\\' || static_cast<unsigned char>(ch) < 32) ch = '_';
  while (!n.empty() && n.back() == ' ') n.pop_back();
  while (!n.empty() && n.front() == ' ') n.erase(n.begin());
  return n;
}

// `s` with control characters written as \xNN, for messages.
std::string printable(const std::string& s) {
  std::string out;
  for (unsigned char ch : s) {
    if (ch >= 32 && ch != 127) { out.push_back(static_cast<char>(ch)); continue; }
    char hex[8];
    std::snprintf(hex, sizeof hex, "\\x%02X", ch);
    out += hex;
  }
  return out;
}

// The part warning of a discovered part whose name sanitize() changed: `raw` (the file's stem, or the
// body's name when `body`) of `file` became the part name `name` (after de-duplication).
std::string renamed_warning(const std::string& file, bool body, const std::string& raw, const std::string& name) {
  return "renamed: " + std::string(body ? "body" : "file name") + " \"" + printable(raw) + "\" of \"" + printable(file) + "\"" +
         " became part name \"" + name + "\" (part names replace '#', '/', '\\' and control characters by '_' and "
         "drop surrounding spaces; name the part in product.json to choose its name)";
}

// glibc's default heap policy returns freed memory to the kernel at once (trim threshold) and serves
// blocks above a sliding threshold with fresh mmap pages: every file's read buffer and scene then
// page-faults anew (about a third of an import's page faults, each costly on a virtual machine).
// Importing holds a few hundred MB at most, so keep freed memory for reuse; set once per process.
void keep_freed_memory() {
#if defined(__GLIBC__)
  static const bool done = [] {
    mallopt(M_MMAP_THRESHOLD, 32 << 20);   // fixed: blocks under 32 MB come from the heap
    mallopt(M_TRIM_THRESHOLD, 512 << 20);  // give the heap top back only above 512 MB free
    return true;
  }();
  (void)done;
#endif
}

// The product directory and its manifest (product.json, when there is one).
struct Product {
  fs::path dir;
  std::string manifest_path;
  Manifest man;
};

// The files to read, distinct, in first-use order, and with a manifest the parts to build from them.
struct PartFiles {
  std::vector<PartSpec> specs;
  std::vector<std::string> files;
  void use_file(const std::string& f) {
    if (std::find(files.begin(), files.end(), f) == files.end()) files.push_back(f);
  }
};

// One file to read and the parts it gives.
struct Job {
  std::string file;
  std::vector<int> specs;              // manifest parts that use this file
  // Outputs.
  std::vector<std::string> body_names;  // discovered: one part per body
  std::vector<std::string> body_selectors;
  std::vector<std::vector<std::string>> body_warnings;  // discovered: the reader's, per body
  std::vector<std::string> file_warnings;               // the reader's, about the whole file
  std::vector<Mesh> meshes;             // one per spec (manifest) or per body (discovered)
  std::vector<MeshReport> reports;
  std::vector<double> welds;
  std::string units;
  std::string error;                    // InputError message, if the job failed
};

// What reading a file needs: the product, its parts, the STEP chord tolerance and the triangle limit.
struct ReadSettings {
  const Product& product;
  const PartFiles& parts;
  double chord;
  std::size_t max_tris;
  Progress* ticker = nullptr;   // STEP meshing progress names the solid being meshed
  int verbosity = 1;
};

// The product directory, its manifest (its tool names checked before any part file is read), and the
// assembly's name, up direction and friction.
Product open_product(const ImportOptions& opt, Assembly& a) {
  Product p;
  std::error_code ec;
  p.dir = fs::path(opt.product_dir);
  const fs::path& dir = p.dir;
  if (!fs::exists(dir, ec)) throw InputError(opt.product_dir + ": no such product directory");
  if (!fs::is_directory(dir, ec)) throw InputError(opt.product_dir + ": not a directory (expected a product directory)");
  p.manifest_path = (dir / kManifestFile).string();

  if (fs::exists(dir / kManifestFile, ec)) p.man = parse_manifest(read_json_file(p.manifest_path, kMaxManifestBytes), p.manifest_path);
  check_tool_names(p.man, opt.tools, p.manifest_path);   // before any part file is read

  std::string dirname = fs::absolute(dir, ec).lexically_normal().filename().string();
  if (dirname.empty()) dirname = fs::absolute(dir, ec).lexically_normal().parent_path().filename().string();
  a.name = !p.man.name.empty() ? p.man.name : dirname;
  a.up = p.man.up;
  a.friction = p.man.friction;
  return p;
}

// The manifest's parts, their names unique (also after normalisation), their files inside the directory.
void add_manifest_parts(const Product& p, PartFiles& out) {
  std::set<std::string> names;
  std::map<std::string, std::string> normalised;   // name_key -> first name
  for (const auto& mp : p.man.parts) {
    if (!names.insert(mp.name).second)
      throw InputError(p.manifest_path + ": " + mp.where + ".name: duplicate part name \"" + mp.name + "\"");
    auto [it, fresh] = normalised.emplace(name_key(mp.name), mp.name);
    if (!fresh)
      throw InputError(p.manifest_path + ": " + mp.where + ".name: part name \"" + mp.name + "\" is the same as \"" +
                       it->second + "\" after normalisation (surrounding spaces and letter case are ignored)");
    std::string ext = extension_of(mp.file);
    resolve_inside(p.dir, mp.file, p.manifest_path, mp.where, mp.name);
    if (!is_supported_extension(ext))
      throw InputError(p.manifest_path + ": " + mp.where + ".file: part \"" + mp.name + "\": \"" + mp.file + "\": unknown file extension \"." +
                       ext + "\" (supported: STEP .step/.stp and the mesh formats of assimp: stl, obj, ply, off, gltf, glb, 3mf, dae, ...)");
    PartSpec s;
    s.name = mp.name;
    s.file = fs::path(mp.file).lexically_normal().generic_string();
    s.node = mp.node;
    s.transform = mp.transform;
    s.where = mp.where;
    out.use_file(s.file);
    out.specs.push_back(std::move(s));
  }
}

// Without a manifest's parts: every supported file of the directory, in name order.
void discover_part_files(const Product& p, PartFiles& out) {
  std::error_code ec;
  const fs::path& dir = p.dir;
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string fn = e.path().filename().string();
    if (fn == kManifestFile || fn[0] == '.') continue;
    if (e.is_symlink(ec) && is_supported_extension(extension_of(fn)))
      throw InputError((dir / fn).string() + ": part file is a symbolic link; part files must be regular files "
                       "inside the product directory (copy the file in)");
    if (!e.is_regular_file()) continue;
    if (is_supported_extension(extension_of(fn))) found.push_back(fn);
  }
  std::sort(found.begin(), found.end());
  for (const auto& f : found) out.use_file(f);
}

// A body of `job` becomes a part's mesh: checked, placed in the product frame in mm, normalised.
void finish_mesh(const ReadSettings& rs, Job& job, Mesh&& m, const std::string& part_name, const std::optional<Rigid>& xf,
                 double scale) {
  const std::size_t max_tris = rs.max_tris;
  std::string display = (rs.product.dir / job.file).string();
  if (m.triangles.empty()) throw InputError(display + ": part \"" + part_name + "\": empty mesh (no triangles)");
  check_finite(m, display, part_name);
  if (max_tris > 0 && m.triangles.size() > max_tris)
    throw InputError(display + ": part \"" + part_name + "\": " + std::to_string(m.triangles.size()) +
                     " triangles, more than the limit of " + std::to_string(max_tris) +
                     " (raise it with settings.max_triangles in product.json or asmplan-import --max-triangles)");
  if (xf || scale != 1.0) {
    Rigid x = xf ? *xf : Rigid::Identity();
    for (auto& v : m.vertices) v = scale * (x * v);
    for (std::size_t v = 0; v < m.vertices.size(); ++v)   // a finite 1e308 in metres is not in mm
      if (!m.vertices[v].allFinite())
        throw InputError(display + ": part \"" + part_name + "\": vertex " + std::to_string(v) +
                         " has a NaN or infinite coordinate once placed in mm (a coordinate too large for its units)");
  }
  // Weld tolerance: relative to the part's size and to its coordinates' magnitude (the precision of
  // a float coordinate in a mesh file is relative to the coordinate).
  Aabb b = bounds(m);
  double mag = std::max(b.min.cwiseAbs().maxCoeff(), b.max.cwiseAbs().maxCoeff());
  double weld = kWeldToleranceFraction * std::max(b.diagonal(), mag);
  MeshReport r = normalise_mesh(m, weld);
  if (m.triangles.empty()) throw InputError(display + ": part \"" + part_name + "\": every triangle is degenerate");
  job.meshes.push_back(std::move(m));
  job.reports.push_back(r);
  job.welds.push_back(weld);
}

// The manifest parts of one file: each its selected bodies (`node`) or all of them, merged into one mesh.
void build_manifest_parts(const ReadSettings& rs, Job& job, FileBodies& fb, double scale) {
  const std::vector<PartSpec>& specs = rs.parts.specs;
  for (std::size_t q = 0; q < job.specs.size(); ++q) {
    const PartSpec& s = specs[job.specs[q]];
    bool last_use = q + 1 == job.specs.size();
    Mesh m;
    auto add = [&](Body& b) {
      if (m.vertices.empty() && last_use) { m = std::move(b.mesh); return; }
      std::uint32_t base = static_cast<std::uint32_t>(m.vertices.size());
      m.vertices.insert(m.vertices.end(), b.mesh.vertices.begin(), b.mesh.vertices.end());
      for (auto t : b.mesh.triangles) m.triangles.push_back({base + t[0], base + t[1], base + t[2]});
    };
    if (!s.node.empty()) {
      bool hit = false;
      for (auto& b : fb.bodies)
        if (b.name == s.node || b.selector == s.node) { add(b); hit = true; }
      if (!hit) {
        std::string avail;
        for (std::size_t k = 0; k < fb.bodies.size() && k < 12; ++k)
          avail += (k ? ", " : "") + std::string("\"") + fb.bodies[k].selector + "\"";
        if (fb.bodies.size() > 12) avail += ", ...";
        if (fb.bodies.size() == 1 && fb.bodies[0].selector.empty()) avail = "one unnamed body";
        throw InputError(rs.product.manifest_path + ": " + s.where + ".node: part \"" + s.name + "\": no body \"" + s.node +
                         "\" in " + s.file + " (bodies: " + avail + ")");
      }
    } else {
      for (auto& b : fb.bodies) add(b);
    }
    finish_mesh(rs, job, std::move(m), s.name, s.transform, scale);
  }
}

// Reads one file and builds its parts (the manifest's) or one part per body (discovered).
void run_job(const ReadSettings& rs, Job& job) {
  const Manifest& man = rs.product.man;
  const std::vector<PartSpec>& specs = rs.parts.specs;
  std::string full = (rs.product.dir / job.file).string();
  std::string ext = extension_of(job.file);
  // Errors of the readers name the file; add which part(s) it is meant to be.
  std::string label;
  if (job.specs.empty()) {
    label = "part \"" + sanitize(fs::path(job.file).stem().string()) + "\"";
  } else {
    for (int k : job.specs) label += (label.empty() ? "" : ", ") + std::string("\"") + specs[k].name + "\"";
    label = (job.specs.size() == 1 ? "part " : "parts ") + label + " (" + specs[job.specs[0]].where + ".file)";
  }
  FileBodies fb;
  try {
    precheck_part_file(full, full, ext, rs.max_tris);
    StepReadOptions so;   // STEP: chord, damaged files, meshing progress (importers/readers.h)
    so.chord_tol = rs.chord;
    so.angle_deg = man.settings.angle_tolerance_deg * 4;
    so.keep_damaged = man.damaged_step == "warn";
    if (rs.ticker) so.progress = [&](const std::string& w, long d, long n) { rs.ticker->set(job.file + ": " + w, d, n); };
    fb = is_step_extension(ext) ? read_step_file(full, full, so) : read_mesh_file(full, full, rs.max_tris);
  } catch (const InputError& e) {
    std::string m = e.what();
    if (m.rfind(full + ": ", 0) == 0) m = m.substr(full.size() + 2);
    throw InputError(full + ": " + label + ": " + m);
  }
  if (fb.bodies.empty()) throw InputError(full + ": " + label + ": the file holds no mesh or solid (empty file?)");
  job.file_warnings = fb.warnings;
  if (rs.ticker && rs.verbosity >= 2)
    for (const auto& t : fb.timings) rs.ticker->line(job.file + ": " + t);
  // Units: STEP is converted by OCCT; mesh formats use the manifest's units, else the file's, else mm.
  job.units = !fb.units.empty() ? (fb.file_units.empty() ? fb.units : fb.file_units)
              : !man.units.empty() ? man.units : !fb.file_units.empty() ? fb.file_units : "mm";
  double scale = fb.units.empty() ? unit_scale(job.units) : 1.0;
  if (!man.has_parts) {
    for (auto& b : fb.bodies) {
      job.body_names.push_back(b.name);
      job.body_selectors.push_back(b.selector);
      job.body_warnings.push_back(b.warnings);
      std::string pn = fb.bodies.size() == 1 ? fs::path(job.file).stem().string() : b.name;
      finish_mesh(rs, job, std::move(b.mesh), pn, std::nullopt, scale);
    }
    return;
  }
  build_manifest_parts(rs, job, fb, scale);
}

// Runs every job: STEP files first, one at a time (OCCT's reader keeps global state), then the mesh files
// on worker threads (each with its own assimp importer). Throws the first failing file's error, in file order.
void read_files(const ImportOptions& opt, const ReadSettings& rs, std::vector<Job>& jobs, Progress& ticker) {
  const fs::path& dir = rs.product.dir;
  std::atomic<std::size_t> next{0}, done{0};
  auto guarded = [&](Job& job) {
    if (opt.verbosity >= 2) ticker.line("reading " + (dir / job.file).string());
    if (is_step_extension(extension_of(job.file)))
      ticker.set("reading " + job.file + " (STEP: tessellating)", static_cast<long>(done.load()), static_cast<long>(jobs.size()));
    try {
      run_job(rs, job);
    } catch (const InputError& e) {
      job.error = e.what();
    } catch (const std::bad_alloc&) {
      job.error = (dir / job.file).string() + ": out of memory while reading the file";
    }
    std::size_t d = ++done;
    ticker.set("reading files", static_cast<long>(d), static_cast<long>(jobs.size()));
  };
  for (auto& job : jobs)
    if (is_step_extension(extension_of(job.file))) guarded(job);
  {
    int threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::min(4u, std::max(1u, std::thread::hardware_concurrency())));
    threads = static_cast<int>(std::min<std::size_t>(threads, jobs.size()));
    auto worker = [&]() {
      for (;;) {
        std::size_t k = next++;
        if (k >= jobs.size()) return;
        if (!is_step_extension(extension_of(jobs[k].file))) guarded(jobs[k]);
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
  }
  for (const auto& job : jobs)
    if (!job.error.empty()) throw InputError(job.error);  // the first failing file, in file order
}

// The parts in their final order, with their meshes, units and weld tolerances.
struct OrderedParts {
  std::set<std::string> units_seen;
  std::vector<Mesh> meshes;
  double weld_min = 1e300, weld_max = 0;
  std::size_t warned = 0;   // parts with mesh-check warnings

  void take(Assembly& a, Job& job, std::size_t k, const std::string& name, const std::string& source) {
    Part p;
    p.id = static_cast<int>(a.parts.size());
    p.name = name;
    p.source = source;
    const Mesh& m = job.meshes[k];
    p.triangles = m.triangles.size();
    p.vertices = m.vertices.size();
    p.box = job.reports[k].box;
    p.volume = job.reports[k].volume;
    p.warnings = warnings_of(job.reports[k]);
    warned += !p.warnings.empty();
    weld_min = std::min(weld_min, job.welds[k]);
    weld_max = std::max(weld_max, job.welds[k]);
    a.parts.push_back(p);
    meshes.push_back(std::move(job.meshes[k]));
    units_seen.insert(job.units);
    if (k == 0)   // the file's own warnings (a damaged STEP file kept): on its first part
      for (const auto& w : job.file_warnings) a.parts.back().warnings.push_back(w);
  }
};

// Manifest order, with the manifest's per-part annotations.
void order_manifest_parts(const Product& product, const PartFiles& pf, std::vector<Job>& jobs, Assembly& a,
                          OrderedParts& out) {
  const Manifest& man = product.man;
  const std::vector<PartSpec>& specs = pf.specs;
  std::vector<std::pair<int, int>> where(specs.size());  // spec -> (job, index in job)
  for (std::size_t j = 0; j < jobs.size(); ++j)
    for (std::size_t q = 0; q < jobs[j].specs.size(); ++q) where[jobs[j].specs[q]] = {int(j), int(q)};
  for (std::size_t k = 0; k < specs.size(); ++k) {
    const PartSpec& s = specs[k];
    out.take(a, jobs[where[k].first], where[k].second, s.name, s.node.empty() ? s.file : s.file + "#" + s.node);
    a.parts.back().moves = man.parts[k].moves;
    a.parts.back().material = man.parts[k].material;
    a.parts.back().service = man.parts[k].service;
    a.parts.back().density = part_density(man, man.parts[k], product.manifest_path);
    a.parts.back().position_tolerance = man.parts[k].position_tolerance;   // issue 26
    if (!man.parts[k].kind.empty()) {
      a.parts.back().kind = man.parts[k].kind;
      a.parts.back().kind_declared = true;
    }
  }
}

// Files in name order and their bodies in file order, named after the file or the body, made unique.
void order_discovered_parts(std::vector<Job>& jobs, Assembly& a, OrderedParts& out) {
  std::vector<std::string> names, sources, raws;   // raws: what the name was made from
  std::vector<char> from_body;
  for (const auto& job : jobs) {
    std::string stem = fs::path(job.file).stem().string();
    std::size_t nb = job.body_names.size();
    for (std::size_t b = 0; b < nb; ++b) {
      bool body = nb > 1 && !sanitize(job.body_names[b]).empty();
      std::string raw = body ? job.body_names[b] : stem;
      std::string n = sanitize(raw);
      if (nb > 1 && !body) n += "_" + std::to_string(b + 1);
      if (n.empty()) n = "part";
      names.push_back(n);
      raws.push_back(raw);
      from_body.push_back(body);
      sources.push_back(nb > 1 ? job.file + "#" + job.body_selectors[b] : job.file);
    }
  }
  uniquify(names);
  std::size_t i = 0;
  for (auto& job : jobs)
    for (std::size_t b = 0; b < job.body_names.size(); ++b, ++i) {
      out.take(a, job, b, names[i], sources[i]);
      for (const auto& w : job.body_warnings[b]) a.parts.back().warnings.push_back(w);
      if (sanitize(raws[i]) != raws[i])
        a.parts.back().warnings.push_back(renamed_warning(job.file, from_body[i], raws[i], names[i]));
    }
}

// The manifest's annotations (fasteners, tools, subassemblies, rules, settings), checked against the parts.
void add_annotations(const Manifest& man, const std::string& manifest_path, Assembly& a) {
  a.fasteners = man.fasteners;
  a.tools = man.tools;
  a.subassemblies = man.subassemblies;
  a.rules = man.rules;
  a.settings = man.settings;
  auto need_part = [&](const std::string& n, const std::string& where) {
    if (a.find(n) < 0) throw InputError(manifest_path + ": " + where + ": no part named \"" + n + "\"");
  };
  for (std::size_t k = 0; k < a.fasteners.size(); ++k) {
    std::string w = "$.fasteners[" + std::to_string(k) + "]";
    need_part(a.fasteners[k].part, w + ".part");
    for (std::size_t q = 0; q < a.fasteners[k].fastens.size(); ++q)
      need_part(a.fasteners[k].fastens[q], w + ".fastens[" + std::to_string(q) + "]");
    Part& fp = a.parts[a.find(a.fasteners[k].part)];
    if (fp.kind_declared && fp.kind != "fastener")
      throw InputError(manifest_path + ": " + w + ".part: \"" + fp.name + "\" is declared \"kind\": \"" + fp.kind +
                       "\" in $.parts but listed as a fastener");
    fp.kind = "fastener";
    fp.kind_declared = true;
  }
  for (std::size_t k = 0; k < a.tools.size(); ++k)
    for (std::size_t q = 0; q < a.tools[k].targets.size(); ++q)
      need_part(a.tools[k].targets[q], "$.tools[" + std::to_string(k) + "].targets[" + std::to_string(q) + "]");
  for (std::size_t k = 0; k < a.subassemblies.size(); ++k)
    for (std::size_t q = 0; q < a.subassemblies[k].parts.size(); ++q)
      need_part(a.subassemblies[k].parts[q], "$.subassemblies[" + std::to_string(k) + "].parts[" + std::to_string(q) + "]");
  if (!a.rules.base_part.empty()) need_part(a.rules.base_part, "$.rules.base_part");
  for (std::size_t k = 0; k < a.rules.precedence.size(); ++k) {
    need_part(a.rules.precedence[k].first, "$.rules.precedence[" + std::to_string(k) + "].before");
    need_part(a.rules.precedence[k].second, "$.rules.precedence[" + std::to_string(k) + "].after");
  }
}

// What was understood: the lines asmplan-import prints.
std::vector<std::string> import_summary(const ImportOptions& opt, const Assembly& a, const Manifest& man, std::size_t nfiles,
                                        const OrderedParts& parts, const Aabb& box) {
  std::vector<std::string> summary;
  const double weld_min = parts.weld_min, weld_max = parts.weld_max;
  std::size_t tris = 0;
  for (const auto& p : a.parts) tris += p.triangles;
  summary.push_back("product \"" + a.name + "\": " + std::to_string(a.parts.size()) + " parts from " +
                    std::to_string(nfiles) + " file" + (nfiles == 1 ? "" : "s") +
                    (man.present ? " (product.json)" : " (no product.json: every supported file is a part)") +
                    ", " + std::to_string(tris) + " triangles");
  summary.push_back("units " + a.units + " (model in mm), up [" + num(a.up.x()) + ", " + num(a.up.y()) + ", " +
                    num(a.up.z()) + "], size " + num(box.size().x()) + " x " + num(box.size().y()) + " x " +
                    num(box.size().z()) + " mm");
  summary.push_back("contact tolerance " + num(a.tolerance) + " mm (" +
                    (a.settings.contact_tolerance ? std::string("from settings") : "5e-4 of the diagonal " + num(box.diagonal())) +
                    "), weld tolerance " + num(weld_min) +
                    (weld_max > weld_min * 1.0001 ? ".." + num(weld_max) : std::string()) + " mm (1e-6 of each part's size)");
  if (!a.fasteners.empty() || !a.tools.empty() || !a.subassemblies.empty() || !a.rules.base_part.empty())
    summary.push_back(std::to_string(a.fasteners.size()) + " fasteners, " + std::to_string(a.tools.size()) +
                      " tool uses, " + std::to_string(a.subassemblies.size()) + " required subassemblies" +
                      (a.rules.base_part.empty() ? "" : ", base part " + a.rules.base_part));
  for (const auto& p : a.parts) {
    if (opt.verbosity >= 2)
      summary.push_back("  " + p.name + " <- " + p.source + ": " + std::to_string(p.triangles) + " triangles, volume " +
                        num(p.volume) + " mm^3");
    for (const auto& w : p.warnings) summary.push_back("warning: part \"" + p.name + "\" (" + p.source + "): " + w);
  }
  if (parts.warned == 0) summary.push_back("mesh checks: every part closed, manifold and outward oriented");
  return summary;
}

}  // namespace

ImportResult import_product(const ImportOptions& opt) {
  keep_freed_memory();
  // Progress at least every 2 s, also while one large STEP file is being read (the ticker repeats it).
  std::unique_ptr<Progress> own;
  if (!opt.progress) own = std::make_unique<Progress>("import", opt.verbosity >= 1);
  Progress& ticker = opt.progress ? *opt.progress : *own;
  ticker.set("reading the product directory " + opt.product_dir);
  ImportResult res;
  Assembly& a = res.assembly;
  Product product = open_product(opt, a);
  const Manifest& man = product.man;

  // 1. Which files, which parts.
  PartFiles parts;
  if (man.has_parts) add_manifest_parts(product, parts);
  else discover_part_files(product, parts);
  if (parts.files.empty())
    throw InputError(opt.product_dir + ": the product has no parts (no supported mesh or STEP file" +
                     std::string(man.present ? " and no \"parts\" in product.json" : "") + ")");

  // 2. Read every file once and build its parts: one job per file. Mesh files run on worker threads
  // (each with its own assimp importer); STEP files run first, one at a time (OCCT's reader keeps
  // global state). Every part is normalised independently, so the result does not depend on threads.
  double chord = opt.tessellation_tolerance ? *opt.tessellation_tolerance : man.settings.tessellation_tolerance;
  const std::size_t max_tris = opt.max_triangles ? *opt.max_triangles
                               : man.max_triangles ? *man.max_triangles : kDefaultMaxTriangles;
  std::vector<Job> jobs(parts.files.size());
  for (std::size_t f = 0; f < parts.files.size(); ++f) jobs[f].file = parts.files[f];
  for (std::size_t k = 0; k < parts.specs.size(); ++k)
    for (auto& j : jobs)
      if (j.file == parts.specs[k].file) j.specs.push_back(static_cast<int>(k));
  read_files(opt, ReadSettings{product, parts, chord, max_tris, &ticker, opt.verbosity}, jobs, ticker);

  ticker.set("ordering and checking " + std::to_string(jobs.size()) + " files' parts");
  // 3. Parts in order: manifest order, or files in name order and their bodies in file order.
  OrderedParts ordered;
  if (man.has_parts) order_manifest_parts(product, parts, jobs, a, ordered);
  else order_discovered_parts(jobs, a, ordered);
  a.units = ordered.units_seen.size() == 1 ? *ordered.units_seen.begin() : "mixed";

  // 4. Specks dropped, against the tolerance the product will have (they hardly change its box).
  drop_specks(man, opt.contact_tolerance ? *opt.contact_tolerance
                   : man.settings.contact_tolerance ? *man.settings.contact_tolerance : kContactToleranceFraction * a.box().diagonal(),
              a, ordered.meshes);

  // 5. Annotations, checked against the parts.
  add_annotations(man, product.manifest_path, a);

  // 6. The contact tolerance.
  Aabb box = a.box();
  if (opt.contact_tolerance) a.settings.contact_tolerance = *opt.contact_tolerance;
  a.tolerance = a.settings.contact_tolerance ? *a.settings.contact_tolerance : kContactToleranceFraction * box.diagonal();
  if (opt.tessellation_tolerance) a.settings.tessellation_tolerance = *opt.tessellation_tolerance;

  // 7. What was understood.
  res.summary = import_summary(opt, a, man, parts.files.size(), ordered, box);
  res.meshes = std::move(ordered.meshes);
  return res;
}

void write_import(const std::string& out_dir, const ImportResult& r, bool glb) {
  fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (!fs::is_directory(out, ec)) throw InputError(out_dir + ": cannot create the output directory");
  std::string meshes_tmp = (out / (std::string(kMeshStoreFile) + ".import-tmp")).string();
  std::string assembly_tmp = (out / (std::string(kAssemblyFile) + ".import-tmp")).string();
  std::string glb_tmp = (out / "assembly.glb.import-tmp").string();
  write_mesh_store(meshes_tmp, r.meshes);
  try {
    if (glb) write_glb(glb_tmp, r.assembly, r.meshes);
    write_file_atomic(assembly_tmp, to_json(r.assembly).dump(2) + "\n");
  } catch (...) {
    fs::remove(meshes_tmp, ec);
    fs::remove(glb_tmp, ec);
    throw;
  }
  if (glb) {
    fs::rename(glb_tmp, out / "assembly.glb", ec);
    if (ec) {
      fs::remove(glb_tmp, ec);
      fs::remove(meshes_tmp, ec);
      fs::remove(assembly_tmp, ec);
      throw InputError(out_dir + ": cannot rename assembly.glb into place: " + ec.message());
    }
  }
  fs::rename(meshes_tmp, out / kMeshStoreFile, ec);
  if (ec) {
    fs::remove(meshes_tmp, ec);
    fs::remove(assembly_tmp, ec);
    throw InputError(out_dir + ": cannot rename the mesh store into place: " + ec.message());
  }
  fs::rename(assembly_tmp, out / kAssemblyFile, ec);
  if (ec) {
    fs::remove(assembly_tmp, ec);
    throw InputError(out_dir + ": cannot rename assembly.json into place: " + ec.message());
  }
}

}  // namespace asmplan
