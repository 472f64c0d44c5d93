// Stage caching for `asmplan run`: a stage is skipped when the content hashes of its inputs, the settings
// that affect it and its own executable are unchanged, and its outputs are still the ones it wrote.
// Hashes are XXH3-128 (libxxhash) of file contents, printed as 32 hex digits.
#pragma once
#include <nlohmann/json.hpp>
#include <map>
#include <string>
#include <vector>

namespace asmplan {

// XXH3-128 of a file's contents (streamed); throws InputError naming the path if it cannot be read.
std::string hash_file(const std::string& path);
std::string hash_string(const std::string& data);

// Builds a stage's cache key from named items, in the order they are added. Each item contributes its
// name and its value, so "a"+"bc" and "ab"+"c" differ.
class KeyBuilder {
 public:
  KeyBuilder& add(const std::string& name, const std::string& value);
  KeyBuilder& add_file(const std::string& name, const std::string& path);        // content hash
  // Every regular file below `dir` (recursively, sorted by relative path): its relative path and content.
  // Hidden entries (a name starting with '.') are skipped.
  KeyBuilder& add_tree(const std::string& name, const std::string& dir);
  std::string key() const;                  // hash of everything added
  const std::vector<std::pair<std::string, std::string>>& items() const { return items_; }

 private:
  std::vector<std::pair<std::string, std::string>> items_;   // (name, value or content hash)
};

// What the cache remembers of one stage's last successful (or infeasible) run.
struct CacheEntry {
  std::string key;
  int exit_code = 0;                                  // 0, or 3 for an infeasible plan
  std::map<std::string, std::string> outputs;         // output path relative to OUT -> content hash
};

// OUT/.asmplan-cache.json: {"format": "asmplan-cache", "version": 1, "stages": {NAME: {"key", "exit",
// "outputs": {path: hash}}}}. A missing or unreadable cache is an empty one (everything reruns).
struct Cache {
  std::map<std::string, CacheEntry> stages;
};

Cache read_cache(const std::string& out_dir);
void write_cache(const std::string& out_dir, const Cache& c);   // atomic
inline const char* kCacheFile = ".asmplan-cache.json";

// Hashes of the output files `paths` (relative to out_dir); a missing file hashes as "missing".
std::map<std::string, std::string> hash_outputs(const std::string& out_dir, const std::vector<std::string>& paths);

// True when `entry` can stand for a run with key `key`: same key and every recorded output still present
// with the recorded content.
bool cache_hit(const CacheEntry* entry, const std::string& key, const std::string& out_dir);

}  // namespace asmplan
