// Writes the seed corpora for the fuzz targets: small meshes and images made with nmkit's own writers,
// hand-written edge cases, and small slices of the shared test data (never committed).
//   make_seeds OUT_DIR [SHARED_DATA_DIR]  ->  OUT_DIR/{nmf,obj,ply,gltf,image}/...
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "io/nmf.h"
#include "io/obj.h"
#include "support.h"

namespace fs = std::filesystem;

namespace {

std::vector<char> readBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const fs::path& p, const void* data, std::size_t size) {
    std::ofstream(p, std::ios::binary).write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
}

void writeText(const fs::path& p, const std::string& text) { writeBytes(p, text.data(), text.size()); }

// A unit cube, 8 corners x 3 faces each = 24 vertices, with normals and per-face uvs (one face mirrored).
nm::Mesh cube() {
    nm::Mesh m;
    const glm::vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int axis = 0; axis < 3; ++axis)
        for (float side : {-1.0f, 1.0f}) {
            const glm::vec3 n = side * axes[axis];
            const glm::vec3 u = axes[(axis + 1) % 3], v = axes[(axis + 2) % 3];
            const auto base = static_cast<std::uint32_t>(m.positions.size());
            const glm::vec2 uvs[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
            const float su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
            for (int c = 0; c < 4; ++c) {
                m.positions.push_back(0.5f * (n + su[c] * u + sv[c] * v));
                m.normals.push_back(n);
                m.uvs.push_back(axis == 2 && side > 0 ? glm::vec2(1.0f - uvs[c].x, uvs[c].y) : uvs[c]);
            }
            const bool flip = side < 0;
            const std::uint32_t q[6] = {0, 1, 2, 0, 2, 3};
            for (int i = 0; i < 6; ++i) m.indices.push_back(base + (flip ? q[5 - i] : q[i]));
        }
    return m;
}

nm::Mesh triangle() {
    nm::Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
    m.uvs = {{0, 0}, {1, 0}, {0, 1}};
    m.indices = {0, 1, 2};
    return m;
}

// The first `count` triangles of an NMF file, with the chunk sizes and count rewritten to match.
void nmfSlice(const fs::path& source, int count, const fs::path& out) {
    const std::vector<char> bytes = readBytes(source);
    const std::size_t header = 8 + 8 + 4, tri = 96;
    if (bytes.size() < header + count * tri) return;
    std::vector<char> s(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(header + count * tri));
    const std::int32_t trisSize = static_cast<std::int32_t>(4 + count * tri), nmfSize = trisSize + 8;
    std::memcpy(s.data(), "NMF ", 4);
    std::memcpy(s.data() + 4, &nmfSize, 4);
    std::memcpy(s.data() + 8, "TRIS", 4);
    std::memcpy(s.data() + 12, &trisSize, 4);
    std::memcpy(s.data() + 16, &count, 4);
    writeBytes(out, s.data(), s.size());
}

// The first `faces` faces of an OBJ file with only the v/vt/vn lines they use, renumbered.
void objSlice(const fs::path& source, int faces, const fs::path& out) {
    std::ifstream in(source);
    std::map<std::string, std::vector<std::string>> lines;  // keyword -> rest of line
    std::vector<std::string> faceLines;
    for (std::string line; std::getline(in, line) && static_cast<int>(faceLines.size()) < faces;) {
        std::istringstream ls(line);
        std::string key;
        ls >> key;
        std::string rest;
        std::getline(ls, rest);
        if (key == "f") faceLines.push_back(rest);
        else if (key == "v" || key == "vt" || key == "vn") lines[key].push_back(rest);
    }
    const char* kinds[3] = {"v", "vt", "vn"};
    std::map<int, int> renumber[3];
    std::string body, faceText;
    for (const std::string& f : faceLines) {
        faceText += "f";
        std::istringstream fs(f);
        for (std::string corner; fs >> corner;) {
            faceText += " ";
            std::size_t start = 0;
            for (int slot = 0; slot < 3 && start <= corner.size(); ++slot) {
                const std::size_t slash = std::min(corner.find('/', start), corner.size());
                const std::string field = corner.substr(start, slash - start);
                if (!field.empty()) {
                    const int index = std::stoi(field);
                    auto [it, fresh] = renumber[slot].try_emplace(index, static_cast<int>(renumber[slot].size()) + 1);
                    if (fresh) body += fmt::format("{}{}\n", kinds[slot], lines[kinds[slot]].at(index - 1));
                    faceText += std::to_string(it->second);
                }
                if (slash < corner.size()) faceText += "/";
                start = slash + 1;
            }
        }
        faceText += "\n";
    }
    writeText(out, body + faceText);
}

