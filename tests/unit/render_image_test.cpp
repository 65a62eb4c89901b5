// Pictures and videos (render/renderer.cpp, image.cpp, video.cpp, gif.cpp): rendered robots
// against reviewed reference images, determinism, the context failing with a clear message, PNG
// round trips, and MP4/GIF/PNG-sequence files read back with libavformat.
//
// References: tests/data/render/*.png. After a change that is meant to alter the pictures, look
// at the new ones and regenerate with
//   KLIMT_UPDATE_REFERENCES=1 build/tests/render_tests --gtest_filter='RenderImage.Reference*'
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>
}

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/render.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace klimt;
using Eigen::Vector3d;

const std::string kPanda = "franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf";
const std::string kUr5 = "ur5/ur_description/urdf/ur5.urdf";

class RenderImage : public test::Fixture {};

// A folder of its own for the files a test writes, removed afterwards.
struct Scratch {
  fs::path path;
  explicit Scratch(const std::string& name)
      : path(fs::temp_directory_path() / ("klimt_render_img_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

struct Scene {
  Model model;
  Data data;
  render::Frame frame;
  Scene(const std::string& path, const std::vector<double>& q, const render::FrameOptions& options = {})
      : model(compile(load_robot(path))), data(model) {
    Eigen::VectorXd v = model.q_initial;
    for (std::size_t i = 0; i < q.size(); ++i) v[static_cast<Eigen::Index>(i)] = q[i];
    fk(model, data, v);
    frame = render::build_frame(model, data, options);
  }
};

// Compares with the reviewed reference (or writes it when KLIMT_UPDATE_REFERENCES is set):
// mean absolute difference under 2 per channel, under 1 % of the pixels off by more than 32.
void expect_like_reference(const render::Image& image, const std::string& name) {
  const std::string path = test::source_path("tests/data/render/" + name + ".png");
  if (std::getenv("KLIMT_UPDATE_REFERENCES")) {
    fs::create_directories(fs::path(path).parent_path());
    render::write_png(image, path);
    // Not a pass: a reference just written has not been reviewed.
    ADD_FAILURE() << "wrote " << path << ": look at it before committing";
    return;
  }
  ASSERT_TRUE(fs::exists(path)) << path << " missing; generate it with KLIMT_UPDATE_REFERENCES=1";
  const render::Image reference = render::read_png(path);
  const render::ImageDifference d = render::compare_images(image, reference);
  EXPECT_LT(d.mean_abs, 2.0) << name;
  EXPECT_LT(d.fraction_over, 0.01) << name;
  if (::testing::Test::HasFailure()) {
    const std::string got = (fs::temp_directory_path() / (name + "_got.png")).string();
    render::write_png(image, got);
    ADD_FAILURE() << "differs from " << path << " (mean " << d.mean_abs << ", " << 100 * d.fraction_over
                  << " % over 32); this run's picture: " << got;
  }
}

// Mean colour of a square of pixels.
Eigen::Vector3d mean_rgb(const render::Image& im, int cx, int cy, int r) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int y = std::max(0, cy - r); y <= std::min(im.height - 1, cy + r); ++y)
    for (int x = std::max(0, cx - r); x <= std::min(im.width - 1, cx + r); ++x, ++n)
      for (int c = 0; c < 3; ++c) sum[c] += im.at(x, y)[c];
  return sum / std::max(n, 1);
}

TEST_F(RenderImage, ReferencePanda) {
  Scene s(test::robot_path(kPanda), {0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.8, 0.03});
  render::Renderer r(320, 240);
  expect_like_reference(r.render(s.frame, render::auto_frame(s.frame, 320.0 / 240)), "panda");
}

TEST_F(RenderImage, ReferenceUr5WithOverlays) {
  render::FrameOptions options;
  options.tcp_axes = true;
  Scene s(test::robot_path(kUr5), {0.4, -1.2, 1.3, -1.6, -1.5, 0.3}, options);
  s.frame.add_trail({Vector3d(0.3, -0.3, 0.2), Vector3d(0.4, 0.0, 0.35), Vector3d(0.3, 0.3, 0.2)});
  render::Renderer r(320, 240);
  expect_like_reference(r.render(s.frame, render::auto_frame(s.frame, 320.0 / 240)), "ur5");
}

// CAD models (issue 12) with their real geometry: the PA10's VRML97 parts (Inline files, some
// without a header) and the Barrett WAM's Inventor V1.0 files (the fingers scaled by 0.001).
TEST_F(RenderImage, ReferenceCadPa10) {
  Scene s(std::string(KLIMT_SHARED_ROBOTS) + "/../cad/openhrp3_PA10/pa10.main.wrl", {0.5, 0.6, 0.0, 1.0, 0.3, 0.9, 0.0});
  take_warnings();
  render::Renderer r(320, 240);
  expect_like_reference(r.render(s.frame, render::auto_frame(s.frame, 320.0 / 240)), "cad_pa10");
}

TEST_F(RenderImage, ReferenceCadBarrettWam) {
  Scene s(std::string(KLIMT_SHARED_ROBOTS) + "/../cad/openrave_BarrettWAM/robots/barrettwam.robot.xml",
          {0.6, 0.4, 0.0, 0.9, 0.0, 0.6, 0.0, 0.2, 0.8, 0.8, 0.8});
  take_warnings();  // the file's finger inertias break the triangle inequality
  render::Renderer r(320, 240);
  expect_like_reference(r.render(s.frame, render::auto_frame(s.frame, 320.0 / 240)), "cad_barrett_wam");
}

TEST_F(RenderImage, ReferenceGeneratedGeometry) {
  Scene s(test::source_path("assets/robots/ur5_dh.yaml"), {0.3, -1.0, 1.2, -1.0, -1.5, 0.4});
  render::Renderer r(320, 240);
  expect_like_reference(r.render(s.frame, render::auto_frame(s.frame, 320.0 / 240)), "ur5_dh_generated");
}

TEST_F(RenderImage, SameInputSamePixels) {
  Scene s(test::robot_path(kUr5), {0.4, -1.2, 1.3, -1.6, -1.5, 0.3});
  const render::Camera camera = render::auto_frame(s.frame, 4.0 / 3);
  render::Renderer a(160, 120), b(160, 120);
  const render::Image first = a.render(s.frame, camera);
  render::Image again;
  a.render(s.frame, camera, again);
  EXPECT_EQ(first.pixels, again.pixels);
  EXPECT_EQ(b.render(s.frame, camera).pixels, first.pixels);
  // Meshes are uploaded once per renderer, whatever the number of pictures.
  const std::size_t uploaded = a.uploaded_meshes();
  for (int i = 0; i < 3; ++i) a.render(s.frame, camera, again);
  EXPECT_EQ(a.uploaded_meshes(), uploaded);
  // MSAA and no shadows are other pictures of the same scene.
  render::RenderOptions msaa;
  msaa.samples = 4;
  render::Renderer c(160, 120, msaa);
  const render::ImageDifference d = render::compare_images(c.render(s.frame, camera), first);
  EXPECT_GT(d.max_abs, 0);
  EXPECT_LT(d.mean_abs, 3.0);
}

// PNG bytes in memory (the server's pictures) read back as the same pixels as the picture.
TEST_F(RenderImage, EncodedPngReadsBackAsThePicture) {
  Scene s(test::robot_path(kUr5), {0.4, -1.2, 1.3, -1.6, -1.5, 0.3});
  render::Renderer r(160, 120);
  const render::Image picture = r.render(s.frame, render::auto_frame(s.frame, 4.0 / 3));
  const std::string bytes = render::encode_png(picture);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  const Scratch scratch("encode");
  const fs::path file = scratch.path / "p.png";
  std::ofstream(file, std::ios::binary) << bytes;
  const render::Image back = render::read_png(file.string());
  EXPECT_EQ(back.width, picture.width);
  EXPECT_EQ(back.channels, picture.channels);
  EXPECT_EQ(back.pixels, picture.pixels);
  EXPECT_THROW(render::encode_png(render::Image{}), Error);
}

TEST_F(RenderImage, LevelsOfDetailLookLikeTheFullMeshes) {
  Scene s(test::robot_path(kPanda), {0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.8, 0.03});
  const render::Camera camera = render::auto_frame(s.frame, 640.0 / 480);
  render::Renderer lod(640, 480);
  render::RenderOptions full_options;
  full_options.lod_pixels = 0;
  render::Renderer full(640, 480, full_options);
  const render::Image a = lod.render(s.frame, camera), b = full.render(s.frame, camera);
  std::size_t triangles = 0;
  for (const render::Item& item : s.frame.items) triangles += item.mesh ? item.mesh->triangles() : 0;
  EXPECT_EQ(full.last_stats().triangles, triangles);
  EXPECT_EQ(full.last_stats().shadow_triangles, triangles);
  EXPECT_LT(lod.last_stats().triangles, triangles * 2 / 3);
  EXPECT_LT(lod.last_stats().shadow_triangles, lod.last_stats().triangles);
  // Errors under a pixel (the default): the pictures differ by a fraction of a grey level on
  // average, and hardly a pixel by more than 32 (silhouettes and shadow edges shifted by less
  // than a pixel).
  const render::ImageDifference d = render::compare_images(a, b);
  EXPECT_GT(d.max_abs, 0);
  EXPECT_LT(d.mean_abs, 0.5);
  EXPECT_LT(d.fraction_over, 0.002);
  std::cout << "lod " << lod.last_stats().triangles << " / shadow " << lod.last_stats().shadow_triangles << " of "
            << triangles << " triangles; mean " << d.mean_abs << ", over 32: " << 100 * d.fraction_over << " %\n";
}

TEST_F(RenderImage, AKeptBackgroundAndKeptShadowsGiveTheSamePixels) {
  // The UR5 swinging under a fixed camera: its shadow moves over the ground. A renderer that keeps
  // the sky and ground and redraws only the shadowed part gives the pixels of one that draws all.
  Scene s(test::robot_path(kUr5), {0.4, -1.2, 1.3, -1.6, -1.5, 0.3});
  const render::Camera camera = render::auto_frame(s.frame, 4.0 / 3);
  render::RenderOptions every;
  every.keep_background = false;
  render::Renderer kept(320, 240), drawn(320, 240, every);
  Eigen::VectorXd q = s.model.q_initial;
  q << 0.4, -1.2, 1.3, -1.6, -1.5, 0.3;
  int reused = 0;
  render::Image first;
  for (int i = 0; i < 6; ++i) {
    q[0] += 0.06;
    q[1] += 0.02;
    fk(s.model, s.data, q);
    render::update_poses(s.frame, s.model, s.data);
    const render::Image a = kept.render(s.frame, camera), b = drawn.render(s.frame, camera);
    ASSERT_EQ(a.pixels, b.pixels) << "picture " << i;
    reused += kept.last_stats().background_reused ? 1 : 0;
    EXPECT_FALSE(drawn.last_stats().background_reused);
    if (i == 0) first = a;
  }
  EXPECT_GE(reused, 4);  // the stage stays while the arm swings
  // The base rests while the arm swings: its shadow was kept from an earlier picture and only
  // the moving links were drawn into the shadow map. A new renderer draws them all, and the same
  // pixels come out.
  render::Renderer fresh(320, 240);
  const render::Image last = fresh.render(s.frame, camera);
  EXPECT_EQ(last.pixels, kept.render(s.frame, camera).pixels);
  q[0] += 0.06;
  fk(s.model, s.data, q);
  render::update_poses(s.frame, s.model, s.data);
  kept.render(s.frame, camera);
  EXPECT_LT(kept.last_stats().shadow_triangles, fresh.last_stats().shadow_triangles);
  EXPECT_EQ(render::Renderer(320, 240).render(s.frame, camera).pixels, kept.render(s.frame, camera).pixels);
  // The shadow did move: the last picture is not the first.
  EXPECT_GT(render::compare_images(kept.render(s.frame, camera), first).fraction_over, 0.001);
  // A new camera draws the background again.
  kept.render(s.frame, render::Camera::orbit(camera.target, camera.distance(), camera.azimuth_deg() + 20,
                                              camera.elevation_deg()));
  EXPECT_FALSE(kept.last_stats().background_reused);
}

TEST_F(RenderImage, TheRobotIsWhereTheCameraLooksAndTheSkyAbove) {
  render::Frame frame;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Vector3d(0, 0, 0.5);
  frame.add_box(Vector3d(0.4, 0.4, 1.0), X, {0.9, 0.1, 0.1, 1});
  frame.add_sphere(0.15, Vector3d(0.6, 0, 0.15), {0.1, 0.2, 0.9, 1});
  const render::Camera camera = render::Camera::look_at(Vector3d(3, -1, 1.0), Vector3d(0, 0, 0.5));
  render::Renderer r(200, 150);
  const render::Image im = r.render(frame, camera);
  const auto p = render::project(camera, 200, 150, Vector3d(0, 0, 0.5));
  const Eigen::Vector3d box = mean_rgb(im, static_cast<int>(p->x()), static_cast<int>(p->y()), 2);
  EXPECT_GT(box[0], 1.5 * box[1]) << box.transpose();  // red
  const auto q = render::project(camera, 200, 150, Vector3d(0.6, 0, 0.15));
  const Eigen::Vector3d ball = mean_rgb(im, static_cast<int>(q->x()), static_cast<int>(q->y()), 1);
  EXPECT_GT(ball[2], 1.5 * ball[0]) << ball.transpose();  // blue
  // Top rows: sky, bluish and light; a point on the ground in the box's shadow is darker than one
  // in the sun.
  const Eigen::Vector3d sky = mean_rgb(im, 100, 2, 2);
  EXPECT_GT(sky[2], sky[0]);
  EXPECT_GT(sky.mean(), 150);
  // The box's shadow falls along the sunlight (-0.35, 0.45, -1), behind the box from this
  // camera: seen from the other side, ground at (-0.3, 0.4, 0) lies in it (the ray back to the
  // sun passes through the box at (-0.13, 0.18, 0.5)), ground at (-0.6, 1.0, 0) does not.
  const render::Camera back = render::Camera::look_at(Vector3d(-2.5, 3.0, 1.8), Vector3d(-0.3, 0.5, 0.2));
  const render::Image behind = r.render(frame, back);
  const auto in_shadow = render::project(back, 200, 150, Vector3d(-0.3, 0.4, 0));
  const auto in_sun = render::project(back, 200, 150, Vector3d(-0.6, 1.0, 0));
  ASSERT_TRUE(in_shadow && in_sun);
  const double dark = mean_rgb(behind, static_cast<int>(in_shadow->x()), static_cast<int>(in_shadow->y()), 1).mean();
  const double light = mean_rgb(behind, static_cast<int>(in_sun->x()), static_cast<int>(in_sun->y()), 1).mean();
  EXPECT_LT(dark, 0.8 * light) << dark << " in the shadow, " << light << " in the sun";
  // Without shadows the same ground is lit as the rest.
  render::RenderOptions no_shadows;
  no_shadows.shadow_map = -1;
  const render::Image flat = render::Renderer(200, 150, no_shadows).render(frame, back);
  const double unshaded = mean_rgb(flat, static_cast<int>(in_shadow->x()), static_cast<int>(in_shadow->y()), 1).mean();
  EXPECT_GT(unshaded, 0.95 * light) << unshaded;
}

TEST_F(RenderImage, OverlaysShow) {
  Scene s(test::robot_path(kUr5), {0.4, -1.2, 1.3, -1.6, -1.5, 0.3});
  const render::Camera camera = render::auto_frame(s.frame, 4.0 / 3);
  render::Renderer r(320, 240);
  const render::Image plain = r.render(s.frame, camera);
  render::Frame with = s.frame;
  const Vector3d p = s.data.X_WB[s.model.body_index("tool0")].translation();
  with.add_contact(p, Vector3d(0, 0, 40));
  with.add_label(s.data.X_WB[s.model.body_index("base_link")].translation(), "BASE");
  const render::Image over = r.render(with, camera);
  // The force arrow is yellow (much red and green, little blue), the label's box dark.
  auto yellow = [](const render::Image& im) {
    int n = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const std::uint8_t* q = im.at(x, y);
        n += q[0] > 150 && q[1] > 110 && q[2] < 0.6 * q[0];
      }
    return n;
  };
  EXPECT_GT(yellow(over), yellow(plain) + 20);
  EXPECT_GT(render::compare_images(plain, over).fraction_over, 0.001);
}

