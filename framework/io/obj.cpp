#include "io/obj.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fmt/format.h>
#include <limits>
#include <string_view>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/file_bytes.h"

namespace nm {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

struct Frame {
    glm::vec3 normal, bitangent, tangent;
};

bool isBlank(char c) { return c == ' ' || c == '\t'; }

const char* skipBlanks(const char* p, const char* end) {
    while (p < end && isBlank(*p)) ++p;
    return p;
}

const char* tokenEnd(const char* p, const char* end) {
    while (p < end && !isBlank(*p)) ++p;
    return p;
}

std::string_view quoted(const char* begin, const char* end) {
    return std::string_view(begin, static_cast<std::size_t>(end - begin));
}

// The line writeObj adds when the `vx` frames are MikkTSpace's, so `auto` decodes them that way.
constexpr std::string_view kMikkTSpaceComment = "# nmkit: tangents mikktspace";

class ObjParser {
public:
    ObjParser(const std::filesystem::path& path, const std::vector<char>& bytes) : path_(path), bytes_(bytes) {
        unterminatedLastLine_ = !bytes_.empty() && bytes_.back() != '\n';
    }

    Mesh parse() {
        const char* p = bytes_.data();
        const char* const end = p + bytes_.size();
        while (p < end) {
            ++line_;
            const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
            const char* next = eol ? eol + 1 : end;
            if (!eol) eol = end;
            isLastLine_ = next == end;
            const char* hash = static_cast<const char*>(std::memchr(p, '#', static_cast<std::size_t>(eol - p)));
            if (hash) {
                const char* commentEnd = eol;
                while (commentEnd > hash && (commentEnd[-1] == '\r' || isBlank(commentEnd[-1]))) --commentEnd;
                mikkTSpaceFrames_ |= quoted(hash, commentEnd) == kMikkTSpaceComment;
                eol = hash;
            }
            while (eol > p && (eol[-1] == '\r' || isBlank(eol[-1]))) --eol;
            parseLine(skipBlanks(p, eol), eol);
            p = next;
        }
        if (indices_.empty())
            failAtLine(path_, std::max<std::size_t>(line_, 1),
                       "the file ends without any face; expected at least one 'f' line with 3 or more corners");
        Mesh mesh = assemble();
        if (mikkTSpaceFrames_ && mesh.hasTangentFrames()) mesh.tangentConvention = TangentConvention::MikkTSpace;
        return mesh;
    }

private:
    [[noreturn]] void error(const std::string& message) const {
        if (isLastLine_ && unterminatedLastLine_)
            failAtLine(path_, line_, message + " (the last line has no line end: is the file truncated?)");
        failAtLine(path_, line_, message);
    }

    void parseLine(const char* p, const char* end) {
        if (p == end) return;
        const char* keyEnd = tokenEnd(p, end);
        const std::string_view key = quoted(p, keyEnd);
        p = keyEnd;
        if (key == "v") {
            float x[7];
            const int n = readNumbers(p, end, x, 7, "a vertex position");
            if (n != 3 && n != 4 && n != 6 && n != 7)
                error(fmt::format("'v' needs 3 numbers (x y z, optionally w or r g b after), found {}", n));
            positions_.emplace_back(x[0], x[1], x[2]);
            firstVertexOfPosition_.push_back(kNone);
        } else if (key == "vt") {
            float x[3] = {0.0f, 0.0f, 0.0f};
            const int n = readNumbers(p, end, x, 3, "a texture coordinate");
            if (n < 1 || n > 3) error(fmt::format("'vt' needs 1 to 3 numbers (u [v [w]]), found {}", n));
            uvs_.emplace_back(x[0], x[1]);
        } else if (key == "vn") {
            useThirdSlot(ThirdSlot::Normal, "vn");
            float x[3];
            const int n = readNumbers(p, end, x, 3, "a normal");
            if (n != 3) error(fmt::format("'vn' needs 3 numbers (x y z), found {}", n));
            normals_.emplace_back(x[0], x[1], x[2]);
        } else if (key == "vx") {
            useThirdSlot(ThirdSlot::Frame, "vx");
            float x[9];
            const int n = readNumbers(p, end, x, 9, "a tangent frame");
            if (n != 9)
                error(fmt::format("'vx' needs 9 numbers (normal, binormal, tangent: 3 each), found {}", n));
            frames_.push_back({{x[0], x[1], x[2]}, {x[3], x[4], x[5]}, {x[6], x[7], x[8]}});
        } else if (key == "f") {
            parseFace(p, end);
        }
        // Anything else (o, g, s, usemtl, mtllib, l, p, curves...) carries nothing nm::Mesh holds.
    }

