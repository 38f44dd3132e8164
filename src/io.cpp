#include "io.hpp"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <sys/stat.h>
#include <unistd.h>

namespace boostdesign {
namespace fs = std::filesystem;

namespace {

std::string backup_path_for(const std::string& path) { return path + ".bak." + std::to_string(::getpid()); }

[[noreturn]] void fail(const std::string& path, int err) {
  throw OutputError("cannot write " + path + ": " + std::strerror(err));
}

void write_temp(const std::string& tmp, const std::string& contents, const std::string& final_path) {
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail(final_path, errno);
  const bool ok = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const int err = errno;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    fail(final_path, ok ? errno : err);
  }
}

// True when `name` is `base` + ".tmp." or ".bak." + the pid of a process that has gone.
bool is_stale_temporary(const std::string& name, const std::string& base) {
  for (const char* tag : {".tmp.", ".bak."}) {
    const std::string prefix = base + tag;
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return false;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    if (pid == ::getpid()) return false;
    return ::kill(pid, 0) != 0 && errno == ESRCH;
  }
  return false;
}

}  // namespace

std::string temp_path_for(const std::string& path) {
  // The pid keeps concurrent processes writing the same directory from clobbering each other.
  return path + ".tmp." + std::to_string(::getpid());
}

void remove_stale_temporaries(const std::string& path) {
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string base = p.filename().string();
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!is_stale_temporary(name, base)) continue;
    std::error_code rm;
    // A backup of a dead process is the old file of an interrupted commit: the new file is
    // already in place (commit renames the backup back before it gives up), so it can go.
    fs::remove(it->path(), rm);
  }
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  AtomicFileSet set;
  set.stage(path, contents);
  set.commit();
}

AtomicFileSet::~AtomicFileSet() {
  for (const auto& [tmp, path] : staged_) std::remove(tmp.c_str());
}

void AtomicFileSet::stage(const std::string& path, const std::string& contents) {
  remove_stale_temporaries(path);
  const std::string tmp = temp_path_for(path);
  write_temp(tmp, contents, path);
  staged_.emplace_back(tmp, path);
}

std::string AtomicFileSet::stage_path(const std::string& path) {
  remove_stale_temporaries(path);
  const std::string tmp = temp_path_for(path);
  staged_.emplace_back(tmp, path);
  return tmp;
}

void AtomicFileSet::adopt(const std::string& temp_path, const std::string& path) {
  staged_.emplace_back(temp_path, path);
}

// All or nothing, by rename with backups and restore on failure. A rename(2) over an existing
// file is atomic, but a set of them is not; so:
//   1. Check every target first: an existing target that is not a regular file (a directory,
//      a device) fails here, before anything has moved.
//   2. Hard-link every existing target to target.bak.<pid>: the old file stays in place and
//      visible, and the backup costs no copy.
//   3. Rename each temporary over its target. If rename i fails, undo 0..i-1: the backup goes
//      back over the target (atomic), or the new file is removed when there was no old one.
//   4. Remove the backups.
// The alternative, staging in a temporary directory and swapping directories, would replace
// the whole output directory, i.e. also delete files that other commands put there (a
// `simulate` CSV next to a `synth` design), and it cannot be atomic either without
// renameat2(RENAME_EXCHANGE). Between steps 3 and 4 a kill -9 can leave a mix, for the few
// microseconds of a handful of renames; the backups then hold the old files, and the next run
// removes them (remove_stale_temporaries).
void AtomicFileSet::commit() {
  struct Entry {
    std::string tmp, path, backup;
    bool had_old = false, renamed = false;
  };
  std::vector<Entry> entries;
  for (const auto& [tmp, path] : staged_) {
    Entry e{tmp, path, backup_path_for(path)};
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0) {
      if (!S_ISREG(st.st_mode)) throw OutputError("cannot write " + path + ": exists and is not a regular file");
      e.had_old = true;
    } else if (errno != ENOENT) {
      fail(path, errno);
    }
    entries.push_back(e);
  }
  auto drop_backups = [&] {
    for (const Entry& e : entries)
      if (e.had_old) std::remove(e.backup.c_str());
  };
  for (const Entry& e : entries) {
    if (!e.had_old) continue;
    std::remove(e.backup.c_str());
    if (::link(e.path.c_str(), e.backup.c_str()) != 0) {
      std::error_code ec;  // a file system without hard links: copy instead
      if (!fs::copy_file(e.path, e.backup, fs::copy_options::overwrite_existing, ec)) {
        const int err = errno;
        drop_backups();
        fail(e.path, ec ? ec.value() : err);
      }
    }
  }
  for (Entry& e : entries) {
    if (std::rename(e.tmp.c_str(), e.path.c_str()) == 0) {
      e.renamed = true;
      continue;
    }
    const int err = errno;
    for (const Entry& done : entries) {
      if (!done.renamed) continue;
      if (done.had_old)
        std::rename(done.backup.c_str(), done.path.c_str());
      else
        std::remove(done.path.c_str());
    }
    drop_backups();
    fail(e.path, err);  // the destructor removes the temporaries not renamed
  }
  drop_backups();
  staged_.clear();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void make_directories(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (!ec && !fs::is_directory(path, ec)) ec = std::make_error_code(std::errc::not_a_directory);
  if (ec) throw OutputError("cannot create directory " + path + ": " + ec.message());
}

}  // namespace boostdesign
