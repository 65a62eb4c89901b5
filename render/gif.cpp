// Animated GIF: a global palette by median cut of the first frame, a colour lookup table,
// ordered (Bayer) dithering, LZW, and only the changed rectangle of each frame.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "internal.hpp"

namespace klimt::render::detail {

namespace {

constexpr int kBins = 32 * 32 * 32;  // 5 bits per channel

int bin_of(int r, int g, int b) { return ((r >> 3) << 10) | ((g >> 3) << 5) | (b >> 3); }

// Median cut over the 5-bit histogram: repeatedly split the box with the most pixels times
// spread along its longest axis at its weighted median.
std::vector<std::array<std::uint8_t, 3>> median_cut(const std::vector<std::uint32_t>& hist, int colors) {
  struct Box {
    std::vector<int> bins;
    std::uint64_t count = 0;
    int axis = 0, spread = 0;
  };
  auto measure = [&hist](Box& box) {
    int lo[3] = {31, 31, 31}, hi[3] = {0, 0, 0};
    box.count = 0;
    for (int b : box.bins) {
      const int c[3] = {b >> 10, (b >> 5) & 31, b & 31};
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], c[k]), hi[k] = std::max(hi[k], c[k]);
      box.count += hist[b];
    }
    box.axis = 0;
    for (int k = 1; k < 3; ++k)
      if (hi[k] - lo[k] > hi[box.axis] - lo[box.axis]) box.axis = k;
    box.spread = hi[box.axis] - lo[box.axis];
  };
  std::vector<Box> boxes(1);
  for (int b = 0; b < kBins; ++b)
    if (hist[b]) boxes[0].bins.push_back(b);
  if (boxes[0].bins.empty()) boxes[0].bins.push_back(0);
  measure(boxes[0]);
  while (static_cast<int>(boxes.size()) < colors) {
    int best = -1;
    double best_score = 0;
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      const double score = static_cast<double>(boxes[i].count) * boxes[i].spread;
      if (boxes[i].bins.size() > 1 && boxes[i].spread > 0 && score > best_score) best = static_cast<int>(i), best_score = score;
    }
    if (best < 0) break;
    Box& box = boxes[best];
    const int shift = box.axis == 0 ? 10 : (box.axis == 1 ? 5 : 0);
    std::sort(box.bins.begin(), box.bins.end(), [shift](int a, int b) {
      const int ca = (a >> shift) & 31, cb = (b >> shift) & 31;
      return ca != cb ? ca < cb : a < b;
    });
    std::uint64_t acc = 0;
    std::size_t cut = 1;
    for (std::size_t i = 0; i + 1 < box.bins.size(); ++i) {
      acc += hist[box.bins[i]];
      cut = i + 1;
      if (acc * 2 >= box.count) break;
    }
    Box other;
    other.bins.assign(box.bins.begin() + static_cast<std::ptrdiff_t>(cut), box.bins.end());
    box.bins.resize(cut);
    measure(box);
    measure(other);
    boxes.push_back(std::move(other));
  }
  std::vector<std::array<std::uint8_t, 3>> palette;
  for (const Box& box : boxes) {
    double sum[3] = {0, 0, 0}, n = 0;
    for (int b : box.bins) {
      const double w = std::max<std::uint32_t>(hist[b], 1);
      sum[0] += w * ((b >> 10) * 8 + 4), sum[1] += w * (((b >> 5) & 31) * 8 + 4), sum[2] += w * ((b & 31) * 8 + 4);
      n += w;
    }
    palette.push_back({static_cast<std::uint8_t>(std::lround(sum[0] / n)), static_cast<std::uint8_t>(std::lround(sum[1] / n)),
                       static_cast<std::uint8_t>(std::lround(sum[2] / n))});
  }
  while (palette.size() < 256) palette.push_back({0, 0, 0});
  return palette;
}

// Codes of variable width packed little-endian into 255-byte sub-blocks.
class BitWriter {
 public:
  explicit BitWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  void code(std::uint32_t value, int bits) {
    acc_ |= value << nbits_;
    nbits_ += bits;
    while (nbits_ >= 8) {
      byte(static_cast<std::uint8_t>(acc_ & 0xff));
      acc_ >>= 8;
      nbits_ -= 8;
    }
  }
  void finish() {
    if (nbits_ > 0) byte(static_cast<std::uint8_t>(acc_ & 0xff));
    acc_ = 0, nbits_ = 0;
    flush_block();
    out_.push_back(0);  // block terminator
  }