    enum class ThirdSlot { Unknown, Normal, Frame };

    void useThirdSlot(ThirdSlot kind, const char* token) {
        if (thirdSlot_ == ThirdSlot::Unknown) {
            thirdSlot_ = kind;
            thirdSlotLine_ = line_;
        } else if (thirdSlot_ != kind) {
            error(fmt::format("'{}' line in a file that already has '{}' lines (first at line {}); a file uses "
                              "either vn normals or vx frames in the faces' third slot",
                              token, kind == ThirdSlot::Normal ? "vx" : "vn", thirdSlotLine_));
        }
    }

    // Reads whitespace-separated numbers up to the end of the line into out[0..capacity); returns how
    // many there were (extra ones are checked but not stored).
    int readNumbers(const char* p, const char* end, float* out, int capacity, const char* what) {
        int count = 0;
        for (p = skipBlanks(p, end); p < end; p = skipBlanks(p, end)) {
            const char* tokEnd = tokenEnd(p, end);
            const float value = parseFloat(p, tokEnd, what);
            if (count < capacity) out[count] = value;
            ++count;
            p = tokEnd;
        }
        return count;
    }

    float parseFloat(const char* begin, const char* end, const char* what) {
        const char* s = begin;
        if (s < end && *s == '+') ++s;  // from_chars rejects a leading '+'
        float value = 0.0f;
        auto [q, ec] = std::from_chars(s, end, value);
        if (ec == std::errc::result_out_of_range && q == end) {
            // Tiny magnitudes underflow to a denormal or zero; only real overflow is an error.
            double wide = 0.0;
            auto [q2, ec2] = std::from_chars(s, end, wide);
            if (ec2 == std::errc() && q2 == end && std::fabs(wide) < 1.0) return static_cast<float>(wide);
            error(fmt::format("'{}' in {} is too large for a 32-bit float", quoted(begin, end), what));
        }
        if (ec != std::errc() || q != end)
            error(fmt::format("expected a number in {}, found '{}'", what, quoted(begin, end)));
        if (!std::isfinite(value))
            error(fmt::format("'{}' in {} is not a finite number", quoted(begin, end), what));
        return value;
    }

    // Parses one index field [begin, end) and resolves it against `count` elements defined so far.
    std::uint32_t resolveIndex(const char* begin, const char* end, std::size_t count, const char* kind,
                               std::string_view corner) {
        std::int64_t raw = 0;
        const char* s = begin;
        if (s < end && *s == '+') ++s;
        auto [q, ec] = std::from_chars(s, end, raw);
        if (begin == end || ec != std::errc() || q != end)
            error(fmt::format("expected a whole-number {} index in face corner '{}', found '{}'", kind, corner,
                              quoted(begin, end)));
        if (raw == 0) error(fmt::format("{} index 0 in face corner '{}'; OBJ indices start at 1", kind, corner));
        const std::int64_t resolved = raw > 0 ? raw - 1 : static_cast<std::int64_t>(count) + raw;
        if (resolved < 0 || resolved >= static_cast<std::int64_t>(count))
            error(fmt::format("face corner '{}' refers to {} {}{}, but only {} {} defined before this line", corner,
                              kind, raw,
                              raw < 0 ? fmt::format(" (resolves to {})", resolved + 1) : std::string(), count,
                              count == 1 ? "is" : "are"));
        return static_cast<std::uint32_t>(resolved);
    }

    void parseFace(const char* p, const char* end) {
        corners_.clear();
        for (p = skipBlanks(p, end); p < end; p = skipBlanks(p, end)) {
            const char* tokEnd = tokenEnd(p, end);
            corners_.push_back(parseCorner(p, tokEnd));
            p = tokEnd;
        }
        if (corners_.size() < 3)
            error(fmt::format("a face needs at least 3 corners, found {}", corners_.size()));
        for (std::size_t i = 1; i + 1 < corners_.size(); ++i) {
            indices_.push_back(corners_[0]);
            indices_.push_back(corners_[i]);
            indices_.push_back(corners_[i + 1]);
        }
    }

