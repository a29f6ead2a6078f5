#include "core/image.h"

#include <cmath>

namespace nm {

unsigned quantize(float v, PixelFormat format) {
    const float scale = format == PixelFormat::UInt16 ? 65535.0f : 255.0f;
    if (!(v > 0.0f)) return 0;  // also maps NaN to 0
    if (v >= 1.0f) return static_cast<unsigned>(scale);
    return static_cast<unsigned>(std::lround(v * scale));
}

}  // namespace nm
