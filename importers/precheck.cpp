// Pre-read checks of part files (see precheck.h): triangle counts of STL, PLY, OBJ and OFF against the
// limit, PLY headers, STEP framing. Reads the first and last few kilobytes of a file; a text STL or OBJ
// large enough to hold more triangles than the limit is scanned once (no allocation per line).
#include "importers/precheck.h"
#include "core/error.h"
#include "core/io.h"
#include "importers/import.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string_view>
#include <vector>

namespace asmplan {
namespace {

std::string head_of(std::ifstream& in, std::size_t n) {
  std::string s(n, '\0');
  in.seekg(0);
  in.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(in.gcount()));
  in.clear();
  return s;
}

std::string tail_of(std::ifstream& in, std::uint64_t size, std::size_t n) {
  std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(size, n));
  std::string s(k, '\0');
  in.seekg(static_cast<std::streamoff>(size - k));
  in.read(s.data(), static_cast<std::streamsize>(k));
  s.resize(static_cast<std::size_t>(in.gcount()));
  in.clear();
  return s;
}

std::string limit_hint(std::size_t max) {
  return "more than the limit of " + std::to_string(max) +
         " triangles per part file (raise it with settings.max_triangles in product.json or asmplan-import "
         "--max-triangles)";
}

// Reads the file line by line from the start (lines cut at 64 KiB: a longer "line" is not one of a mesh
// format) and calls f(line) until it returns false.
template <class F>
void for_each_line(std::ifstream& in, F&& f) {
  in.clear();
  in.seekg(0);
  std::vector<char> buf(1 << 16);
  std::string line;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::size_t n = static_cast<std::size_t>(in.gcount());
    for (std::size_t k = 0; k < n; ++k) {
      if (buf[k] == '\n' || line.size() >= (1u << 16)) {
        if (!f(line)) return;
        line.clear();
        if (buf[k] == '\n') continue;
      }
      line.push_back(buf[k]);
    }
  }
  if (!line.empty()) f(line);
}

// The whitespace-separated tokens of a line.
std::vector<std::string_view> tokens_of(const std::string& line) {
  std::vector<std::string_view> t;
  std::size_t k = 0;
  while (k < line.size()) {
    while (k < line.size() && std::isspace(static_cast<unsigned char>(line[k]))) ++k;
    std::size_t b = k;
    while (k < line.size() && !std::isspace(static_cast<unsigned char>(line[k]))) ++k;
    if (k > b) t.emplace_back(line.data() + b, k - b);
  }
  return t;
}

[[noreturn]] void refuse_count(const std::string& display, const std::string& what, std::size_t max) {
  throw InputError(display + ": " + what + ", " + limit_hint(max));
}

// A file that holds (or declares) `what` `verts` vertices, more than three per allowed triangle.
[[noreturn]] void refuse_vertices(const std::string& display, const std::string& what, std::uint64_t verts, std::size_t max) {
  throw InputError(display + ": " + what + " " + std::to_string(verts) + " vertices, more than 3 times the limit of " +
                   std::to_string(max) + " triangles per part file (raise it with settings.max_triangles in product.json or "
                   "asmplan-import --max-triangles)");
}

// An ASCII STL holds at least as many triangles as it has "vertex" tokens (three per facet counted, as
// assimp counts them) over three; each takes at least 7 bytes ("vertex "), so a file of fewer than
// 21 * max bytes is under the limit without being read. Larger ones are scanned (no allocation).
void check_ascii_stl(std::ifstream& in, std::uint64_t size, const std::string& display, std::size_t max) {
  if (max == 0 || size / 21 <= max) return;
  std::uint64_t positions = 0;
  int in_facet = 0;
  for_each_line(in, [&](const std::string& line) {
    const std::vector<std::string_view> t = tokens_of(line);
    if (!t.empty() && (t[0] == "solid" || t[0] == "endsolid")) return true;   // a name is no vertex
    for (std::string_view w : t)
      if (w == "facet") in_facet = 0;
      else if (w == "vertex" && in_facet < 3) ++in_facet, ++positions;
    return positions / 3 <= max;
  });
  if (positions / 3 > max) refuse_count(display, "ASCII STL holds at least " + std::to_string(positions / 3) + " triangles", max);
}

