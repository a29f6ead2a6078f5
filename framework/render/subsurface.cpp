#include "render/subsurface.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "render/renderer.h"

namespace nm::render {

namespace {
constexpr int kVertexRow = 1024;
}

SubsurfaceTransfer::SubsurfaceTransfer(Renderer& renderer, const Mesh& mesh, const SubsurfaceOptions& settings)
    : settings_(settings), vertexCount_(mesh.positions.size()) {
    if (settings.layoutSize < 4 || settings.layoutSize > 1024)
        throw Error(fmt::format("subsurface: layout size {} out of range (4..1024)", settings.layoutSize));
    if (!(settings.meanFreePath > 0.0f)) throw Error("subsurface: the mean free path must be positive");
    const std::set<std::string> positions{"POSITIONS"};
    renderer.setEffect("subsurface-layout", &positions);
    const int n = settings.layoutSize;
    const Image layout = renderer.renderToTarget(Camera{}, Lighting{}, n, n);
    auto covered = [&](int x, int y) { return x >= 0 && y >= 0 && x < n && y < n && layout.at(x, y)[3] > 0.5f; };
    auto position = [&](int x, int y) { return glm::vec3(layout.at(x, y)[0], layout.at(x, y)[1], layout.at(x, y)[2]); };
    std::vector<glm::vec3> samplePositions;
    std::vector<float> areas;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            if (!covered(x, y)) continue;
            // Area from the neighbours' positions (one-sided where a neighbour is outside the chart).
            const glm::vec3 p = position(x, y);
            glm::vec3 dx(0.0f), dy(0.0f);
            if (covered(x + 1, y)) dx = position(x + 1, y) - p;
            else if (covered(x - 1, y)) dx = p - position(x - 1, y);
            if (covered(x, y + 1)) dy = position(x, y + 1) - p;
            else if (covered(x, y - 1)) dy = p - position(x, y - 1);
            const float area = glm::length(glm::cross(dx, dy));
            if (!(area > 0.0f)) continue;
            samples_.push_back(static_cast<std::size_t>(y) * n + x);
            samplePositions.push_back(p);
            areas.push_back(area);
        }
    if (samples_.empty()) throw Error("subsurface: the mesh's uv layout covers no texel");
    const std::size_t k = samples_.size();
    weights_.assign(vertexCount_ * k, 0.0f);
    const float l = settings.meanFreePath;
    const float norm = 1.0f / (2.0f * std::numbers::pi_v<float> * l * l);
    tbb::parallel_for(std::size_t(0), vertexCount_, [&](std::size_t v) {
        float* row = weights_.data() + v * k;
        double sum = 0.0;
        for (std::size_t j = 0; j < k; ++j) {
            const float r = glm::length(mesh.positions[v] - samplePositions[j]);
            row[j] = norm * std::exp(-r / l) * areas[j];
            sum += row[j];
        }
        // Normalised, so uniform light scatters to exactly albedo * light (and a vertex far from
        // every sample, whose weights underflow, gets none rather than NaN).
        const float scale = sum > 1e-30 ? static_cast<float>(1.0 / sum) : 0.0f;
        for (std::size_t j = 0; j < k; ++j) row[j] *= scale;
    });
}

Image SubsurfaceTransfer::gather(const Image& light) const {
    const int n = settings_.layoutSize;
    if (light.width != n || light.height != n || light.channels < 3)
        throw Error("subsurface: the light layout does not match the transfer table's layout size");
    const std::size_t k = samples_.size();
    std::vector<float> entering(k);
    for (std::size_t j = 0; j < k; ++j) entering[j] = light.pixels[samples_[j] * light.channels];  // white light: R = G = B
    const int width = static_cast<int>(std::min<std::size_t>(vertexCount_, kVertexRow));
    const int height = static_cast<int>((vertexCount_ + kVertexRow - 1) / kVertexRow);
    Image out(width, height, 3, 0.0f);
    tbb::parallel_for(std::size_t(0), vertexCount_, [&](std::size_t v) {
        const float* row = weights_.data() + v * k;
        double sum = 0.0;
        for (std::size_t j = 0; j < k; ++j) sum += row[j] * entering[j];
        float* texel = out.pixels.data() + v * 3;
        for (int c = 0; c < 3; ++c) texel[c] = std::clamp(static_cast<float>(sum) * settings_.albedo[c], 0.0f, 1.0f);
    });
    return out;
}

void prepareSubsurface(Renderer& renderer, const SubsurfaceTransfer& transfer, const Camera& camera,
                       const Lighting& lighting) {
    const std::set<std::string> none;
    renderer.setEffect("subsurface-layout", &none);
    const int n = transfer.settings().layoutSize;
    renderer.setTexture("subsurface-vertex-light", transfer.gather(renderer.renderToTarget(camera, lighting, n, n)));
    renderer.setEffect("subsurface");
}

}  // namespace nm::render
