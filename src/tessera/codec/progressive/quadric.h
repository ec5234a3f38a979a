// Garland & Heckbert (1997) error quadric: Q(p) = sum of w (n.p + d)^2 over accumulated planes, stored as the
// symmetric 3x3 matrix A, the vector b and the constant c (Q(p) = p.Ap + 2 b.p + c). Shared by the simplifier
// (simplify.cpp) and the progressive encoder (progressive_encoder.cpp). O(1) per operation.
#pragma once

#include "tessera/core/vec.h"

namespace tessera {

struct Quadric {
  double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0, b0 = 0, b1 = 0, b2 = 0, c = 0;

  void add_plane(const Vec3d& n, double d, double w) {
    a00 += w * n.x * n.x; a01 += w * n.x * n.y; a02 += w * n.x * n.z;
    a11 += w * n.y * n.y; a12 += w * n.y * n.z; a22 += w * n.z * n.z;
    b0 += w * n.x * d; b1 += w * n.y * d; b2 += w * n.z * d;
    c += w * d * d;
  }
  Quadric& operator+=(const Quadric& o) {
    a00 += o.a00; a01 += o.a01; a02 += o.a02; a11 += o.a11; a12 += o.a12; a22 += o.a22;
    b0 += o.b0; b1 += o.b1; b2 += o.b2; c += o.c;
    return *this;
  }
  friend Quadric operator+(Quadric a, const Quadric& b) { return a += b; }
  // A p (the linear part).
  Vec3d apply(const Vec3d& p) const {
    return {a00 * p.x + a01 * p.y + a02 * p.z, a01 * p.x + a11 * p.y + a12 * p.z, a02 * p.x + a12 * p.y + a22 * p.z};
  }
  double eval(const Vec3d& p) const {
    const Vec3d ap = apply(p);
    return dot(p, ap) + 2.0 * (b0 * p.x + b1 * p.y + b2 * p.z) + c;
  }
};

}  // namespace tessera
