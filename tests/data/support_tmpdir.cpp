#include "data/support_tmpdir.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

namespace tandem::data::testing {
namespace {

// Every directory handed out is removed when the test binary exits: without this each run of
// the data tests left one directory per test in /tmp (2500 of them on this machine).
struct Cleanup {
  std::vector<std::filesystem::path> dirs;
  ~Cleanup() {
    std::error_code ec;
    for (const auto& d : dirs) std::filesystem::remove_all(d, ec);
  }
};
Cleanup& cleanup() {
  static Cleanup c;
  return c;
}

}  // namespace

std::string fresh_dir(const std::string& tag) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tandem-data-" + tag + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  cleanup().dirs.push_back(dir);
  return dir.string();
}

void write_text(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

}  // namespace tandem::data::testing
