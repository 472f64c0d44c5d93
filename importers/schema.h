// A validator of the JSON Schema (draft 2020-12) subset that docs/product.schema.json uses: type
// (one or a list), properties, required, additionalProperties (false or a schema), items, enum,
// minimum, maximum, exclusiveMinimum, exclusiveMaximum, minItems, maxItems, minLength, pattern.
// Any other keyword in a schema is rejected, so the schema cannot silently ask for more.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace asmplan {

// Throws InputError "FILE: KEY.PATH: expected TYPE, got VALUE" (or the violated keyword) at the first
// violation, in document order. `where` is the key path of `doc` ("$" at the top).
void validate_json_schema(const nlohmann::json& schema, const nlohmann::json& doc, const std::string& file,
                          const std::string& where = "$");

}  // namespace asmplan
