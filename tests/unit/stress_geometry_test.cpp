// Numerical stress for smooth normals and tangent frames: degenerate, duplicated and T-junction
// geometry, zero-area and mirrored uvs, non-unit and zero normals, and the same surface offset by 1e6
// or scaled by 1e-6 and 1e6. Every output must be finite and unit, and the error against the analytic
// frame must stay within what rounding the input to float allows, relative to the object's size.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/normals.h"
#include "geometry/tangent_frames.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

// An open cylinder around +z, built in double then rounded to float: radius r, height 2r, `around`
// segments (u = i / around, the seam column repeats column 0's positions bit for bit) and `rings`
// segments along z (v = j / rings). Analytic frame at angle a: N = (cos a, sin a, 0),
// T = dP/du = (-sin a, cos a, 0), B = +z, so w = +1.
struct Cylinder {
    nm::Mesh mesh;
    std::vector<double> angle;  // per vertex
    std::vector<bool> interior; // not on the first or last ring
    double edge = 0;            // the shortest edge, in object units
    double largestCoordinate = 0;
};

Cylinder cylinder(double radius, const glm::dvec3& offset, int around = 32, int rings = 4) {
    Cylinder c;
    nm::Mesh& m = c.mesh;
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i <= around; ++i) {
            const double a = 2.0 * kPi * (i % around) / around;
            const glm::dvec3 p = offset + radius * glm::dvec3(std::cos(a), std::sin(a), 2.0 * j / rings - 1.0);
            m.positions.emplace_back(p);
            m.normals.emplace_back(std::cos(a), std::sin(a), 0.0);
            m.uvs.emplace_back(static_cast<float>(i) / around, static_cast<float>(j) / rings);
            c.angle.push_back(a);
            c.interior.push_back(j > 0 && j < rings);
            c.largestCoordinate = std::max({c.largestCoordinate, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
        }
    const auto at = [around](int i, int j) { return static_cast<std::uint32_t>(j * (around + 1) + i); };
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < around; ++i) {
            m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    c.edge = std::min(2.0 * radius * std::sin(kPi / around), 2.0 * radius / rings);
    return c;
}

double angleBetween(const glm::dvec3& a, const glm::dvec3& b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// What rounding the positions to float can do to a direction: a few units in the last place of the
// largest coordinate across the shortest edge. For an object at the origin this is ~1e-7 radians.
double quantisationBound(const Cylinder& c) {
    const double ulp = std::nextafter(static_cast<float>(c.largestCoordinate), std::numeric_limits<float>::max()) -
                       static_cast<float>(c.largestCoordinate);
    return 4.0 * ulp / c.edge + 1e-6;
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Finite, unit, orthogonal, w = ±1 and B = w N x T, for every vertex.
void expectSaneFrames(const nm::Mesh& m, const char* what) {
    ASSERT_TRUE(m.hasTangentFrames()) << what;
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        const glm::vec3 t(m.tangents[v]);
        const float w = m.tangents[v].w;
        const glm::dvec3 n = glm::length(glm::dvec3(m.normals[v])) > 0 ? glm::normalize(glm::dvec3(m.normals[v]))
                                                                      : glm::dvec3(0, 0, 1);
        ASSERT_TRUE(finite(t) && finite(m.bitangents[v]) && finite(m.normals[v])) << what << ": vertex " << v;
        ASSERT_TRUE(w == 1.0f || w == -1.0f) << what << ": vertex " << v;
        EXPECT_NEAR(glm::length(glm::dvec3(t)), 1.0, 1e-6) << what << ": vertex " << v;
        EXPECT_NEAR(glm::length(glm::dvec3(m.bitangents[v])), 1.0, 1e-6) << what << ": vertex " << v;
        EXPECT_NEAR(glm::dot(glm::dvec3(t), n), 0.0, 1e-6) << what << ": vertex " << v;
        EXPECT_LT(glm::length(glm::dvec3(m.bitangents[v]) - double(w) * glm::cross(n, glm::dvec3(t))), 1e-6)
            << what << ": vertex " << v;
    }
}

// The largest angle between computed and analytic tangents, bitangents and (smooth) normals.
struct FrameError {
    double tangent = 0, bitangent = 0, normal = 0;
};

FrameError frameError(const nm::Mesh& m, const Cylinder& c, bool interiorNormalsOnly = false) {
    FrameError e;
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        const double a = c.angle.at(v);
        if (m.hasTangentFrames()) {
            e.tangent = std::max(e.tangent, angleBetween(glm::dvec3(glm::vec3(m.tangents[v])), {-std::sin(a), std::cos(a), 0}));
            e.bitangent = std::max(e.bitangent, angleBetween(glm::dvec3(m.bitangents[v]), {0, 0, 1}));
        }
        // A boundary ring's vertex has two triangles of the quad on one side and one of the quad on the
        // other, so its area-weighted normal leans; interior vertices see both sides equally.
        if (!interiorNormalsOnly || c.interior.at(v))
            e.normal = std::max(e.normal, angleBetween(glm::dvec3(m.normals[v]), {std::cos(a), std::sin(a), 0}));
    }
    return e;
}

struct Placement {
    const char* name;
    double radius;
    glm::dvec3 offset;
};

// Object sizes from 1e-6 to 1e6 and an object of size 100 a million units from the origin.
const Placement kPlacements[] = {
    {"unit", 1.0, {0, 0, 0}},
    {"scaled 1e-6", 1e-6, {0, 0, 0}},
    {"scaled 1e6", 1e6, {0, 0, 0}},
    {"offset 1e6", 100.0, {1e6, -1e6, 1e6}},
    {"scaled 1e-6, offset 1e-3", 1e-6, {1e-3, 0, 0}},
};

}  // namespace

