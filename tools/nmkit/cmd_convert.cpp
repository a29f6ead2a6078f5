// nmkit convert: mesh format conversion by extension (.nmf, .obj, .ply, .gltf, .glb). Writing OBJ adds ATI-style `vx`
// tangent frames (as ATI's converter did) unless --no-tangents.
#include <cstdio>
#include <string>

#include "command.h"
#include "core/args.h"
#include "core/error.h"
#include "core/path_util.h"
#include "geometry/mikktspace_tangents.h"
#include "geometry/normals.h"
#include "geometry/tangent_frames.h"
#include "io/mesh_io.h"

static int run(int argc, char** argv) {
    std::string input, output;
    bool noTangents = false;
    std::string tangents = "nmkit";
    nm::ArgParser args(argv[0],
                       "Converts a mesh between formats chosen by extension (.nmf, .obj, .ply, .gltf, .glb). Missing normals are\n"
                       "computed (area-weighted, smooth). An .obj output gets 'vx' tangent frames (normal,\n"
                       "binormal, tangent) computed from the uvs, or kept when the input already has them; a\n"
                       "mesh without uvs is written with plain 'vn' normals. NMF keeps no tangent frames.\n"
                       "The output is written only when the conversion succeeds.");
    args.positional("IN", "input mesh (.nmf, .obj, .ply, .gltf, .glb)", &input)
        .positional("OUT", "output mesh (.nmf, .obj, .ply, .gltf, .glb)", &output)
        .flag("--no-tangents", "write OBJ with 'vn' normals and no 'vx' frames", &noTangents)
        .option("--tangents", "nmkit|mikktspace",
                "how frames are computed: nmkit (ATI-style, per welded vertex; default) or mikktspace\n"
                "                           (glTF / Blender / Unity convention); recomputes frames the input has",
                [&](const std::string& v) {
                    if (v != "nmkit" && v != "mikktspace")
                        throw nm::Error("--tangents: expected nmkit or mikktspace, got '" + v + "'");
                    tangents = v;
                });
    if (!args.parse(argc, argv)) return 0;

    nm::Mesh mesh = nm::readMesh(input);
    if (!mesh.hasNormals()) {
        nm::computeSmoothNormals(mesh);
        std::fprintf(stderr, "%s: no normals; computed smooth normals\n", input.c_str());
    }
    const bool objOut = nm::lowerExtension(output) == ".obj";
    if (!objOut || noTangents) {
        mesh.tangents.clear();
        mesh.bitangents.clear();
    } else if (!mesh.hasTangentFrames() || tangents == "mikktspace") {
        if (!mesh.hasUvs())
            std::fprintf(stderr, "%s: no uvs, so no tangent frames; writing 'vn' normals only\n", input.c_str());
        else if (tangents == "mikktspace")
            nm::computeMikkTSpaceTangents(mesh);
        else
            nm::computeTangentFrames(mesh);
    }
    nm::writeMesh(output, mesh);
    std::printf("%s -> %s: %zu vertices, %zu triangles%s\n", input.c_str(), output.c_str(), mesh.vertexCount(),
                mesh.triangleCount(), mesh.hasTangentFrames() ? ", with tangent frames" : "");
    return 0;
}

NMKIT_COMMAND("convert", "convert meshes between formats (OBJ gets vx tangent frames)", run);
