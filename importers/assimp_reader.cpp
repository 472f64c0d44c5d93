// assimp reader: one body per mesh-bearing node (per mesh for multi-solid STL; per `o` object for OBJ),
// node transforms applied, instanced meshes expanded, triangles only. Units are left to the caller
// (assimp carries none).
#include "importers/readers.h"
#include "core/error.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

namespace asmplan {

std::string extension_of(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  if (!e.empty() && e[0] == '.') e = e.substr(1);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

bool is_step_extension(const std::string& ext) { return ext == "step" || ext == "stp"; }

bool is_supported_extension(const std::string& ext) {
  if (ext.empty()) return false;
  if (is_step_extension(ext)) return true;
  if (ext == "json" || ext == "txt" || ext == "md") return false;
  // assimp's list, asked once: "*.3ds;*.obj;..." (constructing an importer registers every loader).
  static const std::set<std::string> known = [] {
    Assimp::Importer imp;
    std::string list;
    imp.GetExtensionList(list);
    std::set<std::string> out;
    std::size_t pos = 0;
    while (pos < list.size()) {
      std::size_t end = list.find(';', pos);
      if (end == std::string::npos) end = list.size();
      std::string e = list.substr(pos, end - pos);
      if (e.rfind("*.", 0) == 0) e = e.substr(2);
      std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
      if (!e.empty()) out.insert(e);
      pos = end + 1;
    }
    return out;
  }();
  return known.count(ext) > 0;
}

namespace {

bool is_identity(const aiMatrix4x4& m) { return m.IsIdentity(); }

// Hash of a float position's bits; every input bit reaches the low (slot) bits, since mesh coordinates
// often have all-zero low mantissa bits.
inline std::uint64_t hash_of(const aiVector3D& p) {
  std::uint32_t bits[3];
  std::memcpy(bits, &p, sizeof bits);
  std::uint64_t h = ((std::uint64_t(bits[0]) << 32) | bits[1]) * 0x9E3779B97F4A7C15ULL ^ (bits[2] * 0xC2B2AE3D27D4EB4FULL);
  h ^= h >> 32;
  h *= 0xD6E8FEB86659FD93ULL;
  return h ^ (h >> 32);
}

// Appends the triangles of `am` placed by `xf`. Bitwise-identical positions (triangle soups: STL) are
// merged on the way, so the body holds each distinct point once; the tolerance weld comes later.
void append_mesh(const aiMesh* am, const aiMatrix4x4& xf, Mesh& out) {
  const unsigned nv = am->mNumVertices;
  // Open-addressing table of the float positions' bits; scratch buffers reused per thread.
  static thread_local std::vector<std::uint32_t> map, slot, first;  // first: input index of each distinct position
  map.resize(nv);
  std::size_t cap = 16;
  while (cap < 2 * std::size_t(nv)) cap <<= 1;
  slot.assign(cap, UINT32_MAX);
  first.clear();
  const std::uint32_t base = static_cast<std::uint32_t>(out.vertices.size());
  const bool identity = is_identity(xf);
  for (unsigned v = 0; v < nv; ++v) {
    const aiVector3D& p = am->mVertices[v];
    const std::uint64_t h = hash_of(p);
    std::size_t s = h & (cap - 1);
    for (;;) {
      std::uint32_t q = slot[s];
      if (q == UINT32_MAX) {
        slot[s] = static_cast<std::uint32_t>(first.size());
        map[v] = base + static_cast<std::uint32_t>(first.size());
        first.push_back(v);
        break;
      }
      if (std::memcmp(&am->mVertices[first[q]], &p, sizeof(aiVector3D)) == 0) {
        map[v] = base + q;
        break;
      }
      s = (s + 1) & (cap - 1);
    }
  }
  out.vertices.reserve(out.vertices.size() + first.size());
  for (std::uint32_t v : first) {
    aiVector3D p = identity ? am->mVertices[v] : xf * am->mVertices[v];
    out.vertices.emplace_back(p.x, p.y, p.z);
  }
  out.triangles.reserve(out.triangles.size() + am->mNumFaces);
  for (unsigned f = 0; f < am->mNumFaces; ++f) {
    const aiFace& face = am->mFaces[f];
    if (face.mNumIndices != 3) continue;  // points and lines (triangulation made the rest triangles)
    // assimp does not validate indices without aiProcess_ValidateDataStructure (found by fuzz_import_ply:
    // an ASCII PLY face naming vertex 40 of 16 was read out of bounds).
    for (int k = 0; k < 3; ++k)
      if (face.mIndices[k] >= nv)
        throw InputError("face " + std::to_string(f + 1) + " refers to vertex " + std::to_string(face.mIndices[k] + 1) +
                         " but the mesh has " + std::to_string(nv) + " vertices");
    out.triangles.push_back({map[face.mIndices[0]], map[face.mIndices[1]], map[face.mIndices[2]]});
  }
}

struct Walker {
  const aiScene* scene;
  bool per_mesh;  // multi-solid STL: every mesh is a body
  std::vector<Body>& out;

  const aiMesh* mesh(const aiNode* node, unsigned k) const {
    unsigned m = node->mMeshes[k];
    if (m >= scene->mNumMeshes || !scene->mMeshes[m])
      throw InputError("a node refers to mesh " + std::to_string(m) + " of " + std::to_string(scene->mNumMeshes));
    return scene->mMeshes[m];
  }

  void walk(const aiNode* node, const aiMatrix4x4& parent, const std::string& path) {
    aiMatrix4x4 xf = parent * node->mTransformation;
    std::string name = node->mName.C_Str();
    std::string here = path.empty() ? name : path + "/" + name;
    if (node->mNumMeshes > 0) {
      if (per_mesh && node->mNumMeshes > 1) {
        for (unsigned k = 0; k < node->mNumMeshes; ++k) {
          const aiMesh* am = mesh(node, k);
          Body b;
          b.name = am->mName.length ? am->mName.C_Str() : name;
          b.selector = b.name;
          append_mesh(am, xf, b.mesh);
          out.push_back(std::move(b));
        }
      } else {
        Body b;
        b.name = name;
        if (b.name.empty() || b.name[0] == '<') {  // assimp's placeholder root names: "<STL_BINARY>"
          const aiMesh* am = mesh(node, 0);
          b.name = am->mName.length ? am->mName.C_Str() : "";
        }
        b.selector = b.name;
        for (unsigned k = 0; k < node->mNumMeshes; ++k) append_mesh(mesh(node, k), xf, b.mesh);
        out.push_back(std::move(b));
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) walk(node->mChildren[c], xf, here);
  }
};

// OBJ names. assimp 5.2 maps every `g` group to an object of its own (a node under the root, in creation
// order) and keeps the `o` object it came under only as an empty node before it, so `o lid` / `g cube`
// gives a body "cube". The file's `o` and `g` statements are read again here, in order, and each node is
// matched to the next statement that names it: its owner is that `o` object, or the `o` in effect at
// that `g` (none before the first `o`). A node no statement names keeps its own name.
struct ObjStatement {
  bool object;        // `o` (else `g`)
  std::string name;   // the rest of the line, trimmed
  std::string first;  // its first word (assimp names an object by it)
};

// The statement on one line of an OBJ file, if it is an `o` or a `g` with a name.
void add_statement(const std::string& line, std::vector<ObjStatement>& out) {
  // assimp reads a statement only at the very start of a line ("  o a" is no object).
  if (line.size() < 3 || (line[0] != 'o' && line[0] != 'g') || (line[1] != ' ' && line[1] != '\t')) return;
  std::size_t b = line.find_first_not_of(" \t", 1), e = line.find_last_not_of(" \t\r");
  if (b == std::string::npos || e < b) return;
  ObjStatement st{line[0] == 'o', line.substr(b, e - b + 1), ""};
  st.first = st.name.substr(0, st.name.find_first_of(" \t"));
  out.push_back(std::move(st));
}

// The `o` and `g` statements of an OBJ file, in order. Other lines are skipped with memchr; a statement
// line longer than 4 KiB is no name assimp would make a node of, and is dropped (no memory for a
// hostile file without line breaks).
std::vector<ObjStatement> obj_statements(const std::string& path) {
  constexpr std::size_t kMaxLine = 4096;
  std::vector<ObjStatement> out;
  std::ifstream in(path, std::ios::binary);
  std::vector<char> buf(1 << 16);
  std::string line;                                  // the current `o` or `g` line
  bool at_start = true, keep = false, cut = false;   // keep: the line starts with 'o' or 'g'
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const char* p = buf.data();
    const char* end = p + in.gcount();
    while (p < end) {
      if (at_start) keep = *p == 'o' || *p == 'g';
      at_start = false;
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
      const char* stop = nl ? nl : end;
      if (keep && !cut) {
        const std::size_t n = static_cast<std::size_t>(stop - p);
        if (line.size() + n > kMaxLine) cut = true;
        else line.append(p, n);
      }
      if (!nl) break;
      if (keep && !cut) add_statement(line, out);
      line.clear();
      at_start = true;
      keep = cut = false;
      p = nl + 1;
    }
  }
  if (keep && !cut) add_statement(line, out);
  return out;
}

// For each child of the root: the name of the `o` object it belongs to, "" when none (see above).
std::vector<std::string> obj_owners(const std::string& path, const aiNode* root) {
  const std::vector<ObjStatement> st = obj_statements(path);
  std::vector<std::string> o_at(st.size());  // the `o` in effect at statement k
  for (std::size_t k = 0; k < st.size(); ++k) o_at[k] = st[k].object ? st[k].name : k ? o_at[k - 1] : "";
  std::vector<std::string> owner(root->mNumChildren);
  std::size_t next = 0;
  for (unsigned c = 0; c < root->mNumChildren; ++c) {
    const std::string n = root->mChildren[c]->mName.C_Str();
    for (std::size_t k = next; k < st.size(); ++k)
      if (st[k].object ? n == st[k].first || n == st[k].name : n == st[k].name) {
        owner[c] = o_at[k];
        next = k + 1;
        break;
      }
  }
  return owner;
}

// OBJ: one body per `o` object (its groups merged), or per group where no `o` is in effect; bodies with
// the same name are one body, in order of first appearance.
void obj_bodies(const aiScene* scene, const std::string& path, std::vector<Body>& out) {
  const aiNode* root = scene->mRootNode;
  Walker w{scene, false, out};
  bool flat = root->mNumMeshes == 0;   // what assimp's OBJ loader makes: objects under the root
  for (unsigned c = 0; c < root->mNumChildren && flat; ++c) flat = root->mChildren[c]->mNumChildren == 0;
  if (!flat) return w.walk(root, aiMatrix4x4(), "");
  const std::vector<std::string> owner = obj_owners(path, root);
  std::map<std::string, std::size_t> index;
  for (unsigned c = 0; c < root->mNumChildren; ++c) {
    const aiNode* node = root->mChildren[c];
    if (node->mNumMeshes == 0) continue;
    std::string name = owner[c].empty() ? node->mName.C_Str() : owner[c];
    auto [it, fresh] = index.emplace(name, out.size());
    if (fresh) {
      out.emplace_back();
      out.back().name = out.back().selector = name;
    }
    const aiMatrix4x4 xf = root->mTransformation * node->mTransformation;
    for (unsigned k = 0; k < node->mNumMeshes; ++k) append_mesh(w.mesh(node, k), xf, out[it->second].mesh);
  }
}

}  // namespace

FileBodies read_mesh_file(const std::string& path, const std::string& display, std::size_t max_triangles) {
  // PLY goes to CGAL's reader (ply_reader.cpp): assimp's hung and corrupted its heap on hostile headers.
  if (extension_of(path) == "ply") return read_ply_file(path, display, max_triangles);
  // One importer per thread, reused from file to file (ReadFile frees the previous scene).
  static thread_local Assimp::Importer imp;
  // No post-processing unless a mesh has polygons (then aiProcess_Triangulate): welding is ours, with a
  // length tolerance (assimp's JoinIdenticalVertices welds only within a few ULPs); points and lines
  // are skipped while copying.
  const aiScene* scene = imp.ReadFile(path, 0);
  // Faces are checked before any post-processing: assimp's own steps trust them (found by
  // fuzz_import_ply: a truncated ASCII PLY left empty faces, and aiProcess_Triangulate aborted on an
  // ai_assert inside Debian's assimp).
  if (scene)
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
      const aiMesh* am = scene->mMeshes[m];
      if (!am) throw InputError(display + ": mesh " + std::to_string(m + 1) + " is missing");
      for (unsigned f = 0; f < am->mNumFaces; ++f) {
        const aiFace& face = am->mFaces[f];
        if (face.mNumIndices == 0 || !face.mIndices)
          throw InputError(display + ": face " + std::to_string(f + 1) + " has no vertices (is the file truncated?)");
        for (unsigned k = 0; k < face.mNumIndices; ++k)
          if (face.mIndices[k] >= am->mNumVertices)
            throw InputError(display + ": face " + std::to_string(f + 1) + " refers to vertex " +
                             std::to_string(face.mIndices[k] + 1) + " but the mesh has " +
                             std::to_string(am->mNumVertices) + " vertices");
      }
    }
  if (scene) {
    bool polygons = false;
    for (unsigned m = 0; m < scene->mNumMeshes; ++m)
      polygons = polygons || (scene->mMeshes[m]->mPrimitiveTypes & aiPrimitiveType_POLYGON) ||
                 scene->mMeshes[m]->mPrimitiveTypes == 0;
    if (polygons) scene = imp.ApplyPostProcessing(aiProcess_Triangulate);
  }
  if (!scene || !scene->mRootNode) {
    std::string why = imp.GetErrorString();
    throw InputError(display + ": cannot read the mesh file: " + (why.empty() ? "unknown format or corrupt" : why));
  }
  std::uint64_t faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) faces += scene->mMeshes[m]->mNumFaces;
  if (max_triangles > 0 && faces > max_triangles) {
    imp.FreeScene();
    throw InputError(display + ": " + std::to_string(faces) + " faces, more than the limit of " + std::to_string(max_triangles) +
                     " triangles per part file (raise it with settings.max_triangles in product.json or asmplan-import "
                     "--max-triangles)");
  }
  FileBodies fb;
  std::string ext = extension_of(path);
  if (ext == "gltf" || ext == "glb") fb.file_units = "m";  // glTF 2.0: metres by specification
  if (ext == "obj") {
    obj_bodies(scene, path, fb.bodies);
  } else {
    Walker w{scene, ext == "stl", fb.bodies};
    w.walk(scene->mRootNode, aiMatrix4x4(), "");
  }
  imp.FreeScene();
  return fb;
}

}  // namespace asmplan
