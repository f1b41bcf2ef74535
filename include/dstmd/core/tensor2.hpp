// A 2D tensor, components in row-major order.
#pragma once

namespace dstmd {

/// Tensor components in the order xx, xy, yx, yy.
struct Tensor2 {
  double xx = 0, xy = 0, yx = 0, yy = 0;
};

}  // namespace dstmd