 private:
  void byte(std::uint8_t b) {
    block_[len_++] = b;
    if (len_ == 255) flush_block();
  }
  void flush_block() {
    if (!len_) return;
    out_.push_back(static_cast<std::uint8_t>(len_));
    out_.insert(out_.end(), block_, block_ + len_);
    len_ = 0;
  }
  std::vector<std::uint8_t>& out_;
  std::uint32_t acc_ = 0;
  int nbits_ = 0;
  std::uint8_t block_[255];
  int len_ = 0;
};

// GIF's LZW with 8-bit symbols: the dictionary (prefix code, symbol) -> code in an open-addressing
// hash table, cleared when 4095 codes are in use.
void lzw(const std::uint8_t* data, std::size_t n, std::vector<std::uint8_t>& out) {
  constexpr int kMin = 8;
  constexpr std::uint32_t kClear = 1u << kMin, kEnd = kClear + 1;
  constexpr std::size_t kTable = 8192;
  std::vector<std::int32_t> keys(kTable, -1);
  std::vector<std::uint16_t> codes(kTable, 0);
  out.push_back(kMin);
  BitWriter bits(out);
  int size = kMin + 1;
  std::uint32_t max_code = kEnd;
  bits.code(kClear, size);
  std::int32_t cur = -1;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t next = data[i];
    if (cur < 0) {
      cur = static_cast<std::int32_t>(next);
      continue;
    }
    const std::int32_t key = (cur << 8) | static_cast<std::int32_t>(next);
    std::size_t h = (static_cast<std::uint32_t>(key) * 2654435761u) & (kTable - 1);
    while (keys[h] != -1 && keys[h] != key) h = (h + 1) & (kTable - 1);
    if (keys[h] == key) {
      cur = codes[h];
      continue;
    }
    bits.code(static_cast<std::uint32_t>(cur), size);
    keys[h] = key;
    codes[h] = static_cast<std::uint16_t>(++max_code);
    if (max_code >= (1u << size)) ++size;
    if (max_code == 4095) {
      bits.code(kClear, size);
      std::fill(keys.begin(), keys.end(), -1);
      size = kMin + 1;
      max_code = kEnd;
    }
    cur = static_cast<std::int32_t>(next);
  }
  if (cur >= 0) bits.code(static_cast<std::uint32_t>(cur), size);
  bits.code(kClear, size);
  bits.code(kEnd, kMin + 1);
  bits.finish();
}

void put16(std::vector<std::uint8_t>& out, int v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xff));
  out.push_back(static_cast<std::uint8_t>((v >> 8) & 0xff));
}

// 4x4 Bayer matrix, thresholds 0..15.
constexpr int kBayer[4][4] = {{0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};

}  // namespace

struct GifEncoder::State {
  std::FILE* file = nullptr;
  int width = 0, height = 0;
  double fps = 30;
  bool ok = true;
  std::vector<std::array<std::uint8_t, 3>> palette;
  std::vector<std::uint8_t> lut;  // 5-bit colour -> palette index
  std::vector<std::uint8_t> previous, current;  // palette indices of whole frames
  int frames = 0;
  // The frame waiting to be written (its delay grows while identical frames follow).
  bool pending = false;
  int px0 = 0, py0 = 0, px1 = 0, py1 = 0;
  std::vector<std::uint8_t> pending_pixels;
  int pending_start = 0;  // index of its first video frame

