# Generators of the sample products (checked in under samples/<name>/) and of large synthetic products.
add_executable(asmplan-make-samples make_samples.cpp)
target_link_libraries(asmplan-make-samples PRIVATE nlohmann_json::nlohmann_json)
add_executable(asmplan-make-fastener-samples make_fastener_samples.cpp)
target_link_libraries(asmplan-make-fastener-samples PRIVATE nlohmann_json::nlohmann_json)
add_executable(asmplan-make-motion-samples make_motion_samples.cpp)   # rotations and two-leg paths (issue 12)
target_link_libraries(asmplan-make-motion-samples PRIVATE nlohmann_json::nlohmann_json)
add_executable(asmplan-generate-product generate_product.cpp)
target_link_libraries(asmplan-generate-product PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11)
if(TARGET asmplan_importers)
  add_executable(asmplan-import-bench import_bench.cpp)
  target_link_libraries(asmplan-import-bench PRIVATE asmplan_importers CLI11::CLI11)
endif()
add_executable(asmplan-make-cad-samples make_cad_samples.cpp)   # chamfers, fillets, mismatched facets
target_link_libraries(asmplan-make-cad-samples PRIVATE nlohmann_json::nlohmann_json)
# Curved benchmark products (bench/run-curved): units of tiles, tubes and pins; a pump-like product.
add_executable(asmplan-generate-curved EXCLUDE_FROM_ALL generate_curved.cpp)
target_link_libraries(asmplan-generate-curved PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11)
add_executable(asmplan-generate-pump EXCLUDE_FROM_ALL generate_pump.cpp)
target_link_libraries(asmplan-generate-pump PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11)
add_executable(asmplan-make-stability-samples make_stability_samples.cpp)   # bridge, pedestal, staircase, ball
target_link_libraries(asmplan-make-stability-samples PRIVATE nlohmann_json::nlohmann_json)
add_executable(asmplan-make-dfa-samples make_dfa_samples.cpp)   # slider-lid and its variants (issue 25: DFA questions)
target_link_libraries(asmplan-make-dfa-samples PRIVATE nlohmann_json::nlohmann_json)
