#include "boostdesign/io.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

namespace boostdesign {
namespace {

std::string temp_path_for(const std::string& path) {
  // The pid keeps concurrent processes writing the same directory from clobbering each other.
  return path + ".tmp." + std::to_string(::getpid());
}

void write_temp(const std::string& tmp, const std::string& contents, const std::string& final_path) {
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + final_path + ": " + std::strerror(errno));
  const bool ok = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + final_path + ": " + std::strerror(errno));
  }
}

void rename_into_place(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + why);
  }
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& contents) {
  const std::string tmp = temp_path_for(path);
  write_temp(tmp, contents, path);
  rename_into_place(tmp, path);
}

AtomicFileSet::~AtomicFileSet() {
  for (const auto& [tmp, path] : staged_) std::remove(tmp.c_str());
}

void AtomicFileSet::stage(const std::string& path, const std::string& contents) {
  const std::string tmp = temp_path_for(path);
  write_temp(tmp, contents, path);
  staged_.emplace_back(tmp, path);
}

std::string AtomicFileSet::stage_path(const std::string& path) {
  const std::string tmp = temp_path_for(path);
  staged_.emplace_back(tmp, path);
  return tmp;
}

void AtomicFileSet::commit() {
  for (const auto& [tmp, path] : staged_) rename_into_place(tmp, path);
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
  std::filesystem::create_directories(path, ec);
  if (ec) throw std::runtime_error("cannot create directory " + path + ": " + ec.message());
}

}  // namespace boostdesign
