// Fastener detection by name (paper, 8.4): the tokens of a part name, its fastener word and the head
// type it implies.
#include "constraints/constraints.h"

#include <cctype>
#include <set>

namespace asmplan::constraints {

namespace {

const std::vector<std::string>& fastener_words() {
  static const std::vector<std::string> w = {"screw", "setscrew", "capscrew", "woodscrew", "bolt", "nut",
                                             "locknut", "hexnut", "wingnut", "washer", "rivet", "pin",
                                             "dowel", "stud", "clip", "circlip", "fastener", "shcs", "bhcs",
                                             "fhcs"};
  return w;
}

}  // namespace

std::vector<std::string> name_tokens(const std::string& name) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] { if (!cur.empty()) out.push_back(cur); cur.clear(); };
  for (std::size_t i = 0; i < name.size(); ++i) {
    unsigned char c = static_cast<unsigned char>(name[i]);
    if (!std::isalnum(c)) { flush(); continue; }
    if (!cur.empty()) {
      unsigned char p = static_cast<unsigned char>(name[i - 1]);
      bool boundary = (std::isdigit(c) != 0) != (std::isdigit(p) != 0) ||
                      (std::isupper(c) && std::islower(p)) ||
                      (std::isupper(c) && std::isupper(p) && i + 1 < name.size() &&
                       std::islower(static_cast<unsigned char>(name[i + 1])));
      if (boundary) flush();
    }
    cur += static_cast<char>(std::tolower(c));
  }
  flush();
  return out;
}

std::string fastener_word(const std::string& name) {
  const auto& words = fastener_words();
  for (const auto& t : name_tokens(name)) {
    for (const auto& w : words) {
      if (t == w) return w;
      if (t.size() == w.size() + 1 && t.back() == 's' && t.compare(0, w.size(), w) == 0) return w;
      if (w == "nut" && t == "nuts") return w;
    }
  }
  return "";
}

std::string head_hint(const std::string& name) {
  std::set<std::string> t;
  for (auto& x : name_tokens(name)) t.insert(x);
  auto has = [&](const char* w) { return t.count(w) > 0; };
  if (has("torx")) return "torx";
  if (has("phillips")) return "phillips";
  if (has("pozidriv") || has("pz")) return "pozidriv";
  if (has("slotted")) return "slotted";
  if (has("socket") || has("allen") || has("shcs") || has("bhcs") || has("fhcs")) return "hex_socket";
  std::string w = fastener_word(name);
  if (w == "nut" || w == "locknut" || w == "hexnut" || w == "wingnut") return "hex";
  if (w == "washer") return "washer";
  if (w == "rivet") return "rivet";
  if (w == "pin") return "pin";
  if (w == "dowel") return "dowel";
  if (w == "clip" || w == "circlip") return "clip";
  if (w == "stud") return "plain";
  if (has("hex") && (w == "bolt" || w == "screw")) return "hex";
  return "";
}

}  // namespace asmplan::constraints