// An OBJ face line "f a b c ..." with n corners gives n - 2 triangles; each triangle takes at least two
// bytes (" 3"), so a file of at most 2 * max bytes is under the limit unread. Vertex lines ("v x y z")
// count too, three per allowed triangle, as for PLY.
void check_obj(std::ifstream& in, std::uint64_t size, const std::string& display, std::size_t max) {
  if (max == 0 || size / 2 <= max) return;
  std::uint64_t tris = 0, verts = 0;
  for_each_line(in, [&](const std::string& line) {
    std::size_t k = line.find_first_not_of(" \t");
    if (k == std::string::npos || k + 1 >= line.size() || (line[k + 1] != ' ' && line[k + 1] != '\t')) return true;
    if (line[k] == 'f') {   // corners up to a comment
      std::size_t n = tokens_of(line.substr(0, line.find('#'))).size() - 1;
      if (n >= 3) tris += n - 2;
    } else if (line[k] == 'v') {
      ++verts;
    }
    return tris <= max && verts <= 3ull * max;
  });
  if (tris > max) refuse_count(display, "OBJ file holds at least " + std::to_string(tris) + " triangles", max);
  if (verts > 3ull * max)
    refuse_vertices(display, "OBJ file holds at least", verts, max);
}

// An OFF header: "OFF" (or COFF, NOFF, ...) then the vertex, face and edge counts, which assimp
// allocates for before reading. Faces count at least one triangle each; every vertex and face line
// takes at least two bytes.
void check_off(std::ifstream& in, std::uint64_t size, const std::string& display, std::size_t max) {
  std::vector<std::string> words;
  for_each_line(in, [&](const std::string& line) {
    std::string body = line.substr(0, line.find('#'));
    for (std::string_view t : tokens_of(body)) words.emplace_back(t);
    return words.size() < 4;
  });
  if (words.size() < 3 || words[0].size() < 3 || words[0].compare(words[0].size() - 3, 3, "OFF") != 0) return;
  std::uint64_t nv = 0, nf = 0;
  try {
    std::size_t used = 0;
    nv = std::stoull(words[1], &used);
    if (used != words[1].size()) return;
    nf = std::stoull(words[2], &used);
    if (used != words[2].size()) return;
  } catch (const std::exception&) {
    return;   // not counts: assimp says what is wrong
  }
  if (max > 0 && nf > max) refuse_count(display, "OFF header declares " + std::to_string(nf) + " faces (at least as many triangles)", max);
  if (max > 0 && nv > 3ull * max)
    refuse_vertices(display, "OFF header declares", nv, max);
  if (nv > size || nf > size || 2 * (nv + nf) > size)
    throw InputError(display + ": OFF header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                     " faces but the file has only " + std::to_string(size) + " bytes (truncated?)");
}

// glTF and GLB: assimp reads one mesh per primitive, allocating what its accessors' counts say. A
// primitive of mode 4 (triangles, the default) has its indices' count (else its POSITION count) / 3
// triangles, a strip or fan (modes 5, 6) count - 2. Anything not of the glTF forms is left to assimp.
void check_gltf(std::ifstream& in, std::uint64_t size, const std::string& display, std::size_t max, bool glb) {
  if (max == 0) return;
  std::string text;
  if (glb) {   // 12-byte header, then the JSON chunk: length, "JSON", bytes
    std::string h = head_of(in, 20);
    if (h.size() < 20 || h.compare(0, 4, "glTF") != 0 || h.compare(16, 4, "JSON") != 0) return;
    std::uint32_t len = 0;
    std::memcpy(&len, h.data() + 12, 4);
    if (len > size - 20 || len > kMaxManifestBytes) return;
    in.seekg(20);
    text.resize(len);
    in.read(text.data(), len);
    text.resize(static_cast<std::size_t>(in.gcount()));
    in.clear();
  } else {
    if (size > kMaxManifestBytes) return;
    text = head_of(in, static_cast<std::size_t>(size));
  }
  json j;
  try {
    j = parse_json_text(text, display);
  } catch (const InputError&) {
    return;   // not JSON: assimp says what is wrong
  }
  const json* acc = j.is_object() && j.contains("accessors") && j["accessors"].is_array() ? &j["accessors"] : nullptr;
  auto count_of = [&](const json& index) -> std::uint64_t {
    if (!acc || !index.is_number_unsigned() || index.get<std::uint64_t>() >= acc->size()) return 0;
    const json& a = (*acc)[index.get<std::size_t>()];
    return a.is_object() && a.contains("count") && a["count"].is_number_unsigned() ? a["count"].get<std::uint64_t>() : 0;
  };
  std::uint64_t tris = 0, verts = 0;
  if (j.is_object() && j.contains("meshes") && j["meshes"].is_array())
    for (const json& m : j["meshes"]) {
      if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array()) continue;
      for (const json& p : m["primitives"]) {
        if (!p.is_object()) continue;
        const int mode = p.contains("mode") && p["mode"].is_number_integer() ? p["mode"].get<int>() : 4;
        std::uint64_t pos = p.contains("attributes") && p["attributes"].is_object() && p["attributes"].contains("POSITION")
                                ? count_of(p["attributes"]["POSITION"]) : 0;
        std::uint64_t n = p.contains("indices") ? count_of(p["indices"]) : pos;
        const std::uint64_t k = std::min<std::uint64_t>(n, UINT32_MAX);
        verts += std::min<std::uint64_t>(pos, UINT32_MAX);
        if (mode == 4) tris += k / 3;
        else if ((mode == 5 || mode == 6) && k >= 2) tris += k - 2;
      }
    }
  if (tris > max) refuse_count(display, "glTF accessors declare " + std::to_string(tris) + " triangles", max);
  if (verts > 3ull * max)
    refuse_vertices(display, "glTF accessors declare", verts, max);
}

