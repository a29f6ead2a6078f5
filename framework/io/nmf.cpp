#include "io/nmf.h"

#include <bit>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <unordered_map>

#include "core/atomic_file.h"
#include "core/bit_key.h"
#include "core/error.h"
#include "core/file_bytes.h"

namespace nm {

static_assert(std::endian::native == std::endian::little, "NMF I/O assumes a little-endian host");

namespace {

constexpr std::size_t kChunkHeaderBytes = 8;
constexpr std::size_t kFloatsPerCorner = 8;  // position 3, normal 3, uv 2
constexpr std::size_t kTriangleBytes = 3 * kFloatsPerCorner * sizeof(float);  // 96, corner data grouped by kind

struct Chunk {
    char id[4];
    std::uint64_t dataOffset;
    std::uint64_t size;
};

class Reader {
public:
    Reader(const std::filesystem::path& path, std::vector<char> bytes) : path_(path), bytes_(std::move(bytes)) {}

    std::int32_t readInt32(std::uint64_t offset, const char* what) const {
        need(offset, 4, what);
        std::int32_t v;
        std::memcpy(&v, bytes_.data() + offset, 4);
        return v;
    }

    Chunk readChunk(std::uint64_t offset, std::uint64_t end) const {
        if (offset + kChunkHeaderBytes > end)
            failAtOffset(path_, offset, fmt::format("expected an 8-byte chunk header, but only {} bytes remain",
                                                    end - offset));
        Chunk c;
        std::memcpy(c.id, bytes_.data() + offset, 4);
        std::int32_t size = readInt32(offset + 4, "chunk size");
        if (size < 0)
            failAtOffset(path_, offset + 4, fmt::format("chunk '{}' has negative size {}", id(c), size));
        c.dataOffset = offset + kChunkHeaderBytes;
        c.size = static_cast<std::uint64_t>(size);
        if (c.dataOffset + c.size > end)
            failAtOffset(path_, offset + 4,
                         fmt::format("chunk '{}' claims {} bytes, but only {} remain in its parent", id(c), c.size,
                                     end - c.dataOffset));
        return c;
    }

    // The first chunk named `id` among the chunks in [begin, end); unknown chunks are skipped.
    Chunk findChunk(const char* wanted, std::uint64_t begin, std::uint64_t end, const char* where) const {
        for (std::uint64_t offset = begin; offset < end;) {
            Chunk c = readChunk(offset, end);
            if (std::memcmp(c.id, wanted, 4) == 0) return c;
            offset = c.dataOffset + c.size;
        }
        failAtOffset(path_, begin, fmt::format("no '{}' chunk found in {}", wanted, where));
    }

    const char* data(std::uint64_t offset) const { return bytes_.data() + offset; }
    std::uint64_t size() const { return bytes_.size(); }

private:
    void need(std::uint64_t offset, std::uint64_t count, const char* what) const {
        if (offset + count > bytes_.size())
            failAtOffset(path_, offset, fmt::format("file ends while reading {} ({} bytes needed, {} left)", what,
                                                    count, bytes_.size() > offset ? bytes_.size() - offset : 0));
    }
    static std::string id(const Chunk& c) { return std::string(c.id, 4); }

    std::filesystem::path path_;
    std::vector<char> bytes_;
};

using CornerKey = BitKey<kFloatsPerCorner>;  // position, normal, uv

}  // namespace

Mesh readNmf(const std::filesystem::path& path) {
    Reader r(path, readWholeFile(path));
    Chunk nmf = r.findChunk("NMF ", 0, r.size(), "the file");
    Chunk tris = r.findChunk("TRIS", nmf.dataOffset, nmf.dataOffset + nmf.size, "chunk 'NMF '");
    std::int32_t count = r.readInt32(tris.dataOffset, "triangle count");
    const std::uint64_t room = tris.size >= 4 ? (tris.size - 4) / kTriangleBytes : 0;
    if (count <= 0 || static_cast<std::uint64_t>(count) > room)
        failAtOffset(path, tris.dataOffset,
                     fmt::format("triangle count {} does not fit chunk 'TRIS' of {} bytes (expected 1 to {})", count,
                                 tris.size, room));

    Mesh mesh;
    std::unordered_map<CornerKey, std::uint32_t, BitKeyHash> welded;
    welded.reserve(static_cast<std::size_t>(count) * 3);
    mesh.indices.reserve(static_cast<std::size_t>(count) * 3);
    const char* base = r.data(tris.dataOffset + 4);
    for (std::int32_t t = 0; t < count; ++t) {
        float f[24];
        std::memcpy(f, base + static_cast<std::size_t>(t) * kTriangleBytes, sizeof f);
        for (int c = 0; c < 3; ++c) {
            const float* p = f + 3 * c;
            const float* n = f + 9 + 3 * c;
            const float* uv = f + 18 + 2 * c;
            CornerKey key;
            key.set(0, p, 3);
            key.set(3, n, 3);
            key.set(6, uv, 2);
            auto [it, inserted] = welded.try_emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
            if (inserted) {
                mesh.positions.emplace_back(p[0], p[1], p[2]);
                mesh.normals.emplace_back(n[0], n[1], n[2]);
                mesh.uvs.emplace_back(uv[0], uv[1]);
            }
            mesh.indices.push_back(it->second);
        }
    }
    validate(mesh, path.string());
    return mesh;
}

void writeNmf(const std::filesystem::path& path, const Mesh& mesh) {
    validate(mesh, path.string());
    if (!mesh.hasNormals()) fail(path, "NMF stores per-vertex normals, but the mesh has none");
    const std::size_t count = mesh.triangleCount();
    const std::uint64_t trisSize = 4 + count * kTriangleBytes;
    if (trisSize + kChunkHeaderBytes > 0x7fffffffull) fail(path, "too many triangles for a 32-bit NMF chunk");

    std::vector<char> out;
    out.reserve(2 * kChunkHeaderBytes + trisSize);
    auto put = [&out](const void* p, std::size_t n) {
        out.insert(out.end(), static_cast<const char*>(p), static_cast<const char*>(p) + n);
    };
    auto putInt = [&put](std::uint64_t v) {
        std::int32_t i = static_cast<std::int32_t>(v);
        put(&i, 4);
    };
    put("NMF ", 4);
    putInt(trisSize + kChunkHeaderBytes);
    put("TRIS", 4);
    putInt(trisSize);
    putInt(count);
    const glm::vec2 zeroUv(0.0f);
    for (std::size_t t = 0; t < count; ++t) {
        const std::uint32_t* tri = &mesh.indices[3 * t];
        for (int c = 0; c < 3; ++c) put(&mesh.positions[tri[c]], 12);
        for (int c = 0; c < 3; ++c) put(&mesh.normals[tri[c]], 12);
        for (int c = 0; c < 3; ++c) put(mesh.hasUvs() ? &mesh.uvs[tri[c]] : &zeroUv, 8);
    }
    writeAtomically(path, [&](const std::filesystem::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        if (!f) fail(tmp, "cannot open the file for writing");
        f.write(out.data(), static_cast<std::streamsize>(out.size()));
        if (!f) fail(tmp, "cannot write the file");
    });
}

}  // namespace nm