    std::uint32_t parseCorner(const char* begin, const char* end) {
        const std::string_view corner = quoted(begin, end);
        const char* slash1 = static_cast<const char*>(std::memchr(begin, '/', corner.size()));
        const char* slash2 =
            slash1 ? static_cast<const char*>(std::memchr(slash1 + 1, '/', static_cast<std::size_t>(end - slash1 - 1)))
                   : nullptr;
        if (slash2 && std::memchr(slash2 + 1, '/', static_cast<std::size_t>(end - slash2 - 1)))
            error(fmt::format("face corner '{}' has more than 3 slots; expected v, v/vt, v//vn or v/vt/vn", corner));
        const char* vEnd = slash1 ? slash1 : end;
        const std::uint32_t v = resolveIndex(begin, vEnd, positions_.size(), "vertex", corner);

        std::uint32_t vt = kNone, n = kNone;
        if (slash1) {
            const char* vtEnd = slash2 ? slash2 : end;
            if (vtEnd != slash1 + 1) vt = resolveIndex(slash1 + 1, vtEnd, uvs_.size(), "texture coordinate", corner);
            else if (!slash2)
                error(fmt::format("face corner '{}' ends with '/'; expected v, v/vt, v//vn or v/vt/vn", corner));
        }
        if (slash2) {
            if (thirdSlot_ == ThirdSlot::Frame)
                n = resolveIndex(slash2 + 1, end, frames_.size(), "vx frame", corner);
            else
                n = resolveIndex(slash2 + 1, end, normals_.size(), "normal", corner);
        }
        checkLayout(vt != kNone, n != kNone, corner);
        return vertexFor(v, vt, n);
    }

    // Every corner of every face has the same slots, or the vertex arrays could not be filled.
    void checkLayout(bool hasUv, bool hasThird, std::string_view corner) {
        if (layoutLine_ == 0) {
            layoutLine_ = line_;
            layoutUv_ = hasUv;
            layoutThird_ = hasThird;
            return;
        }
        if (hasUv == layoutUv_ && hasThird == layoutThird_) return;
        auto describe = [](bool uv, bool third) {
            return uv ? (third ? "v/vt/vn" : "v/vt") : (third ? "v//vn" : "v");
        };
        error(fmt::format("face corner '{}' has the form {}, but the faces from line {} have the form {}; every "
                          "face corner in a file needs the same slots",
                          corner, describe(hasUv, hasThird), layoutLine_, describe(layoutUv_, layoutThird_)));
    }

    // One vertex per distinct (v, vt, n): vertices sharing a position are chained, and the chain is
    // short (the corners of one position), so this is a hash map keyed by the position index.
    std::uint32_t vertexFor(std::uint32_t v, std::uint32_t vt, std::uint32_t n) {
        std::uint32_t* link = &firstVertexOfPosition_[v];
        for (std::uint32_t k = *link; k != kNone; k = *link) {
            if (vertexUv_[k] == vt && vertexThird_[k] == n) return k;
            link = &nextWithSamePosition_[k];
        }
        const auto k = static_cast<std::uint32_t>(vertexPosition_.size());
        if (k == kNone) error("more vertices than 32-bit indices can address");
        *link = k;
        vertexPosition_.push_back(v);
        vertexUv_.push_back(vt);
        vertexThird_.push_back(n);
        nextWithSamePosition_.push_back(kNone);
        return k;
    }

    Mesh assemble() const {
        Mesh mesh;
        const std::size_t count = vertexPosition_.size();
        mesh.positions.resize(count);
        for (std::size_t k = 0; k < count; ++k) mesh.positions[k] = positions_[vertexPosition_[k]];
        if (layoutUv_) {
            mesh.uvs.resize(count);
            for (std::size_t k = 0; k < count; ++k) mesh.uvs[k] = uvs_[vertexUv_[k]];
        }
        if (layoutThird_ && thirdSlot_ == ThirdSlot::Normal) {
            mesh.normals.resize(count);
            for (std::size_t k = 0; k < count; ++k) mesh.normals[k] = normals_[vertexThird_[k]];
        }
        if (layoutThird_ && thirdSlot_ == ThirdSlot::Frame) {
            mesh.normals.resize(count);
            mesh.bitangents.resize(count);
            mesh.tangents.resize(count);
            for (std::size_t k = 0; k < count; ++k) {
                const Frame& f = frames_[vertexThird_[k]];
                const float w = glm::dot(glm::cross(f.normal, f.tangent), f.bitangent) < 0.0f ? -1.0f : 1.0f;
                mesh.normals[k] = f.normal;
                mesh.bitangents[k] = f.bitangent;
                mesh.tangents[k] = glm::vec4(f.tangent, w);
            }
        }
        mesh.indices = indices_;
        validate(mesh, path_.string());
        return mesh;
    }