TEST_F(RenderImage, MissingGlContextIsAClearError) {
  // A Mesa that offers no OpenGL 3.3 core context, forced through Mesa's own override. Mesa reads
  // it once per process, so in a fresh one (a death test re-runs this test in a new process).
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::setenv("MESA_GL_VERSION_OVERRIDE", "2.1", 1);
        try {
          render::Renderer r(64, 48);
        } catch (const Error& e) {
          const std::string m = e.what();
          std::fprintf(stderr, "%s\n", m.c_str());
          std::exit(m.find("OpenGL 3.3 core context") != std::string::npos && m.find("OSMesa") != std::string::npos ? 0 : 1);
        }
        std::exit(2);
      },
      ::testing::ExitedWithCode(0), "OSMesa cannot create an OpenGL 3.3 core context");
  test::expect_error([] { render::Renderer r(100000, 10); }, {"100000x10", "limit"});
  test::expect_error([] { render::Renderer r(0, 10); }, {"0x10", "at least 1"});
}

TEST_F(RenderImage, PngRoundTrip) {
  const Scratch scratch("png");
  const fs::path& dir = scratch.path;
  render::Image rgb(5, 3, 3), rgba(4, 4, 4);
  for (std::size_t i = 0; i < rgb.pixels.size(); ++i) rgb.pixels[i] = static_cast<std::uint8_t>(i * 17);
  for (std::size_t i = 0; i < rgba.pixels.size(); ++i) rgba.pixels[i] = static_cast<std::uint8_t>(255 - i * 3);
  render::write_png(rgb, (dir / "rgb.png").string());
  render::write_png(rgba, (dir / "rgba.png").string());
  const render::Image a = render::read_png((dir / "rgb.png").string()), b = render::read_png((dir / "rgba.png").string());
  EXPECT_EQ(a.width, 5);
  EXPECT_EQ(a.height, 3);
  EXPECT_EQ(a.channels, 3);
  EXPECT_EQ(a.pixels, rgb.pixels);
  EXPECT_EQ(b.channels, 4);
  EXPECT_EQ(b.pixels, rgba.pixels);
  // Failures name the file and leave nothing behind.
  test::expect_error([&] { render::write_png(rgb, (dir / "no" / "x.png").string()); }, {"x.png", "cannot write"});
  test::expect_error([&] { render::read_png((dir / "none.png").string()); }, {"none.png"});
  std::ofstream(dir / "junk.png") << "not a png";
  test::expect_error([&] { render::read_png((dir / "junk.png").string()); }, {"junk.png", "PNG"});
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 3);  // rgb.png, rgba.png, junk.png: no temporary files
  // Text drawn with the built-in font changes the pixels under it.
  render::Image canvas(40, 20, 3);
  render::draw_text(canvas, 2, 2, "Hi", 1);
  EXPECT_GT(*std::max_element(canvas.pixels.begin(), canvas.pixels.end()), 200);
}

