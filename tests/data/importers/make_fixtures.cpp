// One-off generator of the multi-format fixtures in tests/data/importers/formats/ (checked in):
// a 10 mm cube mesh instanced by two nodes, "left" at the origin and "right" turned 90 degrees about Z
// and moved by (20, 0, 0), written through assimp's exporters in every format it can write that the
// importer reads back; plus OFF and ASCII STL written by hand. Build and run from the repository top:
//   g++ -O1 -std=c++17 tests/data/importers/make_fixtures.cpp -lassimp -o /tmp/make_fixtures
//   /tmp/make_fixtures tests/data/importers/formats
#include <assimp/Exporter.hpp>
#include <assimp/scene.h>
#include <cstdio>
#include <string>

static const float kV[8][3] = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0},
                                {0, 0, 10}, {10, 0, 10}, {10, 10, 10}, {0, 10, 10}};
static const unsigned kF[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                                   {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};

int main(int argc, char** argv) {
  if (argc != 2) return 64;
  std::string dir = argv[1];
  aiScene* s = new aiScene;
  s->mRootNode = new aiNode("root");
  s->mMaterials = new aiMaterial*[1]{new aiMaterial};
  s->mNumMaterials = 1;
  aiMesh* m = new aiMesh;
  m->mName = "cube";
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mNumVertices = 8;
  m->mVertices = new aiVector3D[8];
  for (int i = 0; i < 8; ++i) m->mVertices[i] = aiVector3D(kV[i][0], kV[i][1], kV[i][2]);
  m->mNumFaces = 12;
  m->mFaces = new aiFace[12];
  for (int f = 0; f < 12; ++f) {
    m->mFaces[f].mNumIndices = 3;
    m->mFaces[f].mIndices = new unsigned[3]{kF[f][0], kF[f][1], kF[f][2]};
  }
  s->mMeshes = new aiMesh*[1]{m};
  s->mNumMeshes = 1;
  aiNode* left = new aiNode("left");
  aiNode* right = new aiNode("right");
  for (aiNode* n : {left, right}) {
    n->mNumMeshes = 1;
    n->mMeshes = new unsigned[1]{0};
    n->mParent = s->mRootNode;
  }
  // right: rotate 90 degrees about Z, then translate by (20, 0, 0).
  right->mTransformation = aiMatrix4x4(0, -1, 0, 20, 1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1);
  s->mRootNode->mNumChildren = 2;
  s->mRootNode->mChildren = new aiNode*[2]{left, right};
  Assimp::Exporter ex;
  const char* formats[][2] = {{"obj", "cubes.obj"}, {"collada", "cubes.dae"}, {"gltf2", "cubes.gltf"},
                              {"glb2", "cubes.glb"}, {"3mf", "cubes.3mf"}, {"ply", "cubes.ply"},
                              {"stlb", "cubes_binary.stl"}};
  for (auto& f : formats) {
    std::string path = dir + "/" + f[1];
    if (ex.Export(s, f[0], path) != AI_SUCCESS) std::fprintf(stderr, "%s: %s\n", f[0], ex.GetErrorString());
    else std::printf("wrote %s\n", path.c_str());
  }
  // OFF and ASCII STL: one cube each, by hand.
  FILE* off = std::fopen((dir + "/cube.off").c_str(), "w");
  std::fprintf(off, "OFF\n8 12 0\n");
  for (auto& v : kV) std::fprintf(off, "%g %g %g\n", v[0], v[1], v[2]);
  for (auto& f : kF) std::fprintf(off, "3 %u %u %u\n", f[0], f[1], f[2]);
  std::fclose(off);
  FILE* stl = std::fopen((dir + "/cube_ascii.stl").c_str(), "w");
  std::fprintf(stl, "solid cube\n");
  for (auto& f : kF) {
    std::fprintf(stl, "  facet normal 0 0 0\n    outer loop\n");
    for (unsigned i : f) std::fprintf(stl, "      vertex %g %g %g\n", kV[i][0], kV[i][1], kV[i][2]);
    std::fprintf(stl, "    endloop\n  endfacet\n");
  }
  std::fprintf(stl, "endsolid cube\n");
  std::fclose(stl);
  return 0;
}