// COLLADA: <triangles count="N">, <polylist count="N">, <polygons count="N"> and <tristrips ...> each
// give at least N triangles (a strip at least one). Each triangle takes at least 6 bytes of indices
// ("0 0 0 "), so a file under 6 * max bytes passes unread; a larger one is scanned for the tags.
void check_dae(std::ifstream& in, std::uint64_t size, const std::string& display, std::size_t max) {
  if (max == 0 || size / 6 <= max) return;
  std::uint64_t tris = 0;
  for_each_line(in, [&](const std::string& line) {
    for (const char* tag : {"<triangles", "<polylist", "<polygons", "<trifans", "<tristrips"})
      for (std::size_t at = line.find(tag); at != std::string::npos; at = line.find(tag, at + 1)) {
        std::size_t end = line.find('>', at), c = line.find("count=\"", at);
        if (c == std::string::npos || (end != std::string::npos && c > end)) continue;
        tris += std::strtoull(line.c_str() + c + 7, nullptr, 10);
      }
    return tris <= max;
  });
  if (tris > max) refuse_count(display, "COLLADA file declares at least " + std::to_string(tris) + " triangles", max);
}

void check_stl(std::ifstream& in, std::uint64_t size, const std::string& display, std::size_t max) {
  std::string h = head_of(in, 84);
  // ASCII STL starts with "solid" (so may a binary one's header: then the size decides, as in assimp).
  std::uint32_t count = 0;
  if (h.size() == 84) std::memcpy(&count, h.data() + 80, 4);
  const std::uint64_t need = 84 + 50ull * count;
  const bool solid = h.rfind("solid", 0) == 0;
  if (solid && (h.size() < 84 || need != size)) return check_ascii_stl(in, size, display, max);   // ASCII STL
  if (h.size() < 84) return;   // too short for any STL: assimp says so
  if (max > 0 && count > max)
    throw InputError(display + ": binary STL header says " + std::to_string(count) + " triangles, " + limit_hint(max));
  if (need > size)
    throw InputError(display + ": binary STL header says " + std::to_string(count) + " triangles (" + std::to_string(need) +
                     " bytes) but the file has only " + std::to_string(size) + " bytes (truncated?)");
}

