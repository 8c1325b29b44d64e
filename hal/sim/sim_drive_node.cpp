#include "hal/sim/sim_drive_node.hpp"

namespace tandem::sim {

void SimDriveNode::advance_to(std::int64_t now_ns) {
  hal::CanFrame f;
  while (endpoint_.receive(f)) {
    // Frames are stamped with their arrival time; never step the drive backwards.
    const std::int64_t t = f.stamp_ns > last_ns_ ? f.stamp_ns : last_ns_;
    drive_.advance_to(t);
    drive_.on_frame(f, t);
    last_ns_ = t;
  }
  drive_.advance_to(now_ns);
  last_ns_ = now_ns;
}

}  // namespace tandem::sim
