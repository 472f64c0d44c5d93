# The tool library (paper, 8.2): parametric tool families as data, expanded into concrete tools; links only
# core, so that asmplan-import checks product.json's tool names without the constraints stage.
asmplan_stage(tools)

# The tool library is data (tool-library.json), embedded at build time so that the installed executables
# need no source tree: the JSON becomes a raw string literal in a generated header.
set(tool_library_json ${CMAKE_CURRENT_SOURCE_DIR}/tool-library.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${tool_library_json})
file(READ ${tool_library_json} ASMPLAN_TOOL_LIBRARY_JSON)
string(FIND "${ASMPLAN_TOOL_LIBRARY_JSON}" ")asmplantools" delimiter_at)
if(NOT delimiter_at EQUAL -1)
  message(FATAL_ERROR "tool-library.json must not contain the raw-string delimiter )asmplantools")
endif()
configure_file(tool_library_data.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tools/tool_library_data.h @ONLY)
target_include_directories(asmplan_tools PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
