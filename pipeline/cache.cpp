// Content hashing and the stage cache of `asmplan run` (see cache.h).
#include "pipeline/cache.h"
#include "core/error.h"
#include "core/io.h"

#include <xxhash.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

namespace fs = std::filesystem;

namespace asmplan {

namespace {
std::string hex(XXH128_hash_t h) {
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return buf;
}
}  // namespace

std::string hash_string(const std::string& data) { return hex(XXH3_128bits(data.data(), data.size())); }

std::string hash_file(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path + ": cannot read: " + std::strerror(errno));
  std::unique_ptr<XXH3_state_t, XXH_errorcode (*)(XXH3_state_t*)> st(XXH3_createState(), &XXH3_freeState);
  XXH3_128bits_reset(st.get());
  std::vector<char> buf(1 << 20);
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0) XXH3_128bits_update(st.get(), buf.data(), n);
  if (std::ferror(f.get())) throw InputError(path + ": read error: " + std::strerror(errno));
  return hex(XXH3_128bits_digest(st.get()));
}

KeyBuilder& KeyBuilder::add(const std::string& name, const std::string& value) {
  items_.emplace_back(name, value);
  return *this;
}

KeyBuilder& KeyBuilder::add_file(const std::string& name, const std::string& path) {
  std::error_code ec;
  return add(name, fs::is_regular_file(path, ec) ? hash_file(path) : std::string("missing"));
}

KeyBuilder& KeyBuilder::add_tree(const std::string& name, const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
  if (ec) throw InputError(dir + ": cannot list: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw InputError(dir + ": cannot list: " + ec.message());
    std::string leaf = it->path().filename().string();
    if (!leaf.empty() && leaf[0] == '.') {
      if (it->is_directory(ec)) it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file(ec)) files.push_back(fs::relative(it->path(), dir).generic_string());
  }
  std::sort(files.begin(), files.end());
  add(name + "/", std::to_string(files.size()));
  for (const auto& f : files) add(name + "/" + f, hash_file((fs::path(dir) / f).string()));
  return *this;
}

std::string KeyBuilder::key() const {
  std::string all;
  for (const auto& [n, v] : items_) {
    all += std::to_string(n.size()) + ":" + n + "=" + std::to_string(v.size()) + ":" + v + "\n";
  }
  return hash_string(all);
}

Cache read_cache(const std::string& out_dir) {
  Cache c;
  std::string path = (fs::path(out_dir) / kCacheFile).string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return c;
  try {
    json j = read_json_file(path);
    if (j.value("format", "") != "asmplan-cache" || j.value("version", 0) != 1) return c;
    for (const auto& [name, e] : j.at("stages").items()) {
      CacheEntry ce;
      ce.key = e.at("key").get<std::string>();
      ce.exit_code = e.value("exit", 0);
      for (const auto& [p, h] : e.at("outputs").items()) ce.outputs[p] = h.get<std::string>();
      c.stages[name] = ce;
    }
  } catch (const std::exception&) {
    return Cache{};   // a damaged cache only costs a rerun
  }
  return c;
}

void write_cache(const std::string& out_dir, const Cache& c) {
  json stages = json::object();
  for (const auto& [name, e] : c.stages) stages[name] = {{"key", e.key}, {"exit", e.exit_code}, {"outputs", e.outputs}};
  write_json_file((fs::path(out_dir) / kCacheFile).string(),
                  {{"format", "asmplan-cache"}, {"version", 1}, {"stages", stages}});
}

std::map<std::string, std::string> hash_outputs(const std::string& out_dir, const std::vector<std::string>& paths) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  for (const auto& p : paths) {
    fs::path full = fs::path(out_dir) / p;
    out[p] = fs::is_regular_file(full, ec) ? hash_file(full.string()) : std::string("missing");
  }
  return out;
}

bool cache_hit(const CacheEntry* entry, const std::string& key, const std::string& out_dir) {
  if (!entry || entry->key != key) return false;
  std::vector<std::string> paths;
  for (const auto& [p, h] : entry->outputs) paths.push_back(p);
  return hash_outputs(out_dir, paths) == entry->outputs;
}

}  // namespace asmplan
