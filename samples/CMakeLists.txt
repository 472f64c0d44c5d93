# Generators of the sample products (checked in under samples/<name>/) and of large synthetic products.
add_executable(asmplan-make-samples make_samples.cpp)
target_link_libraries(asmplan-make-samples PRIVATE nlohmann_json::nlohmann_json)
