# The tool library (paper, 8.2): parametric tool families as data, expanded into concrete tools; links only
# core, so that asmplan-import checks product.json's tool names without the constraints stage.
asmplan_stage(tools)
# The tool library is data (tool-library.json), embedded at build time (generated/tools/tool_library_data.h).
asmplan_embed_json(asmplan_tools tool-library.json tool_library_data.h.in)
