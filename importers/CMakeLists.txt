find_package(assimp REQUIRED)
find_package(OpenCASCADE REQUIRED)
find_package(CGAL REQUIRED)   # CGAL::IO::read_PLY (ply_reader.cpp)
# The manifest schema is embedded into the library, so the binary does not depend on the source tree.
set(schema_file ${CMAKE_SOURCE_DIR}/docs/product.schema.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${schema_file})
file(READ ${schema_file} ASMPLAN_SCHEMA)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/importers/product_schema.inc
     CONTENT "R\"ASMPLANSCHEMA(@ASMPLAN_SCHEMA@)ASMPLANSCHEMA\"\n" @ONLY)
# asmplan-import also links the tool library (tools/, core only): product.json's tool names are checked on
# import (importers/manifest.h ToolNames); the importer library itself stays without it.
asmplan_stage(importers DEPS assimp::assimp CGAL::CGAL TKXDESTEP TKSTEP TKXCAF TKLCAF TKMesh TKBRep TKTopAlgo TKernel TKMath TKG3d TKGeomBase TKCAF TKXSBase
              EXE_DEPS asmplan_tools)
if(TARGET asmplan_importers)
  target_include_directories(asmplan_importers SYSTEM PUBLIC ${OpenCASCADE_INCLUDE_DIR})
  target_include_directories(asmplan_importers PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
endif()
