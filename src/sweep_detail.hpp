// Internals shared by the sweep sources (not installed): streamed atomic files and the
// output writers that turn results.jsonl into the other files.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "boostdesign/sweep.hpp"
#include "io.hpp"

namespace boostdesign::sweep_detail {

// A file written in pieces into a temporary beside its final path (path.tmp.<pid>) and renamed
// into place by commit(): the streaming counterpart of io.hpp's AtomicFileSet, so that output
// size never has to fit in memory. The destructor removes an uncommitted temporary.
class StagedFile {
 public:
  explicit StagedFile(std::string path);
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile();
  void write(std::string_view text);
  void close();   // flush + fsync; the temporary can then be read back
  void commit();  // close if open, rename over the final path
  // Closes the file and hands the temporary to `set`, which commits it with the other outputs
  // (all or nothing) or removes it.
  void hand_over(AtomicFileSet& set);
  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return temp_; }

 private:
  std::string path_, temp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

// What the writers need besides the rows. A shard's outputs carry it in shard.json.
struct OutputMeta {
  std::string sweep;                 // sweep name
  std::string fingerprint;           // sweep_fingerprint()
  std::uint64_t sweep_points = 0;    // points of the whole sweep (all shards)
  std::vector<std::string> columns;  // result_columns()
  unsigned shard_index = 1;
  unsigned shard_count = 1;
  bool sharded = false;  // run with --shard (also 1/1): write shard.json so that merge accepts it
  bool validated = false;
};

inline constexpr const char* kResultsJsonl = "results.jsonl";
inline constexpr const char* kResultsCsv = "results.csv";
inline constexpr const char* kSummary = "summary.json";
inline constexpr const char* kJunit = "junit.xml";
inline constexpr const char* kShard = "shard.json";

// Reads the finished rows back from `jsonl` (closed, not committed) and writes results.csv,
// junit.xml, summary.json (and shard.json for a shard) in out_dir, then commits every file.
SweepOutcome finalize_outputs(const OutputMeta& meta, StagedFile& jsonl, const std::string& out_dir);

// "out_dir/name".
std::string output_path(const std::string& out_dir, const char* name);

}  // namespace boostdesign::sweep_detail
