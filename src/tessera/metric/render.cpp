// Z-buffer software rasteriser with Gouraud vertex colours and Lambert shading; PNG output through libpng.
//
// The textbook pipeline (e.g. Foley, van Dam et al., "Computer Graphics: Principles and Practice", ch. 3/15):
// orthographic view transform, per-triangle bounding box scan with edge functions evaluated at pixel centres
// (top-left fill convention not needed: overlapping pixels are settled by the depth test), perspective-free
// barycentric interpolation of depth, colour and normal, and a two-sided Lambert term with a headlight slightly
// above the view axis. Only what a distance-map picture needs: no clipping planes (the mesh is fitted into the
// view volume), no anti-aliasing.
#include "tessera/metric/render.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <limits>

namespace tessera::metric {

namespace {

struct Camera {
  Vec3d right, up, forward;
};

Camera camera_for(View v) {
  Vec3d f, u;
  switch (v) {
    case View::kX: f = {-1, 0, 0}, u = {0, 1, 0}; break;
    case View::kY: f = {0, -1, 0}, u = {0, 0, -1}; break;
    case View::kZ: f = {0, 0, -1}, u = {0, 1, 0}; break;
    case View::kIso: {
      f = Vec3d(-1, -1, -1) / std::sqrt(3.0);
      const Vec3d y{0, 1, 0};
      u = y - f * dot(y, f);
      u = u / norm(u);
      break;
    }
  }
  return {cross(f, u), u, f};
}

}  // namespace

Result<Image> render_mesh(const Mesh& mesh, const RenderOptions& options) {
  if (options.width < 1 || options.width > 16384 || options.height < 1 || options.height > 16384)
    return make_error(ErrorCode::kInvalidInput, "image size must be between 1 and 16384 pixels");
  TESSERA_TRY(mesh.validate());
  Image img;
  img.width = options.width;
  img.height = options.height;
  const std::size_t npix = static_cast<std::size_t>(img.width) * img.height;
  img.rgb.resize(npix * 3);
  for (std::size_t i = 0; i < npix; ++i)
    for (int k = 0; k < 3; ++k) img.rgb[3 * i + k] = options.background[k];
  if (mesh.num_vertices() == 0) return img;

  const Camera cam = camera_for(options.view);
  const auto pos = mesh.positions();
  const std::size_t nv = pos.size();
  // Project: screen x/y in pixels, depth along forward (smaller is nearer).
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const Vec3f& p : pos) {
    const Vec3d q(p);
    const double x = dot(q, cam.right), y = dot(q, cam.up);
    xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  }
  const double ext = std::max({xmax - xmin, ymax - ymin, 1e-30});
  const double scale = 0.92 * std::min(img.width, img.height) / ext;
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  std::vector<Vec3d> sp(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3d q(pos[i]);
    sp[i] = {0.5 * img.width + (dot(q, cam.right) - cx) * scale, 0.5 * img.height - (dot(q, cam.up) - cy) * scale,
             dot(q, cam.forward)};
  }
  const bool has_colors = mesh.vertex_colors().size() == nv;
  auto vcolor = [&](std::size_t v) {
    if (has_colors) {
      const auto& c = mesh.vertex_colors()[v];
      return Vec3d(c[0], c[1], c[2]);
    }
    return Vec3d(200, 200, 200);
  };
  // Vertex normals (area weighted) for smooth shading.
  std::vector<Vec3d> vn(nv);
  const auto fan = [&](auto&& fn) {
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      const auto vs = mesh.face(FaceId(static_cast<std::uint32_t>(f)));
      for (std::size_t k = 1; k + 1 < vs.size(); ++k) fn(vs[0].value, vs[k].value, vs[k + 1].value);
    }
  };
  fan([&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const Vec3d n = cross(Vec3d(pos[b]) - Vec3d(pos[a]), Vec3d(pos[c]) - Vec3d(pos[a]));
    vn[a] += n, vn[b] += n, vn[c] += n;
  });
  Vec3d light = -cam.forward + cam.up * 0.35 + cam.right * 0.2;
  light = light / norm(light);
  auto shade = [&](Vec3d n) {
    const double l = norm(n);
    if (!(l > 0)) return 0.6;
    return 0.22 + 0.78 * std::abs(dot(n / l, light));
  };
  std::vector<double> zbuf(npix, std::numeric_limits<double>::infinity());
  auto put = [&](int x, int y, double z, const Vec3d& col, double s) {
    const std::size_t i = static_cast<std::size_t>(y) * img.width + x;
    if (!(z < zbuf[i])) return;
    zbuf[i] = z;
    for (int k = 0; k < 3; ++k)
      img.rgb[3 * i + k] = static_cast<std::uint8_t>(std::lround(std::clamp(col[k] * s, 0.0, 255.0)));
  };
  if (mesh.num_faces() == 0) {
    for (std::size_t v = 0; v < nv; ++v) {
      const int x = static_cast<int>(sp[v].x), y = static_cast<int>(sp[v].y);
      if (x >= 0 && y >= 0 && x < img.width && y < img.height) put(x, y, sp[v].z, vcolor(v), 1.0);
    }
    return img;
  }
  fan([&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const Vec3d &p0 = sp[a], &p1 = sp[b], &p2 = sp[c];
    const double area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
    if (area == 0) return;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p0.x, p1.x, p2.x}))));
    const int x1 = std::min(img.width - 1, static_cast<int>(std::ceil(std::max({p0.x, p1.x, p2.x}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p0.y, p1.y, p2.y}))));
    const int y1 = std::min(img.height - 1, static_cast<int>(std::ceil(std::max({p0.y, p1.y, p2.y}))));
    const Vec3d fnormal = cross(Vec3d(pos[b]) - Vec3d(pos[a]), Vec3d(pos[c]) - Vec3d(pos[a]));
    const Vec3d c0 = vcolor(a), c1 = vcolor(b), c2 = vcolor(c);
    const double inv = 1.0 / area;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((p1.x - px) * (p2.y - py) - (p1.y - py) * (p2.x - px)) * inv;
        const double w1 = ((p2.x - px) * (p0.y - py) - (p2.y - py) * (p0.x - px)) * inv;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * p0.z + w1 * p1.z + w2 * p2.z;
        const Vec3d n = options.smooth ? vn[a] * w0 + vn[b] * w1 + vn[c] * w2 : fnormal;
        put(x, y, z, c0 * w0 + c1 * w1 + c2 * w2, shade(n));
      }
    }
  });
  return img;
}

namespace {

void png_append(png_structp png, png_bytep data, png_size_t len) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), len);
}
void png_noop_flush(png_structp) {}

}  // namespace

Result<std::string> encode_png(const Image& image) {
  if (image.width < 1 || image.height < 1 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
    return make_error(ErrorCode::kInvalidInput, "image buffer does not match its size");
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return make_error(ErrorCode::kInternal, "libpng: cannot create a write struct");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return make_error(ErrorCode::kInternal, "libpng: cannot create an info struct");
  }
  std::vector<png_bytep> rows(image.height);
  for (int y = 0; y < image.height; ++y)
    rows[y] = const_cast<png_bytep>(image.rgb.data() + static_cast<std::size_t>(y) * image.width * 3);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return make_error(ErrorCode::kInternal, "libpng: encoding failed");
  }
  png_set_write_fn(png, &out, png_append, png_noop_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 9);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

}  // namespace tessera::metric
