// tandem-lab fk: the URDF hand frame for given joint angles, so our kinematics can be checked
// against other tools (KDL, pinocchio, a ROS tf echo) from the outside.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "model/baxter_kinematics.hpp"
#include "tools/lab/lab.hpp"

namespace tandem::lab {
namespace {

constexpr const char* kUsage =
    "usage: tandem-lab fk --arm left|right q1 q2 q3 q4 q5 q6 q7\n"
    "  joint angles in rad, order s0 s1 e0 e1 w0 w1 w2; prints the pose of the URDF\n"
    "  left_hand/right_hand link in the URDF base frame as JSON.\n";

int usage_error(const char* what) {
  std::fprintf(stderr, "tandem-lab fk: %s\n%s", what, kUsage);
  return 2;
}

bool parse_angle(const char* s, double& out) {
  errno = 0;
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0' && errno == 0 && std::isfinite(out);
}

int run_fk(int argc, char** argv) {
  if (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (argc < 3 || std::strcmp(argv[1], "--arm") != 0) return usage_error("expected --arm first");
  model::Arm arm;
  if (std::strcmp(argv[2], "left") == 0) {
    arm = model::Arm::left;
  } else if (std::strcmp(argv[2], "right") == 0) {
    arm = model::Arm::right;
  } else {
    std::fprintf(stderr, "tandem-lab fk: --arm must be 'left' or 'right', got '%s'\n", argv[2]);
    return 2;
  }
  if (argc != 3 + model::kArmJoints) {
    std::fprintf(stderr, "tandem-lab fk: expected 7 joint angles, got %d\n%s", argc - 3, kUsage);
    return 2;
  }
  model::JointVector q;
  for (int i = 0; i < model::kArmJoints; ++i) {
    if (!parse_angle(argv[3 + i], q(i))) {
      std::fprintf(stderr, "tandem-lab fk: joint %d: '%s' is not a finite number (rad)\n", i + 1,
                   argv[3 + i]);
      return 2;
    }
  }
  const model::ArmPose p = model::hand_pose(arm, q);
  // 17 significant digits round-trip a double exactly.
  std::printf("{\"position_m\": [%.17g, %.17g, %.17g], \"rotation\": [", p.position_m.x(),
              p.position_m.y(), p.position_m.z());
  for (int r = 0; r < 3; ++r) {
    std::printf("%s[%.17g, %.17g, %.17g]", r == 0 ? "" : ", ", p.rotation(r, 0), p.rotation(r, 1),
                p.rotation(r, 2));
  }
  std::printf("]}\n");
  return 0;
}

const Registrar kRegistrar{Command{"fk", "Baxter hand pose (URDF base frame) for 7 joint angles", run_fk}};

}  // namespace
}  // namespace tandem::lab
