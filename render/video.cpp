// Videos: MP4 (H.264 through libavcodec/libavformat/libswscale, in-process), animated GIF
// (gif.cpp), and numbered PNG sequences. Files appear atomically at finish().
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "internal.hpp"
#include "klimt/error.hpp"

namespace klimt::render {

namespace {

std::string av_error(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Finds the one %d / %0Nd conversion of a sequence pattern in its file name: {begin, end, width}.
// Returns false unless there is exactly one (%% is a literal percent sign).
bool find_conversion(const std::string& pattern, std::size_t& begin, std::size_t& end, int& width) {
  int found = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    int w = 0;
    while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])) && w < 100)
      w = w * 10 + (pattern[j++] - '0');
    if (j >= pattern.size() || pattern[j] != 'd') return false;
    begin = i, end = j + 1, width = w;
    ++found;
    i = j;
  }
  return found == 1;
}

}  // namespace

VideoFormat video_format(const std::string& path) {
  const std::string l = lower(path);
  std::size_t b = 0, e = 0;
  int w = 0;
  if (ends_with(l, ".png") && find_conversion(path, b, e, w)) return VideoFormat::PngSequence;
  if (ends_with(l, ".mp4")) return VideoFormat::Mp4;
  if (ends_with(l, ".gif")) return VideoFormat::Gif;
  throw Error(path + ": unknown video format (expected .mp4, .gif, or a PNG sequence pattern such as frame_%04d.png)");
}

std::string sequence_path(const std::string& pattern, int index) {
  std::size_t b = 0, e = 0;
  int width = 0;
  if (!find_conversion(pattern, b, e, width))
    throw Error(pattern + ": a PNG sequence pattern needs exactly one %d conversion, such as frame_%04d.png");
  std::string number = std::to_string(index);
  if (static_cast<int>(number.size()) < width) number.insert(0, static_cast<std::size_t>(width) - number.size(), '0');
  std::string out;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (i == b) {
      out += number;
      i = e - 1;
    } else if (pattern[i] == '%' && i + 1 < pattern.size() && pattern[i + 1] == '%') {
      out += '%';
      ++i;
    } else {
      out += pattern[i];
    }
  }
  return out;
}

// ---- The writer ------------------------------------------------------------------------------

struct VideoWriter::Impl {
  std::string path, tmp;
  VideoFormat format = VideoFormat::Mp4;
  int width = 0, height = 0;
  VideoOptions options;
  int frames = 0;
  bool finished = false;

  // MP4
  AVFormatContext* fmt = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  int sws_channels = 0;
  int enc_width = 0, enc_height = 0;
  std::vector<std::uint8_t> padded;

  // GIF
  std::FILE* gif_file = nullptr;
  std::unique_ptr<detail::GifEncoder> gif;

  Impl(const std::string& p, int w, int h, const VideoOptions& o);
  ~Impl() { abandon(); }
  void open_mp4();
  void add_mp4(const Image& image);
  void drain();
  void close_mp4();
  void free_mp4();
  void abandon();
  void fail(const std::string& what) {
    abandon();
    finished = true;
    throw Error(path + ": " + what);
  }
};

VideoWriter::Impl::Impl(const std::string& p, int w, int h, const VideoOptions& o)
    : path(p), format(video_format(p)), width(w), height(h), options(o) {
  if (w < 1 || h < 1 || w > 16384 || h > 16384)
    throw Error(path + ": video size " + std::to_string(w) + "x" + std::to_string(h) + " is not 1 to 16384 a side");
  if (!(options.fps > 0) || !std::isfinite(options.fps) || options.fps > 1000)
    throw Error(path + ": frame rate " + format_number(options.fps) + " is not in (0, 1000]");
  if (format == VideoFormat::PngSequence) {
    const std::filesystem::path dir = std::filesystem::path(sequence_path(path, 0)).parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
      throw Error(path + ": no folder " + dir.string() + " to write the sequence into");
    return;
  }
  tmp = detail::temporary_path(path);
  if (format == VideoFormat::Gif) {
    if (w > 65535 || h > 65535) throw Error(path + ": GIF images are at most 65535 pixels a side");
    gif_file = std::fopen(tmp.c_str(), "wb");
    if (!gif_file) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
    gif = std::make_unique<detail::GifEncoder>(gif_file, w, h, options.fps);
    return;
  }
  open_mp4();
}

