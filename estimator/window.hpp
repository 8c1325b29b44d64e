#pragma once
#include <array>
#include <cstring>

#include "estimator/types.hpp"

namespace tandem::est {

// The last kWindow samples, oldest first. Every sample is stored twice (at slot s and s +
// kWindow) so that the whole window is always one contiguous run of kInputs floats in the
// network's input order (position * kChannels + channel): a forward pass reads it in place
// instead of unrolling the ring every tick. Costs 3.6 KB; push stays O(kChannels).
class Window {
 public:
  void reset() {
    head_ = 0;
    count_ = 0;
  }

  void push(const Sample& x) {
    std::memcpy(&buf_[static_cast<std::size_t>(head_) * kChannels], x.data(), sizeof(Sample));
    std::memcpy(&buf_[static_cast<std::size_t>(head_ + kWindow) * kChannels], x.data(),
                sizeof(Sample));
    head_ = head_ + 1 == kWindow ? 0 : head_ + 1;
    if (count_ < kWindow) ++count_;
  }

  // Samples pushed since reset(), saturating at kWindow.
  int count() const { return count_; }
  bool full() const { return count_ == kWindow; }

  // Position 0 is the oldest sample of a full window, kWindow-1 the newest. Before the window
  // is full, positions below kWindow - count() hold stale or zero data.
  const float* at(int position) const {
    return &buf_[static_cast<std::size_t>(head_ + position) * kChannels];
  }
  const float* newest() const { return at(kWindow - 1); }
  // kInputs contiguous floats, position-major: the network's input layout.
  const float* data() const { return at(0); }

 private:
  std::array<float, 2 * kInputs> buf_{};
  int head_ = 0;  // slot of the oldest sample (= where the next push writes)
  int count_ = 0;
};

}  // namespace tandem::est
