#pragma once
// BVH (Biovision hierarchy) motion files, read only as far as the importer needs: the root
// joint's translation per frame and the frame time. The skeleton is parsed completely so that
// every frame line can be checked against the total channel count. Every problem throws
// DataError "<file>:<line>: <what was found>, expected <what>".
#include <cstddef>
#include <string>
#include <vector>

#include "tools/data/dataset.hpp"

namespace tandem::data {

struct BvhRootMotion {
  std::string root_name;                 // e.g. "Hips"
  double frame_time_s = 0;               // the file's `Frame Time:`
  std::size_t channels = 0;              // all joints' channels: the fields of one frame line
  std::vector<Vec3> position;            // root Xposition, Yposition, Zposition (file units, file axes)
  std::vector<std::size_t> line;         // line number of each frame
};

// Rejects: no HIERARCHY/ROOT, unbalanced braces, bad CHANNELS, a root without all three
// position channels, no MOTION, missing or malformed `Frames:` / `Frame Time:`, a frame line
// with the wrong field count or a non-numeric value, fewer or more frames than `Frames:` says.
BvhRootMotion read_bvh_root(const std::string& path);

}  // namespace tandem::data
