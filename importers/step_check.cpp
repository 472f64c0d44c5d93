// Integrity scan of a STEP Part 21 file (see step_check.h): two passes over the text of the DATA
// sections, skipping strings ('..' with '' escapes) and comments (/* */): the first records every
// defined instance #N, the second checks every reference #M against them and reads PRODUCT names.
#include "importers/step_check.h"
#include "core/error.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>

namespace asmplan {
namespace {

constexpr std::size_t kKeepDangling = 10000;   // kept (and attributed to products) in file order

// Calls on_instance(id, type, line, begin, end) for every "#N = ..." instance of the DATA sections;
// [begin, end) is the instance's parameter text after the '=' up to its ';' (strings and comments
// included: the callback must skip them too, with skip_string / skip_comment).
template <class F>
void for_each_instance(const std::string& s, F on_instance) {
  const std::size_t n = s.size();
  std::size_t i = 0;
  long line = 1;
  bool in_data = false;
  auto skip_ws = [&](std::size_t& k) {
    while (k < n && std::isspace(static_cast<unsigned char>(s[k]))) { if (s[k] == '\n') ++line; ++k; }
  };
  while (i < n) {
    char c = s[i];
    if (c == '\n') { ++line; ++i; continue; }
    if (c == '/' && i + 1 < n && s[i + 1] == '*') {
      std::size_t e = s.find("*/", i + 2);
      e = e == std::string::npos ? n : e + 2;
      for (std::size_t k = i; k < e; ++k) line += s[k] == '\n';
      i = e;
      continue;
    }
    if (c == '\'') {
      std::size_t k = i + 1;
      while (k < n) {
        if (s[k] == '\'') { if (k + 1 < n && s[k + 1] == '\'') { k += 2; continue; } break; }
        line += s[k] == '\n';
        ++k;
      }
      i = k + 1;
      continue;
    }
    if (!in_data) {
      if (s.compare(i, 5, "DATA;") == 0 || (s.compare(i, 5, "DATA(") == 0)) { in_data = true; i += 5; continue; }
      ++i;
      continue;
    }
    if (s.compare(i, 7, "ENDSEC;") == 0) { in_data = false; i += 7; continue; }
    if (c != '#') { ++i; continue; }
    // An instance: #N = TYPE(...); or #N = (A(...)B(...));
    std::size_t k = i + 1;
    long id = 0;
    while (k < n && std::isdigit(static_cast<unsigned char>(s[k]))) id = id * 10 + (s[k++] - '0');
    long start_line = line;
    skip_ws(k);
    if (id == 0 || k >= n || s[k] != '=') { i = k; continue; }
    ++k;
    skip_ws(k);
    std::string type;
    if (k < n && s[k] == '(') type = "complex";
    while (k < n && (std::isalnum(static_cast<unsigned char>(s[k])) || s[k] == '_')) type.push_back(s[k++]);
    // The end of the instance: the first ';' outside strings and comments.
    std::size_t b = k, e = k;
    long l = line;
    while (e < n && s[e] != ';') {
      if (s[e] == '\n') ++l;
      if (s[e] == '\'') {
        ++e;
        while (e < n) {
          if (s[e] == '\'') { if (e + 1 < n && s[e + 1] == '\'') { e += 2; continue; } break; }
          l += s[e] == '\n';
          ++e;
        }
      } else if (s[e] == '/' && e + 1 < n && s[e + 1] == '*') {
        std::size_t z = s.find("*/", e + 2);
        z = z == std::string::npos ? n : z + 2;
        for (std::size_t q = e; q < z; ++q) l += s[q] == '\n';
        e = z;
        continue;
      }
      ++e;
    }
    on_instance(id, type, start_line, b, e);
    line = l;
    i = e + 1;
  }
}

// The references #M of the parameter text [b, e), outside strings and comments, in order.
template <class F>
void for_each_reference(const std::string& s, std::size_t b, std::size_t e, F on_ref) {
  for (std::size_t k = b; k < e; ++k) {
    char c = s[k];
    if (c == '\'') {
      for (++k; k < e; ++k)
        if (s[k] == '\'') { if (k + 1 < e && s[k + 1] == '\'') { ++k; continue; } break; }
      continue;
    }
    if (c == '/' && k + 1 < e && s[k + 1] == '*') {
      std::size_t z = s.find("*/", k + 2);
      k = z == std::string::npos ? e : z + 1;
      continue;
    }
    if (c != '#') continue;
    long id = 0;
    std::size_t q = k + 1;
    while (q < e && std::isdigit(static_cast<unsigned char>(s[q]))) id = id * 10 + (s[q++] - '0');
    if (q > k + 1) on_ref(id);
    k = q - 1;
  }
}

// The first two string arguments of PRODUCT('id','name',...).
void product_strings(const std::string& s, std::size_t b, std::size_t e, std::string& id, std::string& name) {
  std::string* out[2] = {&id, &name};
  int got = 0;
  for (std::size_t k = b; k < e && got < 2; ++k) {
    if (s[k] != '\'') continue;
    std::string v;
    for (++k; k < e; ++k) {
      if (s[k] == '\'') { if (k + 1 < e && s[k + 1] == '\'') { v.push_back('\''); ++k; continue; } break; }
      v.push_back(s[k]);
    }
    *out[got++] = v;
  }
}

// Which product's shape holds each dangling reference (only for damaged files: a third pass keeps the
// whole reference graph). From the holder up the reverse references to the representations that hold
// it; from a representation to the SHAPE_DEFINITION_REPRESENTATIONs using it (directly, or through a
// plain SHAPE_REPRESENTATION_RELATIONSHIP to another representation); then forward PDS -> PD -> PDF
// -> PRODUCT.
void attribute(const std::string& s, StepScan& r) {
  std::map<long, std::size_t> at;     // id -> index
  std::vector<std::string> type;
  std::vector<std::vector<long>> refs;
  for_each_instance(s, [&](long id, const std::string& t, long, std::size_t b, std::size_t e) {
    at[id] = type.size();
    type.push_back(t);
    refs.emplace_back();
    for_each_reference(s, b, e, [&](long ref) { refs.back().push_back(ref); });
  });
  std::vector<std::vector<std::size_t>> up(type.size());
  for (std::size_t i = 0; i < refs.size(); ++i)
    for (long ref : refs[i]) {
      auto it = at.find(ref);
      if (it != at.end()) up[it->second].push_back(i);
    }
  std::map<long, std::string> product_name;   // PRODUCT id -> name
  for (const auto& p : r.products) product_name[p.entity] = p.name.empty() ? p.id : p.name;
  std::map<std::size_t, long> index_to_id;
  for (const auto& [id, i] : at) index_to_id[i] = id;
  auto ends_with = [](const std::string& t, const char* suffix) {
    std::string x(suffix);
    return t.size() >= x.size() && t.compare(t.size() - x.size(), x.size(), x) == 0;
  };
  auto is_rep = [&](const std::string& t) {
    return ends_with(t, "REPRESENTATION") && t != "SHAPE_DEFINITION_REPRESENTATION" &&
           t != "CONTEXT_DEPENDENT_SHAPE_REPRESENTATION" && t != "PROPERTY_DEFINITION_REPRESENTATION";
  };
  // Forward along refs of the given type chain; the PRODUCT ids reached.
  auto follow = [&](std::size_t sdr, std::set<long>& products) {
    const char* chain[] = {"PRODUCT_DEFINITION_SHAPE", "PRODUCT_DEFINITION", "PRODUCT_DEFINITION_FORMATION", "PRODUCT"};
    std::vector<std::size_t> cur = {sdr};
    for (const char* want : chain) {
      std::vector<std::size_t> nxt;
      for (std::size_t c : cur)
        for (long ref : refs[c]) {
          auto it = at.find(ref);
          if (it == at.end()) continue;
          const std::string& t = type[it->second];
          if (t.rfind(want, 0) == 0 && (std::string(want) != "PRODUCT" || t == "PRODUCT")) nxt.push_back(it->second);
        }
      cur = nxt;
    }
    for (std::size_t c : cur) products.insert(index_to_id[c]);
  };
  std::set<long> all;
  for (auto& d : r.dangling) {
    auto h = at.find(d.entity);
    if (h == at.end()) continue;
    std::set<std::size_t> seen = {h->second}, reps;
    std::vector<std::size_t> stack = {h->second};
    while (!stack.empty()) {
      std::size_t c = stack.back();
      stack.pop_back();
      if (is_rep(type[c])) { reps.insert(c); continue; }
      for (std::size_t u : up[c])
        if (seen.insert(u).second) stack.push_back(u);
    }
    std::set<long> products;
    for (std::size_t rep : std::set<std::size_t>(reps)) {
      for (std::size_t u : up[rep]) {
        if (type[u] == "SHAPE_DEFINITION_REPRESENTATION") follow(u, products);
        if (type[u] == "SHAPE_REPRESENTATION_RELATIONSHIP")
          for (long ref : refs[u]) {
            auto it = at.find(ref);
            if (it == at.end() || it->second == rep) continue;
            for (std::size_t v : up[it->second])
              if (type[v] == "SHAPE_DEFINITION_REPRESENTATION") follow(v, products);
          }
      }
    }
    if (products.empty())   // the links are cut away too: the product written last before it
      for (const auto& p : r.products)
        if (p.line <= d.line) products = {p.entity};
    for (long p : products) {
      if (d.product.empty()) d.product = product_name[p];
      all.insert(p);
    }
  }
  for (const auto& p : r.products)
    if (all.count(p.entity)) r.damaged_products.push_back(product_name[p.entity]);
}

}  // namespace

StepScan scan_step_file(const std::string& path, const std::string& display) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(display + ": cannot open the file");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  StepScan r;
  std::vector<long> defined;   // sorted after the first pass
  for_each_instance(s, [&](long id, const std::string&, long, std::size_t, std::size_t) { defined.push_back(id); });
  r.instances = defined.size();
  std::sort(defined.begin(), defined.end());
  std::vector<long> referenced;
  std::vector<StepOrphan> shape_reps;   // candidates: every shape representation
  for_each_instance(s, [&](long id, const std::string& type, long line, std::size_t b, std::size_t e) {
    if (type.size() >= 20 && type.compare(type.size() - 20, 20, "SHAPE_REPRESENTATION") == 0 &&
        type != "CONTEXT_DEPENDENT_SHAPE_REPRESENTATION")
      shape_reps.push_back({id, type, line});
    for_each_reference(s, b, e, [&](long ref) {
      referenced.push_back(ref);
      if (std::binary_search(defined.begin(), defined.end(), ref)) return;
      ++r.dangling_count;
      if (r.dangling.size() < kKeepDangling) {
        StepDangling d;
        d.entity = id;
        d.type = type;
        d.line = line;
        d.missing = ref;
        r.dangling.push_back(d);
      }
    });
    if (type == "PRODUCT") {
      StepProduct p;
      p.entity = id;
      p.line = line;
      product_strings(s, b, e, p.id, p.name);
      r.products.push_back(std::move(p));
    } else if (type == "NEXT_ASSEMBLY_USAGE_OCCURRENCE") {
      StepOccurrence o;
      o.entity = id;
      product_strings(s, b, e, o.id, o.name);
      r.occurrences.push_back(std::move(o));
    }
  });
  std::sort(referenced.begin(), referenced.end());
  for (const auto& o : shape_reps)
    if (!std::binary_search(referenced.begin(), referenced.end(), o.entity)) r.orphans.push_back(o);
  if (r.dangling_count > 0) attribute(s, r);
  return r;
}

std::string describe(const StepOrphan& o) {
  return "#" + std::to_string(o.entity) + " (" + o.type + ", line " + std::to_string(o.line) +
         ") is geometry that no product uses (its product was cut away?)";
}

std::string describe(const StepDangling& d) {
  std::ostringstream ss;
  ss << "#" << d.entity << " (" << (d.type.empty() ? "?" : d.type) << ", line " << d.line
     << (d.product.empty() ? "" : ", in the shape of product \"" + d.product + "\"") << ") refers to #" << d.missing
     << ", which the file does not define";
  return ss.str();
}

}  // namespace asmplan
