#pragma once
// Tiny `--key value` / `--flag` parser shared by the data subcommands of tandem-lab (synth,
// eval). Unknown options, missing values and malformed numbers are errors; the caller prints
// error() with its usage text and exits 2.
#include <cstdint>
#include <string>
#include <vector>

namespace tandem::data {

class Args {
 public:
  // argv[0] is the subcommand name. `flags` take no value; `options` take one.
  Args(int argc, char** argv, const std::vector<std::string>& options,
       const std::vector<std::string>& flags);
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  bool help() const { return help_; }

  bool has(const std::string& name) const;
  std::string text(const std::string& name, const std::string& fallback = "") const;
  // Sets error() (and returns `fallback`) when present but not an integer in [lo, hi].
  std::int64_t integer(const std::string& name, std::int64_t fallback, std::int64_t lo, std::int64_t hi);
  double number(const std::string& name, double fallback, double lo, double hi);
  // Sets error() when a required option is absent.
  void require(const std::string& name);

 private:
  std::vector<std::pair<std::string, std::string>> given_;
  std::string error_;
  bool help_ = false;
};

}  // namespace tandem::data