// One element of a PLY header: its name, count and properties (type "list" for lists).
struct PlyProperty {
  std::string name, type, count_type;   // count_type: the list's count type ("" for a scalar)
};
struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

const std::set<std::string>& ply_types() {
  static const std::set<std::string> types = {"char", "uchar", "short", "ushort", "int", "uint", "float",
                                              "double", "int8", "uint8", "int16", "uint16", "int32",
                                              "uint32", "float32", "float64"};
  return types;
}

// Parses the header lines of `h` (the file's first 64 KiB) strictly: only the lines of the PLY format
// pass, "format" is the second line (CGAL's reader expects it there), "end_header" a line of its own.
// The strictness began with assimp's parser, which looped for ever or corrupted its heap on headers it
// did not expect (found by fuzz_import_ply: no end_header, "end_header" inside a comment, a second format
// line, "Ply", a garbled version, bytes outside printable ASCII); CGAL's reader is now behind it.
std::vector<PlyElement> parse_ply_header(const std::string& h, const std::string& display, bool& binary) {
  if (h.rfind("ply\n", 0) != 0 && h.rfind("ply\r\n", 0) != 0)
    throw InputError(display + ": not a readable PLY file: its first line is not \"ply\"");
  auto bad_line = [&](const std::string& line) {
    return InputError(display + ": not a readable PLY file: bad header line \"" + line.substr(0, 60) + "\"");
  };
  std::istringstream lines(h);
  std::string line;
  bool ended = false;
  std::vector<PlyElement> elements;
  for (int k = 0; !ended && std::getline(lines, line); ++k) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    for (char ch : line)   // the header is printable ASCII
      if ((static_cast<unsigned char>(ch) < 0x20 && ch != '\t') || static_cast<unsigned char>(ch) > 0x7e) throw bad_line(line);
    std::istringstream w(line);
    std::string kw, name, extra;
    w >> kw;
    if (k == 0) {
      if (kw != "ply" || w >> name) throw bad_line(line);
    } else if (k == 1 && kw != "format") {
      throw InputError(display + ": not a readable PLY file: its second line is not the format line (\"format ascii 1.0\", ...)");
    } else if (kw == "format") {
      std::string version;
      w >> name >> version;
      if (k != 1 || kw != "format" || (name != "ascii" && name != "binary_little_endian" && name != "binary_big_endian") ||
          version != "1.0" || w >> extra)
        throw bad_line(line);
      binary = name.rfind("binary", 0) == 0;
    } else if (kw == "end_header") {
      if (w >> name) throw bad_line(line);
      ended = true;
    } else if (kw == "comment" || kw == "obj_info") {
      continue;
    } else if (kw == "property") {
      PlyProperty p;
      std::string t1, t2, t3;
      w >> t1 >> t2 >> t3;
      if (t1 == "list") {
        if (!ply_types().count(t2) || !ply_types().count(t3) || !(w >> p.name)) throw bad_line(line);
        p.type = "list", p.count_type = t2;
      } else {
        if (!ply_types().count(t1) || t2.empty() || !t3.empty()) throw bad_line(line);
        p.type = t1, p.name = t2;
      }
      if (elements.empty()) throw bad_line(line);   // a property before any element
      elements.back().properties.push_back(p);
    } else if (kw == "element") {
      PlyElement e;
      if (!(w >> e.name >> e.count) || w >> extra) throw bad_line(line);
      elements.push_back(e);
    } else {
      throw bad_line(line);
    }
  }
  if (!ended)
    throw InputError(display + ": not a readable PLY file: no \"end_header\" line in its first " + std::to_string(h.size()) + " bytes");
  return elements;
}

