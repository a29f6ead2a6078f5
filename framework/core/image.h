#pragma once
// The image every module passes around: float pixels, row 0 at the top, channels interleaved. Reading
// and writing files is io/image.h's; this header has no I/O so that bake, geometry, gl and render need
// only core.
#include <cstddef>
#include <vector>

namespace nm {

struct Image {
    int width = 0;
    int height = 0;
    int channels = 0;
    std::vector<float> pixels;

    Image() = default;
    Image(int w, int h, int c, float fill = 0.0f)
        : width(w), height(h), channels(c), pixels(static_cast<std::size_t>(w) * h * c, fill) {}

    float* at(int x, int y) { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels; }
    const float* at(int x, int y) const { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels; }
    bool empty() const { return pixels.empty(); }
};

enum class PixelFormat { UInt8, UInt16, Float32 };

// The integer value an 8- or 16-bit file stores for v, exactly as writeImage does it.
unsigned quantize(float v, PixelFormat format);

}  // namespace nm