void VideoWriter::Impl::open_mp4() {
  // libx264 talks a lot at the default level; keep errors only, unless the caller chose a level.
  if (av_log_get_level() == AV_LOG_INFO) av_log_set_level(AV_LOG_ERROR);
  enc_width = (width + 1) & ~1;
  enc_height = (height + 1) & ~1;
  int rc = avformat_alloc_output_context2(&fmt, nullptr, "mp4", tmp.c_str());
  if (rc < 0 || !fmt) fail("cannot start an MP4 file (" + av_error(rc) + ")");
  const AVCodec* enc = avcodec_find_encoder_by_name("libx264");
  if (!enc) enc = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!enc) fail("no H.264 encoder in this libavcodec (Debian: libavcodec59 with libx264)");
  stream = avformat_new_stream(fmt, nullptr);
  codec = avcodec_alloc_context3(enc);
  if (!stream || !codec) fail("out of memory starting the encoder");
  const AVRational rate = av_d2q(options.fps, 100000);
  codec->width = enc_width;
  codec->height = enc_height;
  codec->time_base = av_inv_q(rate);
  codec->framerate = rate;
  codec->pix_fmt = AV_PIX_FMT_YUV420P;
  codec->gop_size = std::max(1, static_cast<int>(std::lround(options.fps * 2)));
  codec->colorspace = AVCOL_SPC_BT709;
  codec->color_primaries = AVCOL_PRI_BT709;
  codec->color_trc = AVCOL_TRC_BT709;
  codec->color_range = AVCOL_RANGE_MPEG;
  if (fmt->oformat->flags & AVFMT_GLOBALHEADER) codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  codec->thread_count = 0;  // x264 picks its threads from the cores (libavcodec's default is one)
  if (std::strcmp(enc->name, "libx264") == 0) {
    av_opt_set(codec->priv_data, "preset", options.preset.c_str(), 0);
    av_opt_set(codec->priv_data, "crf", std::to_string(std::clamp(options.crf, 0, 51)).c_str(), 0);
  }
  rc = avcodec_open2(codec, enc, nullptr);
  if (rc < 0) fail("cannot open the H.264 encoder (" + av_error(rc) + ")");
  rc = avcodec_parameters_from_context(stream->codecpar, codec);
  if (rc < 0) fail("cannot set the stream parameters (" + av_error(rc) + ")");
  stream->time_base = codec->time_base;
  stream->avg_frame_rate = rate;
  rc = avio_open(&fmt->pb, tmp.c_str(), AVIO_FLAG_WRITE);
  if (rc < 0) fail("cannot write (" + av_error(rc) + ")");
  AVDictionary* opts = nullptr;
  av_dict_set(&opts, "movflags", "+faststart", 0);  // index first: plays while downloading
  rc = avformat_write_header(fmt, &opts);
  av_dict_free(&opts);
  if (rc < 0) fail("cannot write the MP4 header (" + av_error(rc) + ")");
  frame = av_frame_alloc();
  packet = av_packet_alloc();
  if (!frame || !packet) fail("out of memory starting the encoder");
  frame->format = codec->pix_fmt;
  frame->width = enc_width;
  frame->height = enc_height;
  rc = av_frame_get_buffer(frame, 0);
  if (rc < 0) fail("cannot allocate a video frame (" + av_error(rc) + ")");
}

