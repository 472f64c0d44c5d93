// assimp reader: one body per mesh-bearing node (per mesh for multi-solid STL), node transforms applied,
// instanced meshes expanded, triangles only. Units are left to the caller (assimp carries none).
#include "importers/readers.h"
#include "core/error.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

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
  Assimp::Importer imp;
  return imp.IsExtensionSupported("." + ext);
}

namespace {

void append_mesh(const aiMesh* am, const aiMatrix4x4& xf, Mesh& out) {
  std::uint32_t base = static_cast<std::uint32_t>(out.vertices.size());
  out.vertices.reserve(out.vertices.size() + am->mNumVertices);
  for (unsigned v = 0; v < am->mNumVertices; ++v) {
    aiVector3D p = xf * am->mVertices[v];
    out.vertices.emplace_back(p.x, p.y, p.z);
  }
  out.triangles.reserve(out.triangles.size() + am->mNumFaces);
  for (unsigned f = 0; f < am->mNumFaces; ++f) {
    const aiFace& face = am->mFaces[f];
    if (face.mNumIndices != 3) continue;  // points and lines (triangulation made the rest triangles)
    out.triangles.push_back({base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
  }
}

struct Walker {
  const aiScene* scene;
  bool per_mesh;  // multi-solid STL: every mesh is a body
  std::vector<Body>& out;

  void walk(const aiNode* node, const aiMatrix4x4& parent, const std::string& path) {
    aiMatrix4x4 xf = parent * node->mTransformation;
    std::string name = node->mName.C_Str();
    std::string here = path.empty() ? name : path + "/" + name;
    if (node->mNumMeshes > 0) {
      if (per_mesh && node->mNumMeshes > 1) {
        for (unsigned k = 0; k < node->mNumMeshes; ++k) {
          const aiMesh* am = scene->mMeshes[node->mMeshes[k]];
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
          const aiMesh* am = scene->mMeshes[node->mMeshes[0]];
          b.name = am->mName.length ? am->mName.C_Str() : "";
        }
        b.selector = b.name;
        for (unsigned k = 0; k < node->mNumMeshes; ++k) append_mesh(scene->mMeshes[node->mMeshes[k]], xf, b.mesh);
        out.push_back(std::move(b));
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) walk(node->mChildren[c], xf, here);
  }
};

}  // namespace

FileBodies read_mesh_file(const std::string& path, const std::string& display) {
  Assimp::Importer imp;
  // Keep lines and points out of the scene; no other post-processing: welding is ours (with a length
  // tolerance), and assimp's JoinIdenticalVertices welds only within a few ULPs.
  imp.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = imp.ReadFile(path, aiProcess_Triangulate | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode) {
    std::string why = imp.GetErrorString();
    throw InputError(display + ": cannot read the mesh file: " + (why.empty() ? "unknown format or corrupt" : why));
  }
  FileBodies fb;
  std::string ext = extension_of(path);
  if (ext == "gltf" || ext == "glb") fb.file_units = "m";  // glTF 2.0: metres by specification
  Walker w{scene, ext == "stl", fb.bodies};
  w.walk(scene->mRootNode, aiMatrix4x4(), "");
  return fb;
}

}  // namespace asmplan
