#pragma once
// Small procedural meshes with known geometry for the geometry tests.
#include "core/mesh.h"

namespace nm::test {

// Unit sphere from latitude/longitude rings. With splitSeam the vertices on the longitude-0
// seam (and at the poles) are duplicated, as a uv-mapped sphere's would be.
Mesh uvSphere(int segments, int rings, bool splitSeam);

// An n x n quad grid over [0,1]^2 at z = height(x, y), triangulated; an open mesh with a border.
Mesh grid(int n, float (*height)(float x, float y) = nullptr);

// A closed cube [-1,1]^3 with each face an n x n grid; faces share their edge vertices.
Mesh cube(int n);

// A closed torus (major radius 1, minor radius r).
Mesh torus(int segments, int sides, float r);

}  // namespace nm::test