    const std::filesystem::path& path_;
    const std::vector<char>& bytes_;
    std::size_t line_ = 0;
    bool isLastLine_ = false;
    bool unterminatedLastLine_ = false;
    bool mikkTSpaceFrames_ = false;  // the file has kMikkTSpaceComment

    std::vector<glm::vec3> positions_;
    std::vector<glm::vec2> uvs_;
    std::vector<glm::vec3> normals_;
    std::vector<Frame> frames_;
    ThirdSlot thirdSlot_ = ThirdSlot::Unknown;
    std::size_t thirdSlotLine_ = 0;

    std::size_t layoutLine_ = 0;  // the first face's line; 0 before any face
    bool layoutUv_ = false;
    bool layoutThird_ = false;

    std::vector<std::uint32_t> firstVertexOfPosition_;
    std::vector<std::uint32_t> nextWithSamePosition_;
    std::vector<std::uint32_t> vertexPosition_, vertexUv_, vertexThird_;
    std::vector<std::uint32_t> corners_;
    std::vector<std::uint32_t> indices_;
};

}  // namespace

Mesh readObj(const std::filesystem::path& path) {
    const std::vector<char> bytes = readWholeFile(path);
    return ObjParser(path, bytes).parse();
}

void writeObj(const std::filesystem::path& path, const Mesh& mesh) {
    validate(mesh, path.string());
    const bool frames = mesh.hasTangentFrames();
    if (frames && !mesh.hasNormals()) fail(path, "the mesh has tangent frames but no normals; 'vx' needs all three");
    const bool uvs = mesh.hasUvs();
    const bool third = frames || mesh.hasNormals();

    // Vertices go out in the order the triangles first use them, the order readObj numbers them in, so
    // a mesh read from OBJ is written back as it was and rewriting a written file changes no byte.
    std::vector<std::uint32_t> order, number(mesh.vertexCount(), kNone);
    order.reserve(mesh.vertexCount());
    for (std::uint32_t v : mesh.indices)
        if (number[v] == kNone) {
            number[v] = static_cast<std::uint32_t>(order.size());
            order.push_back(v);
        }

    fmt::memory_buffer out;
    auto to = std::back_inserter(out);
    fmt::format_to(to, "# nmkit: {} vertices, {} triangles{}\n", order.size(), mesh.triangleCount(),
                   frames ? "; vx = normal, binormal, tangent" : "");
    if (frames && mesh.tangentConvention == TangentConvention::MikkTSpace) fmt::format_to(to, "{}\n", kMikkTSpaceComment);
    // "{}" is fmt's shortest round-trip form: reading it back gives the same float bits.
    for (std::uint32_t v : order) {
        const glm::vec3& p = mesh.positions[v];
        fmt::format_to(to, "v {} {} {}\n", p.x, p.y, p.z);
    }
    if (uvs)
        for (std::uint32_t v : order) fmt::format_to(to, "vt {} {}\n", mesh.uvs[v].x, mesh.uvs[v].y);
    if (frames) {
        for (std::uint32_t v : order) {
            const glm::vec3& n = mesh.normals[v];
            const glm::vec3& b = mesh.bitangents[v];
            const glm::vec4& t = mesh.tangents[v];
            fmt::format_to(to, "vx {} {} {} {} {} {} {} {} {}\n", n.x, n.y, n.z, b.x, b.y, b.z, t.x, t.y, t.z);
        }
    } else if (third) {
        for (std::uint32_t v : order) {
            const glm::vec3& n = mesh.normals[v];
            fmt::format_to(to, "vn {} {} {}\n", n.x, n.y, n.z);
        }
    }
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        out.push_back('f');
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t k = number[mesh.indices[3 * t + c]] + 1;
            if (uvs && third) fmt::format_to(to, " {0}/{0}/{0}", k);
            else if (uvs) fmt::format_to(to, " {0}/{0}", k);
            else if (third) fmt::format_to(to, " {0}//{0}", k);
            else fmt::format_to(to, " {}", k);
        }
        out.push_back('\n');
    }

    writeAtomically(path, [&](const std::filesystem::path& tmp) {
        std::FILE* f = std::fopen(tmp.c_str(), "wb");
        if (!f) fail(tmp, "cannot open the file for writing");
        const bool wrote = std::fwrite(out.data(), 1, out.size(), f) == out.size();
        const bool closed = std::fclose(f) == 0;
        if (!wrote || !closed) fail(tmp, "cannot write the file");
    });
}

}  // namespace nm
