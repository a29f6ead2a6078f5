#include "bake/dilate.h"

#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "bake/baker.h"

namespace nm::bake {

namespace {

void averageVector(Image& image, int x, int y, const int* nx, const int* ny, int count) {
    if (image.empty()) return;
    float sum[3] = {0.0f, 0.0f, 0.0f};
    for (int k = 0; k < count; ++k)
        for (int c = 0; c < 3; ++c) sum[c] += image.at(nx[k], ny[k])[c];
    const float len = std::sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
    float* out = image.at(x, y);
    const float* first = image.at(nx[0], ny[0]);
    for (int c = 0; c < 3; ++c) out[c] = len > 1e-12f ? sum[c] / len : first[c];
}

void averageScalar(Image& image, int x, int y, const int* nx, const int* ny, int count) {
    if (image.empty()) return;
    float sum = 0.0f;
    for (int k = 0; k < count; ++k) sum += *image.at(nx[k], ny[k]);
    *image.at(x, y) = sum / static_cast<float>(count);
}

}  // namespace

std::uint64_t dilate(Maps& maps, int passes) {
    const int w = maps.width, h = maps.height;
    std::uint64_t filled = 0;
    std::vector<std::uint8_t> before;
    for (int pass = 0; pass < passes; ++pass) {
        before = maps.coverage;
        std::vector<std::uint32_t> rowFilled(static_cast<std::size_t>(h), 0);
        tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
            for (int y = rows.begin(); y != rows.end(); ++y) {
                for (int x = 0; x < w; ++x) {
                    if (before[static_cast<std::size_t>(y) * w + x]) continue;
                    int nx[8], ny[8], count = 0;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            const int sx = x + dx, sy = y + dy;
                            if ((dx || dy) && sx >= 0 && sy >= 0 && sx < w && sy < h &&
                                before[static_cast<std::size_t>(sy) * w + sx]) {
                                nx[count] = sx;
                                ny[count] = sy;
                                ++count;
                            }
                        }
                    if (count == 0) continue;
                    averageVector(maps.normals, x, y, nx, ny, count);
                    averageVector(maps.bentNormals, x, y, nx, ny, count);
                    averageScalar(maps.occlusion, x, y, nx, ny, count);
                    averageScalar(maps.displacement, x, y, nx, ny, count);
                    maps.coverage[static_cast<std::size_t>(y) * w + x] = 2;
                    ++rowFilled[static_cast<std::size_t>(y)];
                }
            }
        });
        std::uint64_t thisPass = 0;
        for (std::uint32_t n : rowFilled) thisPass += n;
        if (thisPass == 0) break;
        filled += thisPass;
    }
    return filled;
}

}  // namespace nm::bake