TEST(StressGeometry, SmoothNormalsStayUnitAndRadialAtEveryScaleAndOffset) {
    for (const Placement& p : kPlacements) {
        Cylinder c = cylinder(p.radius, p.offset);
        nm::computeSmoothNormals(c.mesh);
        for (const glm::vec3& n : c.mesh.normals) {
            ASSERT_TRUE(finite(n)) << p.name;
            EXPECT_NEAR(glm::length(glm::dvec3(n)), 1.0, 1e-6) << p.name;
        }
        // An interior vertex has faces of equal area on both sides in angle (the seam shares
        // positions), so the area-weighted normal is exactly radial up to the input's rounding.
        EXPECT_LT(frameError(c.mesh, c, true).normal, quantisationBound(c)) << p.name;
    }
}

TEST(StressGeometry, TangentFramesMatchTheAnalyticFrameAtEveryScaleAndOffset) {
    for (const Placement& p : kPlacements) {
        Cylinder c = cylinder(p.radius, p.offset);
        nm::computeTangentFrames(c.mesh);
        expectSaneFrames(c.mesh, p.name);
        ASSERT_EQ(c.mesh.vertexCount(), c.angle.size()) << p.name << ": nothing is mirrored";
        const FrameError e = frameError(c.mesh, c);
        // Float inputs, double arithmetic: the frames are as good as the float positions allow.
        EXPECT_LT(e.tangent, quantisationBound(c)) << p.name;
        EXPECT_LT(e.bitangent, quantisationBound(c)) << p.name;
        for (const glm::vec4& t : c.mesh.tangents) EXPECT_EQ(t.w, 1.0f) << p.name;
    }
}

TEST(StressGeometry, OffsetErrorIsBoundedByFloatSpacingRelativeToTheObject) {
    // The same size-100 object at the origin and 1e6 away: positions there are spaced 1/16 apart,
    // 1/300 of an edge, so frames may tilt by a few milliradians but no more.
    Cylinder near = cylinder(100.0, {0, 0, 0}), far = cylinder(100.0, {1e6, -1e6, 1e6});
    nm::computeTangentFrames(near.mesh);
    nm::computeTangentFrames(far.mesh);
    const FrameError en = frameError(near.mesh, near), ef = frameError(far.mesh, far);
    EXPECT_LT(en.tangent, 1e-5);
    EXPECT_LT(ef.tangent, 4.0 * 0.0625 / far.edge);
    EXPECT_LT(ef.tangent, 0.25 * kPi / 180.0) << "a quarter degree";
}

TEST(StressGeometry, DegenerateAndZeroAreaTrianglesChangeNothing) {
    for (const Placement& p : kPlacements) {
        Cylinder clean = cylinder(p.radius, p.offset);
        Cylinder dirty = clean;
        nm::Mesh& m = dirty.mesh;
        // All three corners one vertex; two corners one vertex (twice); and three distinct collinear
        // vertices along a ring chord, the middle one new and sharing its uv with a corner.
        const std::uint32_t a = 5, b = 6, other = 40;
        m.positions.push_back(0.5f * (m.positions[a] + m.positions[b]));
        m.normals.push_back(m.normals[a]);
        m.uvs.push_back(m.uvs[a]);
        dirty.angle.push_back(dirty.angle[a]);
        dirty.interior.push_back(false);
        const auto extra = static_cast<std::uint32_t>(m.positions.size() - 1);
        m.indices.insert(m.indices.end(), {a, a, a, a, b, b, a, extra, b, other, other, a});
        // Rounded to float far from the origin, the "collinear" chord midpoint is off the chord by up to
        // half a float spacing, which gives its triangle a sliver of area: hence the quantisation bound.
        const double bound = quantisationBound(clean);
        for (nm::Mesh* mesh : {&clean.mesh, &m}) nm::computeSmoothNormals(*mesh);
        for (std::size_t v = 0; v < clean.mesh.vertexCount(); ++v)
            EXPECT_LT(angleBetween(glm::dvec3(m.normals[v]), glm::dvec3(clean.mesh.normals[v])), bound)
                << p.name << ": vertex " << v;
        nm::computeTangentFrames(clean.mesh);
        nm::computeTangentFrames(m);
        expectSaneFrames(m, p.name);
        for (std::size_t v = 0; v < clean.mesh.vertexCount(); ++v)
            EXPECT_LT(angleBetween(glm::dvec3(glm::vec3(m.tangents[v])), glm::dvec3(glm::vec3(clean.mesh.tangents[v]))),
                      bound)
                << p.name << ": vertex " << v;
    }
}

