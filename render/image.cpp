// Images: PNG files (libpng's simplified API), comparison, and text drawn with the built-in font.
#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "internal.hpp"
#include "klimt/error.hpp"

namespace klimt::render {

Image::Image(int w, int h, int c) : width(w), height(h), channels(c) {
  if (w < 0 || h < 0 || (c != 3 && c != 4))
    throw Error("render::Image: bad size " + std::to_string(w) + "x" + std::to_string(h) + "x" + std::to_string(c));
  pixels.assign(static_cast<std::size_t>(w) * h * c, 0);
}

namespace detail {

std::string temporary_path(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
}

namespace {
// libpng's description of an image to write, after checking that it is one: `what` names it in
// the error (a path, or the caller).
png_image png_header(const Image& image, bool fast, const std::string& what) {
  if (image.width < 1 || image.height < 1 || (image.channels != 3 && image.channels != 4) ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
    throw Error(what + ": cannot write an empty or inconsistent image");
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = image.channels == 4 ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
  if (fast) png.flags |= PNG_IMAGE_FLAG_FAST;
  return png;
}
}  // namespace

void write_png(const Image& image, const std::string& path, bool fast) {
  png_image png = png_header(image, fast, path);
  const std::string tmp = temporary_path(path);
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
  const int ok = png_image_write_to_stdio(&png, f, 0, image.pixels.data(), 0, nullptr);
  const std::string message = png.message;
  png_image_free(&png);
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot write the PNG (" + (ok ? std::string(std::strerror(errno)) : message) + ")");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot write (" + ec.message() + ")");
  }
}

}  // namespace detail

void write_png(const Image& image, const std::string& path) { detail::write_png(image, path, false); }

std::string encode_png(const Image& image) {
  png_image png = detail::png_header(image, true, "encode_png");
  // First the size, then the bytes (libpng's simplified API writes to memory in two calls).
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.pixels.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw Error("encode_png: " + message);
  }
  std::string out(size, '\0');
  const int ok = png_image_write_to_memory(&png, out.data(), &size, 0, image.pixels.data(), 0, nullptr);
  const std::string message = png.message;
  png_image_free(&png);
  if (!ok) throw Error("encode_png: " + message);
  out.resize(size);
  return out;
}

Image read_png(const std::string& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    const std::string message = png.message;
    png_image_free(&png);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw Error(path + ": no such file");
    throw Error(path + ": not a readable PNG (" + message + ")");
  }
  const bool alpha = (png.format & PNG_FORMAT_FLAG_ALPHA) != 0;
  png.format = alpha ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
  Image image(static_cast<int>(png.width), static_cast<int>(png.height), alpha ? 4 : 3);
  if (!png_image_finish_read(&png, nullptr, image.pixels.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw Error(path + ": not a readable PNG (" + message + ")");
  }
  return image;
}

ImageDifference compare_images(const Image& a, const Image& b, int threshold) {
  if (a.width != b.width || a.height != b.height)
    throw Error("compare_images: sizes differ (" + std::to_string(a.width) + "x" + std::to_string(a.height) + " and " +
                std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
  ImageDifference d;
  const std::size_t n = static_cast<std::size_t>(a.width) * a.height;
  if (n == 0) return d;
  double sum[3] = {0, 0, 0};
  std::size_t over = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = a.pixels.data() + i * a.channels;
    const std::uint8_t* q = b.pixels.data() + i * b.channels;
    int worst = 0;
    for (int c = 0; c < 3; ++c) {
      const int diff = std::abs(static_cast<int>(p[c]) - static_cast<int>(q[c]));
      sum[c] += diff;
      worst = std::max(worst, diff);
    }
    d.max_abs = std::max(d.max_abs, worst);
    if (worst > threshold) ++over;
  }
  d.mean_abs = std::max({sum[0], sum[1], sum[2]}) / static_cast<double>(n);
  d.fraction_over = static_cast<double>(over) / static_cast<double>(n);
  return d;
}

void draw_text(Image& image, int x, int y, const std::string& text, int scale, const Eigen::Vector4d& rgba) {
  if (text.empty() || image.pixels.empty()) return;
  scale = std::max(1, scale);
  const int pad = scale;
  const int w = static_cast<int>(text.size()) * (detail::kGlyphWidth + 1) * scale - scale + 2 * pad;
  const int h = detail::kGlyphHeight * scale + 2 * pad;
  auto blend = [&image](int px, int py, const double* c, double alpha) {
    if (px < 0 || py < 0 || px >= image.width || py >= image.height) return;
    std::uint8_t* p = image.at(px, py);
    for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>(std::lround(p[k] * (1 - alpha) + 255.0 * c[k] * alpha));
  };
  // A translucent dark box behind the text keeps it readable on any background.
  const double dark[3] = {0.08, 0.09, 0.11};
  for (int py = y - pad; py < y - pad + h; ++py)
    for (int px = x - pad; px < x - pad + w; ++px) blend(px, py, dark, 0.62);
  const double ink[3] = {rgba[0], rgba[1], rgba[2]};
  const double alpha = std::clamp(rgba[3], 0.0, 1.0);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto& g = detail::glyph(text[i]);
    const int gx = x + static_cast<int>(i) * (detail::kGlyphWidth + 1) * scale;
    for (int row = 0; row < detail::kGlyphHeight; ++row)
      for (int col = 0; col < detail::kGlyphWidth; ++col) {
        if (!(g[row] & (1 << (detail::kGlyphWidth - 1 - col)))) continue;
        for (int sy = 0; sy < scale; ++sy)
          for (int sx = 0; sx < scale; ++sx) blend(gx + col * scale + sx, y + row * scale + sy, ink, alpha);
      }
  }
}

}  // namespace klimt::render
