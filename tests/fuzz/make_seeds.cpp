// Writes the binary seed of the model-file fuzzer (a serialised reference model) to argv[1].
#include <cstdio>

#include "estimator/reference_model.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: tandem-fuzz-seeds OUT.tdm\n");
    return 2;
  }
  const std::string e = tandem::est::write_reference_model(argv[1], tandem::est::ReferenceOptions{});
  if (!e.empty()) {
    std::fprintf(stderr, "tandem-fuzz-seeds: %s\n", e.c_str());
    return 1;
  }
  return 0;
}
