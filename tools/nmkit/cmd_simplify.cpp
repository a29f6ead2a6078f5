// nmkit simplify HIGH -o LOW --triangles N | --ratio R
#include <cstdio>

#include "command.h"
#include "core/args.h"
#include "core/error.h"
#include "geometry/simplify.h"
#include "io/mesh_io.h"

namespace {

int run(int argc, char** argv) {
    std::string input, output;
    nm::SimplifyOptions options;
    bool haveTriangles = false, haveRatio = false, unlockBorders = false;
    nm::ArgParser args(argv[0], "Reduce a mesh to a triangle budget (welds positions, keeps borders, smooth normals).");
    args.positional("HIGH", "input mesh", &input)
        .option("-o", "LOW", "output mesh (required)", [&](const std::string& v) { output = v; })
        .option("--triangles", "N", "target triangle count",
                [&](const std::string& v) {
                    options.targetTriangles = static_cast<std::size_t>(nm::parseInt("--triangles", v, 1, 1 << 30));
                    haveTriangles = true;
                })
        .option("--ratio", "R", "target fraction of the input triangles, in (0, 1]",
                [&](const std::string& v) {
                    options.targetRatio = nm::parseFloat("--ratio", v);
                    if (!(options.targetRatio > 0.0f && options.targetRatio <= 1.0f))
                        throw nm::Error("--ratio: expected a number in (0, 1], got '" + v + "'");
                    haveRatio = true;
                })
        .flag("--free-borders", "let open boundaries move too", &unlockBorders);
    if (!args.parse(argc, argv)) return 0;
    if (output.empty()) throw nm::Error(std::string(argv[0]) + ": missing -o LOW (see --help)");
    if (haveTriangles == haveRatio) throw nm::Error(std::string(argv[0]) + ": give exactly one of --triangles or --ratio");
    options.lockBorders = !unlockBorders;

    nm::Mesh high = nm::readMesh(input);
    nm::SimplifyResult r = nm::simplify(high, options);
    nm::writeMesh(output, r.mesh);
    std::printf("%zu -> %zu triangles, %zu vertices; geometric error %.3g (%.4f%% of the object's extent)\n",
                r.inputTriangles, r.mesh.triangleCount(), r.mesh.vertexCount(), r.absoluteError,
                100.0 * r.relativeError);
    return 0;
}

}  // namespace

NMKIT_COMMAND("simplify", "reduce a mesh to a triangle budget (meshoptimizer)", run);