  void write(const std::vector<std::uint8_t>& bytes) {
    if (ok && !bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file) != bytes.size()) ok = false;
  }
  void start(const Image& first) {
    std::vector<std::uint32_t> hist(kBins, 0);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const std::uint8_t* p = first.at(x, y);
        ++hist[bin_of(p[0], p[1], p[2])];
      }
    palette = median_cut(hist, 256);
    lut.resize(kBins);
    for (int b = 0; b < kBins; ++b) {
      const int c[3] = {(b >> 10) * 8 + 4, ((b >> 5) & 31) * 8 + 4, (b & 31) * 8 + 4};
      int best = 0, best_d = 1 << 30;
      for (int i = 0; i < 256; ++i) {
        const int dr = c[0] - palette[i][0], dg = c[1] - palette[i][1], db = c[2] - palette[i][2];
        const int d = 3 * dr * dr + 4 * dg * dg + 2 * db * db;
        if (d < best_d) best = i, best_d = d;
      }
      lut[b] = static_cast<std::uint8_t>(best);
    }
    std::vector<std::uint8_t> out = {'G', 'I', 'F', '8', '9', 'a'};
    put16(out, width);
    put16(out, height);
    out.insert(out.end(), {0xF7, 0, 0});  // global table of 256 colours
    for (const auto& c : palette) out.insert(out.end(), c.begin(), c.end());
    // Loop forever (NETSCAPE2.0 application extension).
    out.insert(out.end(), {0x21, 0xFF, 0x0B, 'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0', 0x03, 0x01, 0, 0, 0});
    write(out);
  }
  int centiseconds(int frame) const { return static_cast<int>(std::lround(100.0 * frame / fps)); }
  void flush_pending(int end_frame) {
    if (!pending) return;
    std::vector<std::uint8_t> out;
    const int delay = std::max(1, centiseconds(end_frame) - centiseconds(pending_start));
    out.insert(out.end(), {0x21, 0xF9, 0x04, 0x04});  // graphic control: keep the previous image
    put16(out, std::min(delay, 65535));
    out.insert(out.end(), {0, 0});
    out.push_back(0x2C);
    put16(out, px0);
    put16(out, py0);
    put16(out, px1 - px0);
    put16(out, py1 - py0);
    out.push_back(0);
    lzw(pending_pixels.data(), pending_pixels.size(), out);
    write(out);
    pending = false;
  }
};

GifEncoder::GifEncoder(std::FILE* file, int width, int height, double fps) : state_(std::make_unique<State>()) {
  state_->file = file;
  state_->width = width;
  state_->height = height;
  state_->fps = fps;
}

GifEncoder::~GifEncoder() = default;

void GifEncoder::add(const Image& image) {
  State& s = *state_;
  if (s.frames == 0) s.start(image);
  s.current.resize(static_cast<std::size_t>(s.width) * s.height);
  for (int y = 0; y < s.height; ++y) {
    std::uint8_t* dst = s.current.data() + static_cast<std::size_t>(y) * s.width;
    for (int x = 0; x < s.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      const int t = kBayer[y & 3][x & 3] - 8;  // -8..7: about half a 5-bit step either way
      auto q = [t](int v) { return std::clamp(v + (t >> 1), 0, 255); };
      dst[x] = s.lut[bin_of(q(p[0]), q(p[1]), q(p[2]))];
    }
  }
  // The rectangle that changed (the whole frame at first).
  int x0 = 0, y0 = 0, x1 = s.width, y1 = s.height;
  if (s.frames > 0) {
    x0 = s.width, y0 = s.height, x1 = 0, y1 = 0;
    for (int y = 0; y < s.height; ++y) {
      const std::uint8_t* a = s.current.data() + static_cast<std::size_t>(y) * s.width;
      const std::uint8_t* b = s.previous.data() + static_cast<std::size_t>(y) * s.width;
      if (std::memcmp(a, b, static_cast<std::size_t>(s.width)) == 0) continue;
      y0 = std::min(y0, y), y1 = y + 1;
      int l = 0, r = s.width - 1;
      while (a[l] == b[l]) ++l;
      while (a[r] == b[r]) --r;
      x0 = std::min(x0, l), x1 = std::max(x1, r + 1);
    }
  }
  if (x1 > x0 && y1 > y0) {
    s.flush_pending(s.frames);
    s.pending = true;
    s.pending_start = s.frames;
    s.px0 = x0, s.py0 = y0, s.px1 = x1, s.py1 = y1;
    s.pending_pixels.clear();
    for (int y = y0; y < y1; ++y) {
      const std::uint8_t* row = s.current.data() + static_cast<std::size_t>(y) * s.width;
      s.pending_pixels.insert(s.pending_pixels.end(), row + x0, row + x1);
    }
    s.previous.swap(s.current);
  }
  ++s.frames;
}

bool GifEncoder::finish() {
  State& s = *state_;
  if (s.frames == 0) {
    // No frames: a valid one-pixel image keeps the file well-formed.
    Image black(s.width, s.height, 3);
    add(black);
  }
  s.flush_pending(s.frames);
  s.write({0x3B});
  return s.ok;
}

}  // namespace klimt::render::detail
