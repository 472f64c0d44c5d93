// The mesh store (see mesh_store.h): written in one buffer and one atomic write; read with every count
// checked against the bytes the file holds before anything is allocated, and every index and vertex checked.
#include "core/mesh_store.h"
#include "core/error.h"
#include "core/files.h"

#include <cstdint>
#include <cstring>

namespace asmplan {

namespace {
constexpr char kMagic[8] = {'A', 'S', 'M', 'P', 'L', 'A', 'N', 'M'};
template <class T>
void put(std::string& s, const T& v) { s.append(reinterpret_cast<const char*>(&v), sizeof v); }
}  // namespace

void write_mesh_store(const std::string& path, const std::vector<Mesh>& meshes) {
  std::size_t bytes = 16;
  for (const auto& m : meshes) bytes += 8 + 24 * m.vertices.size() + 12 * m.triangles.size();
  std::string s;
  s.reserve(bytes);
  s.append(kMagic, 8);
  put<std::uint32_t>(s, 1);
  put<std::uint32_t>(s, static_cast<std::uint32_t>(meshes.size()));
  for (const auto& m : meshes) {
    put<std::uint32_t>(s, static_cast<std::uint32_t>(m.vertices.size()));
    put<std::uint32_t>(s, static_cast<std::uint32_t>(m.triangles.size()));
    s.append(reinterpret_cast<const char*>(m.vertices.data()), 24 * m.vertices.size());
    s.append(reinterpret_cast<const char*>(m.triangles.data()), 12 * m.triangles.size());
  }
  write_file_atomic(path, s);
}

std::vector<Mesh> read_mesh_store(const std::string& path) { return parse_mesh_store(read_file(path), path); }

std::vector<Mesh> parse_mesh_store(const std::string& s, const std::string& path) {
  std::size_t pos = 0;
  auto take = [&](void* dst, std::size_t n) {
    if (pos + n > s.size()) throw InputError(path + ": mesh store is truncated at byte " + std::to_string(pos));
    if (n == 0) return;   // an empty part: dst may be null, which memcpy must not get (found by fuzz_meshstore)
    std::memcpy(dst, s.data() + pos, n);
    pos += n;
  };
  char magic[8];
  take(magic, 8);
  if (std::memcmp(magic, kMagic, 8) != 0) throw InputError(path + ": not an asmplan mesh store (bad magic)");
  std::uint32_t version = 0, count = 0;
  take(&version, 4);
  take(&count, 4);
  if (version != 1) throw InputError(path + ": mesh store version " + std::to_string(version) + " is not supported");
  // Every part takes at least 8 bytes (its two counts): a count the file cannot hold is refused before
  // anything is allocated for it.
  if (8ull * count > s.size() - pos)
    throw InputError(path + ": mesh store is truncated: it says " + std::to_string(count) + " parts but holds " +
                     std::to_string(s.size()) + " bytes");
  std::vector<Mesh> meshes(count);
  for (std::uint32_t k = 0; k < count; ++k) {
    std::uint32_t nv = 0, nt = 0;
    take(&nv, 4);
    take(&nt, 4);
    if (pos + 24ull * nv + 12ull * nt > s.size())
      throw InputError(path + ": mesh store is truncated in part " + std::to_string(k));
    meshes[k].vertices.resize(nv);
    meshes[k].triangles.resize(nt);
    take(meshes[k].vertices.data(), 24ull * nv);
    take(meshes[k].triangles.data(), 12ull * nt);
    for (const auto& t : meshes[k].triangles)
      for (auto i : t)
        if (i >= nv) throw InputError(path + ": part " + std::to_string(k) + ": triangle index out of range");
    for (const auto& v : meshes[k].vertices)
      if (!v.allFinite()) throw InputError(path + ": part " + std::to_string(k) + ": non-finite vertex");
  }
  if (pos != s.size()) throw InputError(path + ": trailing bytes after the last mesh");
  return meshes;
}

std::vector<Mesh> read_mesh_store(const std::string& path, const Assembly& a) {
  auto meshes = read_mesh_store(path);
  if (meshes.size() != a.parts.size())
    throw InputError(path + ": holds " + std::to_string(meshes.size()) + " meshes but assembly.json has " +
                     std::to_string(a.parts.size()) + " parts");
  for (std::size_t k = 0; k < meshes.size(); ++k)
    if (meshes[k].vertices.size() != a.parts[k].vertices || meshes[k].triangles.size() != a.parts[k].triangles)
      throw InputError(path + ": part \"" + a.parts[k].name + "\" has " + std::to_string(meshes[k].triangles.size()) +
                       " triangles in the store but " + std::to_string(a.parts[k].triangles) + " in assembly.json");
  return meshes;
}

}  // namespace asmplan
