#pragma once
// A fresh directory per test (tests of one folder may run in parallel under ctest -j).
#include <string>

namespace tandem::data::testing {
std::string fresh_dir(const std::string& tag);
void write_text(const std::string& path, const std::string& text);
}  // namespace tandem::data::testing