void imageSeed(const fs::path& dir, int extensionIndex, const std::string& name, const nm::Image& image,
               nm::PixelFormat format) {
    const fs::path tmp = dir / ("tmp" + std::string(nm::fuzz::kImageExtensions[extensionIndex]));
    nm::writeImage(tmp, image, format);
    std::vector<char> bytes = readBytes(tmp);
    fs::remove(tmp);
    bytes.insert(bytes.begin(), static_cast<char>(extensionIndex));
    writeBytes(dir / name, bytes.data(), bytes.size());
}

nm::Image gradient(int w, int h, int c) {
    nm::Image img(w, h, c);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int k = 0; k < c; ++k) img.at(x, y)[k] = float((x + 2 * y + 3 * k) % 7) / 6.0f;
    return img;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s OUT_DIR [SHARED_DATA_DIR]\n", argv[0]);
        return 2;
    }
    const fs::path out = argv[1];
    const fs::path shared = argc > 2 ? fs::path(argv[2]) : fs::path();
    try {
        for (const char* d : {"nmf", "obj", "ply", "gltf", "image"}) fs::create_directories(out / d);

        // NMF
        nm::writeNmf(out / "nmf" / "triangle.nmf", triangle());
        nm::writeNmf(out / "nmf" / "cube.nmf", cube());
        {
            // An unknown chunk on each level, which the reader skips.
            std::vector<char> t = readBytes(out / "nmf" / "triangle.nmf");
            std::vector<char> s;
            auto put = [&s](const void* p, std::size_t n) {
                s.insert(s.end(), static_cast<const char*>(p), static_cast<const char*>(p) + n);
            };
            const std::int32_t skip = 4, nmfSize = static_cast<std::int32_t>(t.size() - 8 + 12);
            put("XTRA", 4), put(&skip, 4), put("abcd", 4);
            put("NMF ", 4), put(&nmfSize, 4);
            put("META", 4), put(&skip, 4), put("efgh", 4);
            put(t.data() + 8, t.size() - 8);
            writeBytes(out / "nmf" / "unknown-chunks.nmf", s.data(), s.size());
        }
        if (!shared.empty()) {
            nmfSlice(shared / "ati/AddedBumpL.nmf", 6, out / "nmf" / "addedbump-6.nmf");
            nmfSlice(shared / "ati/CarLow.nmf", 4, out / "nmf" / "car-4.nmf");
        }

        // OBJ
        {
            nm::Mesh m = triangle();
            nm::writeObj(out / "obj" / "triangle-vt-vn.obj", m);
            m.normals.clear();
            nm::writeObj(out / "obj" / "triangle-vt.obj", m);
            m.uvs.clear();
            nm::writeObj(out / "obj" / "triangle-v.obj", m);
            m = cube();
            m.tangents.assign(m.vertexCount(), glm::vec4(1, 0, 0, 1));
            m.bitangents.assign(m.vertexCount(), glm::vec3(0, 1, 0));
            nm::writeObj(out / "obj" / "cube-vx.obj", m);
            m = cube();
            m.uvs.clear();
            nm::writeObj(out / "obj" / "cube-vn.obj", m);
        }
        writeText(out / "obj" / "quads-negative.obj",
                  "# quads with relative indices\r\no thing\ng group\ns 1\nusemtl m\nmtllib m.mtl\n"
                  "v 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\nv 0 1 +0.0e0\r\n"
                  "vt 0\nvt 1 0 0\nvt 1 1\nvt 0 1\n"
                  "f -4/-4 -3/-3 -2/-2 -1/-1 # a quad\n"
                  "f 1/1 2/2 3/3 4/4\nl 1 2\np 3\n");
        writeText(out / "obj" / "fan-vn.obj",
                  "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 1e-3\n"
                  "vn 0 0 1\nvn 0 0 2.5\nvn 0 0 0\n"
                  "f 1//1 2//2 3//3 4//1 5//3\n");
        writeText(out / "obj" / "no-final-newline.obj", "v 0 0 0\nv 1e-38 0 0\nv 0 1e38 0\nf 1 2 3");
        if (!shared.empty()) {
            objSlice(shared / "models/spot.obj", 6, out / "obj" / "spot-6.obj");
            objSlice(shared / "models/bunny-low-4800.obj", 6, out / "obj" / "bunny-low-6.obj");
        }

        // PLY: nmkit's binary writer, and ASCII / big-endian files by hand.
        {
            nm::Mesh m = cube();
            nm::writeMesh(out / "ply" / "cube-binary.ply", m);
            m.uvs.clear();
            m.normals.clear();
            nm::writeMesh(out / "ply" / "cube-positions.ply", m);
        }
        writeText(out / "ply" / "quad-ascii.ply",
                  "ply\nformat ascii 1.0\ncomment a quad and a triangle\nelement vertex 4\n"
                  "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                  "property float nz\nproperty float u\nproperty float v\nproperty uchar red\n"
                  "element face 2\nproperty list uchar int vertex_indices\nelement edge 1\nproperty int a\n"
                  "end_header\n0 0 0 0 0 1 0 0 255\n1 0 0 0 0 1 1 0 0\n1 1 0 0 0 1 1 1 0\n0 1 0 0 0 1 0 1 9\n"
                  "4 0 1 2 3\n3 0 2 3\n7\n");
        {
            // Big endian: 3 vertices (double x y z), one face with a ushort count list of uint indices.
            std::string b = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n"
                            "property double y\nproperty double z\nelement face 1\n"
                            "property list uchar uint vertex_index\nend_header\n";
            auto putBig = [&b](const void* p, std::size_t n) {
                for (std::size_t i = n; i-- > 0;) b.push_back(static_cast<const char*>(p)[i]);
            };
            const double xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
            for (double v : xyz) putBig(&v, 8);
            b.push_back(3);
            for (std::uint32_t i : {0u, 1u, 2u}) putBig(&i, 4);
            writeText(out / "ply" / "triangle-big-endian.ply", b);
        }
        // glTF: the first byte picks .glb (0) or .gltf (1), as fuzz_gltf reads it.
        {
            auto prefixed = [&](const fs::path& file, char selector, const fs::path& seed) {
                std::vector<char> bytes = readBytes(file);
                bytes.insert(bytes.begin(), selector);
                writeBytes(seed, bytes.data(), bytes.size());
            };
            nm::Mesh m = cube();
            m.tangents.assign(m.vertexCount(), glm::vec4(1, 0, 0, 1));
            m.bitangents.assign(m.vertexCount(), glm::vec3(0, 1, 0));
            const fs::path tmp = out / "gltf" / "tmp";
            fs::create_directories(tmp);
            nm::writeMesh(tmp / "cube.glb", m);
            prefixed(tmp / "cube.glb", 0, out / "gltf" / "cube-glb");
            nm::writeMesh(tmp / "triangle.glb", triangle());
            prefixed(tmp / "triangle.glb", 0, out / "gltf" / "triangle-glb");
            // A .gltf whose buffer is inline base64, so the seed needs no second file.
            writeText(out / "gltf" / "triangle-gltf",
                      std::string(1, '\1') +
                          R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
                          R"("nodes":[{"mesh":0,"translation":[1,0,0]}],)"
                          R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
                          R"("buffers":[{"byteLength":42,"uri":"data:application/octet-stream;base64,)"
                          R"(AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIA"}],)"
                          R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},)"
                          R"({"buffer":0,"byteOffset":36,"byteLength":6}],)"
                          R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",)"
                          R"("min":[0,0,0],"max":[1,1,0]},)"
                          R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})");
            fs::remove_all(tmp);
        }

        // Images: the extension index byte, then the file.
        const fs::path img = out / "image";
        imageSeed(img, 0, "png-rgb8", gradient(4, 3, 3), nm::PixelFormat::UInt8);
        imageSeed(img, 0, "png-rgba16", gradient(3, 2, 4), nm::PixelFormat::UInt16);
        imageSeed(img, 0, "png-gray8", gradient(5, 1, 1), nm::PixelFormat::UInt8);
        imageSeed(img, 1, "tga-rgb8", gradient(4, 3, 3), nm::PixelFormat::UInt8);
        imageSeed(img, 1, "tga-rgba8", gradient(2, 2, 4), nm::PixelFormat::UInt8);
        imageSeed(img, 2, "exr-rgb32", gradient(4, 3, 3), nm::PixelFormat::Float32);
        imageSeed(img, 2, "exr-gray32", gradient(2, 2, 1), nm::PixelFormat::Float32);
        imageSeed(img, 3, "tif-rgb16", gradient(3, 3, 3), nm::PixelFormat::UInt16);
        imageSeed(img, 4, "jpg-rgb8", gradient(8, 8, 3), nm::PixelFormat::UInt8);
        imageSeed(img, 5, "hdr-rgb32", gradient(3, 2, 3), nm::PixelFormat::Float32);
        if (!shared.empty() && fs::exists(shared / "ati/CarNormalsWS.tga")) {
            // An 8x8 corner of ATI's map, so real normal-map bytes are in the corpus.
            const nm::Image car = nm::readImage(shared / "ati/CarNormalsWS.tga");
            nm::Image corner(8, 8, car.channels);
            for (int y = 0; y < 8; ++y)
                for (int x = 0; x < 8; ++x)
                    std::memcpy(corner.at(x, y), car.at(x + car.width / 2, y + car.height / 2),
                                sizeof(float) * car.channels);
            imageSeed(img, 1, "tga-car8x8", corner, nm::PixelFormat::UInt8);
        }
    } catch (const nm::Error& e) {
        std::fprintf(stderr, "make_seeds: %s\n", e.what());
        return 1;
    }
    std::printf("seeds written to %s\n", out.c_str());
    return 0;
}
