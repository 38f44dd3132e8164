// Shard merging: the first line of the input is a shard's shard.json, the rest its
// results.jsonl; merge_shards either writes the merged set or throws (exit 2 in the CLI).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "boostdesign/sweep.hpp"
#include "fuzz_scratch.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace bd = boostdesign;
  static const std::string shard = bd::fuzz::scratch_dir() + "/shard";
  static const std::string out = bd::fuzz::scratch_dir() + "/merged";
  static const bool made = bd::fuzz::make_dir(shard) && bd::fuzz::make_dir(out);
  (void)made;
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t nl = text.find('\n');
  const std::string manifest = text.substr(0, nl);
  const std::string rows = nl == std::string::npos ? std::string() : text.substr(nl + 1);
  bd::fuzz::write(shard + "/shard.json", manifest.data(), manifest.size());
  bd::fuzz::write(shard + "/results.jsonl", rows.data(), rows.size());
  try {
    bd::merge_shards({shard}, out);
  } catch (const std::runtime_error&) {  // ConfigError and merge's own errors
  }
  return 0;
}