TEST(StressGeometry, CoincidentAndDuplicatedVerticesShareOneFrame) {
    // Every vertex twice (same position, normal and uv); odd triangles use the copies. Copies must
    // get the same normal and frame, and the same as the welded mesh's.
    Cylinder welded = cylinder(1.0, {0, 0, 0});
    nm::Mesh dup = welded.mesh;
    const auto n = static_cast<std::uint32_t>(dup.vertexCount());
    for (std::uint32_t v = 0; v < n; ++v) {
        dup.positions.push_back(dup.positions[v]);
        dup.normals.push_back(dup.normals[v]);
        dup.uvs.push_back(dup.uvs[v]);
    }
    for (std::size_t t = 1; t < dup.triangleCount(); t += 2)
        for (int k = 0; k < 3; ++k) dup.indices[3 * t + k] += n;
    nm::computeSmoothNormals(welded.mesh);
    nm::computeSmoothNormals(dup);
    for (std::uint32_t v = 0; v < n; ++v) {
        EXPECT_EQ(dup.normals[v], dup.normals[v + n]) << v;
        EXPECT_LT(angleBetween(glm::dvec3(dup.normals[v]), glm::dvec3(welded.mesh.normals[v])), 1e-6) << v;
    }
    nm::computeTangentFrames(welded.mesh);
    nm::computeTangentFrames(dup);
    expectSaneFrames(dup, "duplicated");
    ASSERT_EQ(dup.vertexCount(), 2u * n);
    for (std::uint32_t v = 0; v < n; ++v) {
        EXPECT_EQ(dup.tangents[v], dup.tangents[v + n]) << v;
        EXPECT_EQ(dup.bitangents[v], dup.bitangents[v + n]) << v;
        EXPECT_LT(angleBetween(glm::dvec3(glm::vec3(dup.tangents[v])), glm::dvec3(glm::vec3(welded.mesh.tangents[v]))),
                  1e-6)
            << v;
    }
}

TEST(StressGeometry, TJunctionsKeepFramesOnTheSurface) {
    // One column of quads is split at mid-height; its right edge's midpoint is a T-junction with the
    // next (unsplit) column. The split vertices lie on the cylinder, so the analytic frame still holds.
    for (const Placement& p : kPlacements) {
        Cylinder c = cylinder(p.radius, p.offset, 16, 1);
        nm::Mesh& m = c.mesh;
        const int around = 16;
        const std::uint32_t k = 3;  // the split column: vertices k, k+1 at the bottom, +17 at the top
        const std::uint32_t b0 = k, b1 = k + 1, t0 = k + around + 1, t1 = k + around + 2;
        std::vector<std::uint32_t> mids;
        for (std::uint32_t col : {b0, b1}) {
            const double a = c.angle[col];
            const glm::dvec3 q = p.offset + p.radius * glm::dvec3(std::cos(a), std::sin(a), 0.0);
            m.positions.emplace_back(q);
            m.normals.emplace_back(std::cos(a), std::sin(a), 0.0);
            m.uvs.emplace_back(m.uvs[col].x, 0.5f);
            c.angle.push_back(a);
            c.interior.push_back(false);
            mids.push_back(static_cast<std::uint32_t>(m.vertexCount() - 1));
        }
        // Replace the column's two triangles (indices 6k .. 6k+5) by four.
        const std::uint32_t m0 = mids[0], m1 = mids[1];
        const std::vector<std::uint32_t> split = {b0, b1, m1, b0, m1, m0, m0, m1, t1, m0, t1, t0};
        m.indices.erase(m.indices.begin() + 6 * k, m.indices.begin() + 6 * k + 6);
        m.indices.insert(m.indices.begin() + 6 * k, split.begin(), split.end());
        nm::Mesh smooth = m;
        nm::computeSmoothNormals(smooth);
        EXPECT_LE(frameError(smooth, c).normal, 0.5 * 2.0 * kPi / around + quantisationBound(c))
            << p.name << ": a T-vertex sees faces on one side only, so its normal may lean by half a segment";
        nm::computeTangentFrames(m);
        expectSaneFrames(m, p.name);
        const FrameError e = frameError(m, c);
        EXPECT_LT(e.tangent, quantisationBound(c)) << p.name;
        EXPECT_LT(e.bitangent, quantisationBound(c)) << p.name;
    }
}

