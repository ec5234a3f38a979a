// Procedural test meshes with exactly known topology (used by tests, benchmarks and the demo).
//
// Every generator returns a valid Mesh; counts are stated next to each so tests can assert them exactly.
#pragma once

#include <cstdint>

#include "tessera/core/mesh.h"

namespace tessera::gen {

// Icosahedron refined `level` times by 1:4 midpoint subdivision, vertices projected on the sphere of `radius`.
// V = 10*4^level + 2, F = 20*4^level, closed, genus 0, outward (CCW) orientation.
Mesh icosphere(int level, float radius = 1.0f);

// Torus of major radius R, minor radius r, (nu x nv) grid of quads split into triangles.
// V = nu*nv, F = 2*nu*nv, closed, genus 1. Requires nu, nv >= 3.
Mesh torus(int nu, int nv, float R = 1.0f, float r = 0.35f);

// Closed orientable triangle surface of genus g >= 0 (a slab with g holes punched through it, triangulated).
// Euler characteristic 2 - 2g. `resolution` >= 1 scales the triangle count.
Mesh genus_surface(int g, int resolution = 4);

// (nx x ny) grid of unit-spaced vertices in the z = 0 plane, each cell split into two triangles.
// V = nx*ny, F = 2*(nx-1)*(ny-1), one boundary loop with 2*(nx-1)+2*(ny-1) edges. Requires nx, ny >= 2.
Mesh grid(int nx, int ny, float spacing = 1.0f);

// Unit cube of 6 quads: V = 8, F = 6, E = 12, closed, genus 0.
Mesh cube_quads();

// Catmull-Clark subdivided cube, `levels` >= 0 times (all quads): F = 6*4^levels, V = F + 2, closed, genus 0.
Mesh catmull_clark_cube(int levels);

// Two tetrahedra sharing exactly one vertex: V = 7, F = 8, two components, one non-manifold vertex.
Mesh two_parts_one_vertex();

// Three triangles sharing one edge (a "fin"): V = 5, F = 3, one non-manifold edge.
Mesh fin();

// `n` random triangles with independent uniform vertices in [0,1]^3 (triangle soup): V = 3n, F = n.
Mesh triangle_soup(std::uint32_t n, std::uint64_t seed = 1);

}  // namespace tessera::gen