void VideoWriter::Impl::add_mp4(const Image& image) {
  const std::uint8_t* src = image.pixels.data();
  int stride = image.width * image.channels;
  if (enc_width != width || enc_height != height) {
    // Odd size: repeat the last column and row up to the even size H.264 needs.
    const int c = image.channels;
    padded.resize(static_cast<std::size_t>(enc_width) * enc_height * c);
    for (int y = 0; y < enc_height; ++y) {
      const std::uint8_t* row = image.pixels.data() + static_cast<std::size_t>(std::min(y, height - 1)) * width * c;
      std::uint8_t* dst = padded.data() + static_cast<std::size_t>(y) * enc_width * c;
      std::memcpy(dst, row, static_cast<std::size_t>(width) * c);
      if (enc_width != width) std::memcpy(dst + static_cast<std::size_t>(width) * c, row + static_cast<std::size_t>(width - 1) * c, c);
    }
    src = padded.data();
    stride = enc_width * c;
  }
  if (!sws || sws_channels != image.channels) {
    sws_freeContext(sws);
    sws = sws_getContext(enc_width, enc_height, image.channels == 4 ? AV_PIX_FMT_RGBA : AV_PIX_FMT_RGB24, enc_width,
                         enc_height, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
    if (!sws) fail("cannot start the colour conversion");
    sws_setColorspaceDetails(sws, sws_getCoefficients(SWS_CS_DEFAULT), 1, sws_getCoefficients(SWS_CS_ITU709), 0, 0,
                             1 << 16, 1 << 16);
    sws_channels = image.channels;
  }
  int rc = av_frame_make_writable(frame);
  if (rc < 0) fail("cannot reuse the video frame (" + av_error(rc) + ")");
  const std::uint8_t* planes[1] = {src};
  const int strides[1] = {stride};
  sws_scale(sws, planes, strides, 0, enc_height, frame->data, frame->linesize);
  frame->pts = frames;
  rc = avcodec_send_frame(codec, frame);
  if (rc < 0) fail("cannot encode frame " + std::to_string(frames) + " (" + av_error(rc) + ")");
  drain();
}

void VideoWriter::Impl::drain() {
  for (;;) {
    const int rc = avcodec_receive_packet(codec, packet);
    if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
    if (rc < 0) fail("cannot encode (" + av_error(rc) + ")");
    av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
    packet->stream_index = stream->index;
    const int wrc = av_interleaved_write_frame(fmt, packet);
    av_packet_unref(packet);
    if (wrc < 0) fail("cannot write (" + av_error(wrc) + ")");
  }
}

void VideoWriter::Impl::close_mp4() {
  int rc = avcodec_send_frame(codec, nullptr);
  if (rc < 0) fail("cannot flush the encoder (" + av_error(rc) + ")");
  drain();
  rc = av_write_trailer(fmt);
  if (rc < 0) fail("cannot finish the MP4 (" + av_error(rc) + ")");
  rc = avio_closep(&fmt->pb);
  if (rc < 0) fail("cannot write (" + av_error(rc) + ")");
  free_mp4();
}

void VideoWriter::Impl::free_mp4() {
  sws_freeContext(sws);
  sws = nullptr;
  av_frame_free(&frame);
  av_packet_free(&packet);
  avcodec_free_context(&codec);
  if (fmt) {
    if (fmt->pb) avio_closep(&fmt->pb);
    avformat_free_context(fmt);
    fmt = nullptr;
  }
}

void VideoWriter::Impl::abandon() {
  if (finished) return;
  free_mp4();
  gif.reset();
  if (gif_file) {
    std::fclose(gif_file);
    gif_file = nullptr;
  }
  if (!tmp.empty()) std::remove(tmp.c_str());
}

VideoWriter::VideoWriter(const std::string& path, int width, int height, const VideoOptions& options)
    : impl_(std::make_unique<Impl>(path, width, height, options)) {}
VideoWriter::~VideoWriter() = default;
VideoWriter::VideoWriter(VideoWriter&&) noexcept = default;
VideoWriter& VideoWriter::operator=(VideoWriter&&) noexcept = default;

void VideoWriter::add(const Image& image) {
  Impl& v = *impl_;
  if (v.finished) throw Error(v.path + ": frame added after finish()");
  if (image.width != v.width || image.height != v.height || (image.channels != 3 && image.channels != 4) ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
    throw Error(v.path + ": frame of " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                ", the video is " + std::to_string(v.width) + "x" + std::to_string(v.height));
  switch (v.format) {
    case VideoFormat::Mp4:
      v.add_mp4(image);
      break;
    case VideoFormat::Gif:
      v.gif->add(image);
      break;
    case VideoFormat::PngSequence:
      detail::write_png(image, sequence_path(v.path, v.frames), true);
      break;
  }
  ++v.frames;
}

void VideoWriter::finish() {
  Impl& v = *impl_;
  if (v.finished) return;
  switch (v.format) {
    case VideoFormat::Mp4:
      v.close_mp4();
      break;
    case VideoFormat::Gif: {
      const bool ok = v.gif->finish();
      v.gif.reset();
      const bool closed = std::fclose(v.gif_file) == 0;
      v.gif_file = nullptr;
      if (!ok || !closed) v.fail(std::string("cannot write (") + std::strerror(errno) + ")");
      break;
    }
    case VideoFormat::PngSequence:
      break;
  }
  if (!v.tmp.empty()) {
    std::error_code ec;
    std::filesystem::rename(v.tmp, v.path, ec);
    if (ec) v.fail("cannot write (" + ec.message() + ")");
  }
  v.finished = true;
}

int VideoWriter::frames() const { return impl_->frames; }
VideoFormat VideoWriter::format() const { return impl_->format; }
const std::string& VideoWriter::path() const { return impl_->path; }

}  // namespace klimt::render