TEST(StressGeometry, ZeroAreaUvTrianglesFallBackAndMirroredOnesSplit) {
    for (const Placement& p : kPlacements) {
        Cylinder c = cylinder(p.radius, p.offset, 8, 2);
        nm::Mesh& m = c.mesh;
        // Mirror the uvs of the right half (u -> 1 - u beyond the middle) and collapse the uvs of
        // every vertex in the top ring to one point: the top row of triangles has zero uv area only
        // where both top corners are collapsed.
        for (std::size_t v = 0; v < m.vertexCount(); ++v) {
            if (m.uvs[v].x > 0.5f) m.uvs[v].x = 1.0f - m.uvs[v].x;
            if (m.uvs[v].y == 1.0f) m.uvs[v] = {0.25f, 1.0f};
        }
        const std::size_t before = m.vertexCount();
        nm::computeTangentFrames(m);
        expectSaneFrames(m, p.name);
        EXPECT_GT(m.vertexCount(), before) << p.name << ": the mirror line's vertices are split";
        int negative = 0;
        for (const glm::vec4& t : m.tangents) negative += t.w < 0;
        EXPECT_GT(negative, 0) << p.name;
    }
}

TEST(StressGeometry, NonUnitAndZeroNormalsGiveUnitFrames) {
    Cylinder reference = cylinder(1.0, {0, 0, 0});
    Cylinder c = reference;
    // Lengths from 1e-30 to 1e30, and zero for every seventh vertex.
    for (std::size_t v = 0; v < c.mesh.vertexCount(); ++v)
        c.mesh.normals[v] *= v % 7 == 0 ? 0.0f : std::pow(10.0f, static_cast<float>(int(v % 61) - 30));
    nm::computeTangentFrames(reference.mesh);
    nm::computeTangentFrames(c.mesh);
    expectSaneFrames(c.mesh, "scaled normals");
    ASSERT_EQ(c.mesh.vertexCount(), reference.mesh.vertexCount());
    for (std::size_t v = 0; v < c.mesh.vertexCount(); ++v) {
        if (v % 7 == 0) continue;  // zero normal: (0, 0, 1) stands in; checked by expectSaneFrames
        EXPECT_LT(angleBetween(glm::dvec3(glm::vec3(c.mesh.tangents[v])), glm::dvec3(glm::vec3(reference.mesh.tangents[v]))),
                  1e-6)
            << "vertex " << v << ": only the normal's direction may matter";
    }
}

TEST(StressGeometry, FloatFramesAgreeWithADoubleComputation) {
    // The frames are stored as float but computed in double: against a double evaluation of the same
    // per-triangle formula (Lengyel) on the same float inputs, the difference is float rounding only.
    Cylinder c = cylinder(3.0, {10, 20, 30}, 24, 3);
    nm::Mesh m = c.mesh;
    nm::computeTangentFrames(m);
    std::vector<glm::dvec3> sum(m.vertexCount(), glm::dvec3(0));
    for (std::size_t t = 0; t < c.mesh.triangleCount(); ++t) {
        const std::uint32_t* tri = &c.mesh.indices[3 * t];
        const glm::dvec3 p0(c.mesh.positions[tri[0]]), p1(c.mesh.positions[tri[1]]), p2(c.mesh.positions[tri[2]]);
        const glm::dvec2 u0(c.mesh.uvs[tri[0]]), u1(c.mesh.uvs[tri[1]]), u2(c.mesh.uvs[tri[2]]);
        const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
        const glm::dvec2 d1 = u1 - u0, d2 = u2 - u0;
        const glm::dvec3 tangent = glm::normalize((e1 * d2.y - e2 * d1.y) / (d1.x * d2.y - d2.x * d1.y));
        const glm::dvec3 corners[3] = {p0, p1, p2};
        for (int k = 0; k < 3; ++k)
            sum[tri[k]] += angleBetween(corners[(k + 1) % 3] - corners[k], corners[(k + 2) % 3] - corners[k]) * tangent;
    }
    double worst = 0;
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        const glm::dvec3 n = glm::normalize(glm::dvec3(c.mesh.normals[v]));
        const glm::dvec3 expected = glm::normalize(sum[v] - n * glm::dot(n, sum[v]));
        worst = std::max(worst, angleBetween(glm::dvec3(glm::vec3(m.tangents[v])), expected));
    }
    EXPECT_LT(worst, 2e-7) << "float rounding of a unit vector is ~6e-8 per component";
}