// Reads a video with libavformat/libavcodec: frame count, duration, size, and the first frame.
struct VideoInfo {
  int frames = 0, width = 0, height = 0;
  double duration = 0, fps = 0;
  std::string codec;
  render::Image first;
};

VideoInfo read_video(const std::string& path) {
  VideoInfo info;
  AVFormatContext* fmt = nullptr;
  if (avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) < 0) {
    ADD_FAILURE() << "cannot open " << path;
    return info;
  }
  avformat_find_stream_info(fmt, nullptr);
  const int s = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  EXPECT_GE(s, 0);
  AVStream* st = fmt->streams[s];
  const AVCodec* dec = avcodec_find_decoder(st->codecpar->codec_id);
  AVCodecContext* ctx = avcodec_alloc_context3(dec);
  avcodec_parameters_to_context(ctx, st->codecpar);
  avcodec_open2(ctx, dec, nullptr);
  info.codec = dec->name;
  info.width = st->codecpar->width;
  info.height = st->codecpar->height;
  info.fps = av_q2d(st->avg_frame_rate);
  AVPacket* pkt = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  int64_t last_end = 0;
  auto take = [&] {
    while (avcodec_receive_frame(ctx, frame) == 0) {
      if (info.frames == 0) {
        info.first = render::Image(frame->width, frame->height, 3);
        SwsContext* sws = sws_getContext(frame->width, frame->height, static_cast<AVPixelFormat>(frame->format),
                                         frame->width, frame->height, AV_PIX_FMT_RGB24, SWS_BILINEAR, nullptr, nullptr,
                                         nullptr);
        uint8_t* dst[1] = {info.first.pixels.data()};
        const int stride[1] = {frame->width * 3};
        sws_scale(sws, frame->data, frame->linesize, 0, frame->height, dst, stride);
        sws_freeContext(sws);
      }
      ++info.frames;
    }
  };
  while (av_read_frame(fmt, pkt) >= 0) {
    if (pkt->stream_index == s) {
      last_end = std::max(last_end, pkt->pts + pkt->duration);
      avcodec_send_packet(ctx, pkt);
      take();
    }
    av_packet_unref(pkt);
  }
  avcodec_send_packet(ctx, nullptr);
  take();
  info.duration = static_cast<double>(last_end) * av_q2d(st->time_base);
  av_frame_free(&frame);
  av_packet_free(&pkt);
  avcodec_free_context(&ctx);
  avformat_close_input(&fmt);
  return info;
}

