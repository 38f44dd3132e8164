// File output that never leaves a half-written file behind (temp file + rename).
#pragma once

#include <string>
#include <vector>

namespace boostdesign {

// Writes contents to path atomically: a temporary file in the same directory, flushed,
// then renamed over path. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::string& path, const std::string& contents);

// A group of files committed together: every file is staged as a temporary first and only
// renamed into place once all of them were written, so a failure leaves no new output.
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
  void commit();  // renames every staged file into place

 private:
  std::vector<std::pair<std::string, std::string>> staged_;  // (temp path, final path)
};

// Reads a whole file; throws std::runtime_error naming the path when it cannot.
std::string read_file(const std::string& path);

// mkdir -p; throws std::runtime_error naming the path on failure.
void make_directories(const std::string& path);

}  // namespace boostdesign
