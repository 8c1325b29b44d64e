#include <algorithm>
#include <cstdio>
#include <cstring>

#include "app/sim/sim_backend.hpp"
#include "tools/lab/lab.hpp"

namespace tandem::lab {
std::vector<Command>& commands() {
  static std::vector<Command> all;
  return all;
}
}  // namespace tandem::lab

int main(int argc, char** argv) {
  // eval's runtime row loads firmware configs of either backend (config/sim.yaml mostly).
  tandem::app::register_sim_backends();
  using tandem::lab::commands;
  auto& cmds = commands();
  std::sort(cmds.begin(), cmds.end(),
            [](const auto& a, const auto& b) { return std::strcmp(a.name, b.name) < 0; });
  const bool want_help = argc < 2 || std::strcmp(argv[1], "--help") == 0 ||
                         std::strcmp(argv[1], "-h") == 0;
  if (!want_help) {
    for (const auto& c : cmds) {
      if (std::strcmp(c.name, argv[1]) == 0) return c.run(argc - 1, argv + 1);
    }
    std::fprintf(stderr, "tandem-lab: unknown command '%s'\n", argv[1]);
  }
  std::fprintf(want_help ? stdout : stderr, "usage: tandem-lab <command> [options]\ncommands:\n");
  for (const auto& c : cmds) std::fprintf(want_help ? stdout : stderr, "  %-8s %s\n", c.name, c.summary);
  return want_help ? 0 : 2;
}
