// A per-process scratch folder for the fuzz targets that read files (tmpfs when there is one,
// so that a file per input costs microseconds).
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <string>

namespace boostdesign::fuzz {

inline bool make_dir(const std::string& path) { return ::mkdir(path.c_str(), 0700) == 0 || errno == EEXIST; }

inline const std::string& scratch_dir() {
  static const std::string dir = [] {
    struct stat st {};
    const std::string root = ::stat("/dev/shm", &st) == 0 && S_ISDIR(st.st_mode) ? "/dev/shm" : "/tmp";
    std::string d = root + "/boostdesign_fuzz." + std::to_string(::getpid());
    make_dir(d);
    return d;
  }();
  return dir;
}

inline void write(const std::string& path, const void* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) __builtin_trap();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) __builtin_trap();
  std::fclose(f);
}

}  // namespace boostdesign::fuzz