// What CGAL's PLY reader (CGAL 5.5, CGAL/IO/PLY/PLY_reader.h) trusts: it loops over an element's count
// even when the element has no properties (for ever, on a count of 10^18); it resizes a face's list to
// the count it reads before reading the entries (4 billion with a 32-bit count); and it casts a vertex's
// x, y, z (a halfedge's source, target) to the types it expects without checking (a null dereference
// when assertions are off). So: every element has a property, list counts are 8 or 16 bits, coordinates
// are float or double, and the header's counts fit the triangle limit and the file.
void check_ply(std::ifstream& in, std::uint64_t size, const std::string& display, std::size_t max) {
  bool binary = false;
  const std::vector<PlyElement> elements = parse_ply_header(head_of(in, 1 << 16), display, binary);
  auto refuse = [&](const std::string& why) { throw InputError(display + ": not a readable PLY file: " + why); };
  std::uint64_t items = 0;
  for (const PlyElement& e : elements) {
    if (e.properties.empty() && e.count > 0) refuse("element \"" + e.name + "\" has no properties");
    items += std::min<std::uint64_t>(e.count, UINT64_MAX / 2);
    if (max > 0 && ((e.name == "face" && e.count > max) || (e.name == "vertex" && e.count > 3ull * max)))
      throw InputError(display + ": PLY header declares " + std::to_string(e.count) + " " + e.name + " elements, " + limit_hint(max));
    auto is_vertex = e.name == "vertex" || e.name == "vertices";
    for (const PlyProperty& p : e.properties) {
      static const std::set<std::string> small = {"char", "uchar", "short", "ushort", "int8", "uint8", "int16", "uint16"};
      if (p.type == "list" && !small.count(p.count_type))
        refuse("list property \"" + p.name + "\" of element \"" + e.name + "\" counts its entries with a " + p.count_type +
               "; asmplan reads lists whose counts are 8 or 16 bits (uchar, ushort, ...)");
      const bool coord = is_vertex && (p.name == "x" || p.name == "y" || p.name == "z");
      if (coord && p.type != "float" && p.type != "double" && p.type != "float32" && p.type != "float64")
        refuse("vertex coordinate \"" + p.name + "\" has type " + p.type + "; asmplan reads float or double coordinates");
      if (e.name == "halfedge" && (p.name == "source" || p.name == "target") && p.type != "uint" && p.type != "uint32")
        refuse("halfedge property \"" + p.name + "\" has type " + p.type + " (CGAL's halfedges have uint sources and targets)");
    }
  }
  // Every element takes at least one byte (a binary value, or a digit in ASCII).
  if (items > size)
    throw InputError(display + ": PLY header declares " + std::to_string(items) + " elements but the file has only " +
                     std::to_string(size) + " bytes (truncated?)");
}

void check_step(std::ifstream& in, std::uint64_t size, const std::string& display) {
  std::string h = head_of(in, 4096);
  std::size_t k = 0;
  while (k < h.size() && std::isspace(static_cast<unsigned char>(h[k]))) ++k;
  if (h.compare(k, 13, "ISO-10303-21;") != 0)
    throw InputError(display + ": not a readable STEP file: it does not start with \"ISO-10303-21;\"");
  std::string t = tail_of(in, size, 4096);
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  if (t.size() < 17 || t.compare(t.size() - 17, 17, "END-ISO-10303-21;") != 0)
    throw InputError(display + ": not a readable STEP file: it does not end with \"END-ISO-10303-21;\" (truncated?)");
}

}  // namespace

void precheck_part_file(const std::string& path, const std::string& display, const std::string& ext,
                        std::size_t max_triangles) {
  static const std::set<std::string> checked = {"stl", "ply", "obj", "off", "gltf", "glb", "dae", "step", "stp"};
  if (!checked.count(ext)) return;
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(display + ": cannot read: " + std::strerror(errno));
  std::streamoff end = in.tellg();
  if (end < 0) throw InputError(display + ": cannot read: " + std::strerror(errno));
  const std::uint64_t size = static_cast<std::uint64_t>(end);
  if (ext == "stl") check_stl(in, size, display, max_triangles);
  else if (ext == "ply") check_ply(in, size, display, max_triangles);
  else if (ext == "obj") check_obj(in, size, display, max_triangles);
  else if (ext == "off") check_off(in, size, display, max_triangles);
  else if (ext == "gltf" || ext == "glb") check_gltf(in, size, display, max_triangles, ext == "glb");
  else if (ext == "dae") check_dae(in, size, display, max_triangles);
  else check_step(in, size, display);
}

}  // namespace asmplan
