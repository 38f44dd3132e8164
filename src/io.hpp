// File output that never leaves a half-written file or a mixed output set behind.
#pragma once

#include <string>
#include <vector>

#include "boostdesign/errors.hpp"

namespace boostdesign {

// The temporary beside `path` that this process stages it in: path.tmp.<pid>.
std::string temp_path_for(const std::string& path);

// Removes path.tmp.<pid> and path.bak.<pid> left by processes that no longer run (a kill -9,
// a power cut): temporaries of a live process (a concurrent run) are left alone. Called by
// every staging below, so the next run over the same output set cleans up.
void remove_stale_temporaries(const std::string& path);

// Writes contents to path atomically: a temporary file in the same directory, flushed,
// then renamed over path. Throws OutputError naming the path on failure.
void write_file_atomic(const std::string& path, const std::string& contents);

// A group of files committed together, all or nothing: every file is staged as a temporary
// first, and commit() puts the whole set in place or, on any failure, leaves the earlier set
// exactly as it was (see commit() in io.cpp for the protocol and why).
class AtomicFileSet {
 public:
  AtomicFileSet() = default;
  AtomicFileSet(const AtomicFileSet&) = delete;
  AtomicFileSet& operator=(const AtomicFileSet&) = delete;
  ~AtomicFileSet();  // removes staged temporaries that were not committed
  void stage(const std::string& path, const std::string& contents);
  // For large outputs that are streamed: registers path and returns the temporary file to
  // write (the caller opens, writes and closes it before commit()).
  std::string stage_path(const std::string& path);
  // Takes over a temporary written by someone else (the sweep's streamed files): the set
  // renames it on commit() and removes it otherwise.
  void adopt(const std::string& temp_path, const std::string& path);
  void commit();  // puts every staged file in place, or none (throws OutputError)

 private:
  std::vector<std::pair<std::string, std::string>> staged_;  // (temp path, final path)
};

// Reads a whole file; throws std::runtime_error naming the path when it cannot.
std::string read_file(const std::string& path);

// mkdir -p; throws OutputError naming the path on failure (also when it exists as a file).
void make_directories(const std::string& path);

}  // namespace boostdesign
