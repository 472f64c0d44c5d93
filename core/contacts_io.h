// contacts.json (docs/contacts-json.md): the contact pairs and their patches (paper, 4.3) and the
// interferences of the contacts stage, written and read back with every value validated.
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/json_read.h"
#include <string>

namespace asmplan {

inline const char* kContactsFile = "contacts.json";

json to_json(const ContactSet& c);
// Validates, names the key path; part names must be parts of `a`.
ContactSet contacts_from_json(const json& j, const std::string& file, const Assembly& a);
// One interference as contacts.json and report.json write it: {"a", "b", "depth", "at"} (contacts.json
// adds "coincident": true when it is set).
json interference_to_json(const Interference& i);

}  // namespace asmplan