TEST_F(RenderImage, VideosReadBackWithTheirFramesAndDuration) {
  const Scratch scratch("video");
  const fs::path& dir = scratch.path;
  Scene s(test::robot_path(kUr5), {0.4, -1.2, 1.3, -1.6, -1.5, 0.3});
  // An odd size: H.264 wants even, the MP4 is padded by one pixel.
  const int w = 161, h = 121, n = 45;
  render::Renderer r(w, h);
  std::vector<render::Image> images;
  render::VideoWriter mp4((dir / "orbit.mp4").string(), w, h);
  render::VideoWriter gif((dir / "orbit.gif").string(), w, h);
  render::VideoWriter seq((dir / "f_%03d.png").string(), w, h);
  const render::Camera camera = render::auto_frame(s.frame, static_cast<double>(w) / h);
  for (int i = 0; i < n; ++i) {
    const render::Camera c = render::Camera::orbit(camera.target, camera.distance(), camera.azimuth_deg() + 8.0 * i,
                                                   camera.elevation_deg(), camera.fov_deg);
    images.push_back(r.render(s.frame, c));
    for (render::VideoWriter* v : {&mp4, &gif, &seq}) v->add(images.back());
  }
  EXPECT_FALSE(fs::exists(dir / "orbit.mp4"));  // nothing until finish()
  for (render::VideoWriter* v : {&mp4, &gif, &seq}) v->finish();
  EXPECT_EQ(mp4.frames(), n);

  const VideoInfo m = read_video((dir / "orbit.mp4").string());
  EXPECT_EQ(m.codec, "h264");
  EXPECT_EQ(m.frames, n);
  EXPECT_EQ(m.width, w + 1);
  EXPECT_EQ(m.height, h + 1);
  EXPECT_NEAR(m.duration, n / 30.0, 1e-6);
  EXPECT_NEAR(m.fps, 30.0, 1e-6);
  render::Image cropped(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) std::copy_n(m.first.at(x, y), 3, cropped.at(x, y));
  EXPECT_LT(render::compare_images(cropped, images[0]).mean_abs, 8.0);  // H.264 at crf 20, 4:2:0

  const VideoInfo g = read_video((dir / "orbit.gif").string());
  EXPECT_EQ(g.codec, "gif");
  EXPECT_EQ(g.width, w);
  EXPECT_EQ(g.height, h);
  EXPECT_EQ(g.frames, n);  // every frame differs (the camera moves)
  EXPECT_NEAR(g.duration, n / 30.0, 0.02);
  // Palette and dithering: close to the original.
  EXPECT_LT(render::compare_images(g.first, images[0]).mean_abs, 6.0);

  for (int i = 0; i < n; ++i) ASSERT_TRUE(fs::exists(render::sequence_path((dir / "f_%03d.png").string(), i)));
  EXPECT_EQ(render::read_png((dir / "f_044.png").string()).pixels, images[44].pixels);

  // A writer given up before finish() leaves no file; a frame of the wrong size is an error.
  {
    render::VideoWriter dropped((dir / "dropped.mp4").string(), w, h);
    dropped.add(images[0]);
    test::expect_error([&] { dropped.add(render::Image(w + 2, h, 3)); }, {"dropped.mp4", "161x121"});
  }
  EXPECT_FALSE(fs::exists(dir / "dropped.mp4"));
  int left = 0;
  for (const auto& e : fs::directory_iterator(dir)) left += e.path().string().find(".tmp.") != std::string::npos;
  EXPECT_EQ(left, 0);
  test::expect_error([&] { render::VideoWriter bad((dir / "clip.avi").string(), w, h); }, {"clip.avi"});
  test::expect_error([&] { render::VideoWriter bad((dir / "nowhere" / "f_%02d.png").string(), w, h); }, {"nowhere"});
}

}  // namespace
