// brick-view's renderer: the converged ray-guided image equals the brute-force
// level-0 reference (every ghost ≥ 1, layout and codec; stored and rebricked
// bricks; DVR, MIP, isosurfaces; NaN/Inf data; 1-voxel and 1-slice volumes),
// zooming out shrinks the working set, a transfer function that hides the data
// skips its bricks, and a small pool or missing-brick set still converges.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>

#include "brickfmt/builder.hpp"
#include "image_io.hpp"
#include "importers/importers.hpp"
#include "memory_source.hpp"
#include "render_session.hpp"
#include "volume_input.hpp"
#include "volume_setup.hpp"

namespace brickview {
namespace {

using brickfmt::testing::MemorySource;
using brickfmt::testing::TempDir;

struct Rendered {
  Image image;
  ViewRecord view;
  std::vector<FrameRecord> frames;
};

CameraSpec small_camera(std::uint32_t w = 96, std::uint32_t h = 72) {
  CameraSpec c;
  c.width = w;
  c.height = h;
  c.zoom = 1.6;  // the volume fills the view: level 0 everywhere at this size
  return c;
}

Rendered guided(const std::string& path, const std::string& tf, const RenderSettings& rs, const CameraSpec& cam,
                SessionOptions so = {}, brickfmt::Vec3u serve = {0, 0, 0}, int serve_ghost = -1) {
  VolumeOpenOptions vo;
  vo.path = path;
  vo.serve_inner = serve;
  vo.serve_ghost = serve_ghost;
  auto vol = open_volume(vo);
  EXPECT_TRUE(vol.is_ok()) << vol.status().message();
  auto t = make_transfer_function(**vol, tf, std::nullopt);
  EXPECT_TRUE(t.is_ok()) << t.status().message();
  RenderSession session(*(*vol)->source, *t, rs, so);
  EXPECT_TRUE(session.init().is_ok());
  Rendered r;
  auto v = session.render_view(cam, r.image, nullptr);
  EXPECT_TRUE(v.is_ok()) << v.status().message();
  r.view = *v;
  r.frames = session.frames();
  return r;
}

Image reference(const std::string& path, const std::string& tf, const RenderSettings& rs, const CameraSpec& cam) {
  VolumeOpenOptions vo;
  vo.path = path;
  auto vol = open_volume(vo);
  EXPECT_TRUE(vol.is_ok());
  auto t = make_transfer_function(**vol, tf, std::nullopt);
  EXPECT_TRUE(t.is_ok());
  const brickfmt::Reader& r = *(*vol)->reader;
  std::vector<brickfmt::LevelGeometry> levels;
  for (std::size_t k = 0; k < r.level_count(); ++k) levels.push_back(r.level(k));
  auto voxels = brickfmt::read_level_as_float(r, 0, rs.component, 1u << 30);
  EXPECT_TRUE(voxels.is_ok());
  ReferenceRenderer ref(r.description(), levels, std::move(*voxels), *t, rs);
  VolumeScene scene(r.description(), levels, r.description().brick_inner, 0, rs);
  Image img;
  ref.render(make_camera(cam, scene.lo(), scene.hi()), img);
  return img;
}

double psnr(const Image& a, const Image& b) {
  auto d = compare_images(a, b);
  EXPECT_TRUE(d.is_ok());
  return d->psnr_db;
}

// Mean channel value: the image shows something.
double brightness(const Image& a) {
  double s = 0;
  for (float v : a.rgb) s += v;
  return a.rgb.empty() ? 0 : s / a.rgb.size();
}

std::string convert(const std::string& input, const std::string& out, brickfmt::BuildOptions opt) {
  auto in = brickconv::open_volume(input, "", {});
  EXPECT_TRUE(in.is_ok()) << in.status().message();
  auto rep = brickfmt::build_file(**in, opt, out);
  EXPECT_TRUE(rep.is_ok()) << rep.status().message();
  return out;
}

brickfmt::BuildOptions opts(std::uint64_t brick, std::uint32_t ghost, const char* codec = "lz4",
                            brickfmt::Layout layout = brickfmt::Layout::kHilbert) {
  brickfmt::BuildOptions o;
  o.brick_inner = {brick, brick, brick};
  o.ghost = ghost;
  o.chain.codec = *brickfmt::parse_codec_spec(codec);
  o.layout = layout;
  return o;
}

TEST(GuidedRenderer, EqualsReferenceForEveryGhostLayoutAndCodec) {
  TempDir tmp;
  struct Case {
    std::uint32_t ghost;
    brickfmt::Layout layout;
    const char* codec;
    bool shading;
  };
  const Case cases[] = {
      {1, brickfmt::Layout::kScanline, "none", false}, {1, brickfmt::Layout::kMorton, "lz4", false},
      {2, brickfmt::Layout::kHilbert, "zstd:3", true}, {2, brickfmt::Layout::kRandom, "bzip2", true},
      {3, brickfmt::Layout::kMorton, "lz4hc", true},   {4, brickfmt::Layout::kScanline, "zstd", true}};
  for (const Case& c : cases) {
    SCOPED_TRACE("ghost " + std::to_string(c.ghost) + " " + brickfmt::layout_name(c.layout) + " " + c.codec);
    const std::string f =
        convert("synth:mandelbulb:45x41x38", tmp.file("mb.brick"), opts(12, c.ghost, c.codec, c.layout));
    RenderSettings rs;
    rs.shading = c.shading;
    const Rendered g = guided(f, "fire", rs, small_camera());
    EXPECT_TRUE(g.view.converged);
    EXPECT_GT(g.view.frames, 1u);  // something was paged between frames
    const Image ref = reference(f, "fire", rs, small_camera());
    EXPECT_GT(brightness(ref), 0.01);
    EXPECT_GE(psnr(g.image, ref), 45.0);
  }
}

TEST(GuidedRenderer, ShadingWithGhostOneStaysClose) {
  // Central differences reach 2 voxels out; with ghost 1 they are one-sided on brick faces.
  TempDir tmp;
  const std::string f = convert("synth:mandelbulb:40x40x40", tmp.file("g1.brick"), opts(10, 1));
  RenderSettings rs;
  rs.shading = true;
  const Rendered g = guided(f, "fire", rs, small_camera());
  EXPECT_GE(psnr(g.image, reference(f, "fire", rs, small_camera())), 30.0);
}

TEST(GuidedRenderer, RebrickedBricksRenderAsStoredOnes) {
  TempDir tmp;
  const std::string f = convert("synth:ct:48x44x40:i16", tmp.file("ct.brick"), opts(32, 2));
  RenderSettings rs;
  rs.shading = true;
  const Rendered stored = guided(f, "ct-soft", rs, small_camera());
  const Rendered served = guided(f, "ct-soft", rs, small_camera(), {}, {8, 8, 8}, 2);
  EXPECT_TRUE(served.view.converged);
  EXPECT_GE(psnr(served.image, reference(f, "ct-soft", rs, small_camera())), 45.0);
  EXPECT_GE(psnr(served.image, stored.image), 45.0);
  EXPECT_GT(served.view.working_set_bricks, stored.view.working_set_bricks);
}

TEST(GuidedRenderer, MipAndIsosurfaceMatchTheReference) {
  TempDir tmp;
  const std::string f = convert("synth:sphere:37x33x29:f32", tmp.file("s.brick"), opts(8, 2));
  RenderSettings mip;
  mip.mode = RenderMode::kMip;
  EXPECT_GE(psnr(guided(f, "grey", mip, small_camera()).image, reference(f, "grey", mip, small_camera())), 45.0);
  RenderSettings iso;
  iso.mode = RenderMode::kIso;
  iso.shading = true;
  iso.iso = 0.5;
  const Image ref = reference(f, "grey", iso, small_camera());
  EXPECT_GT(brightness(ref), 0.02);
  EXPECT_GE(psnr(guided(f, "grey", iso, small_camera()).image, ref), 45.0);
  // Small bricks, many of them skipped right before the surface (regression:
  // the sample pair restarted after a skip and missed crossings into the next brick).
  const std::string m = convert("synth:mandelbulb:48x48x48:f32", tmp.file("m.brick"), opts(4, 1));
  iso.iso = 0.3;
  const Image mref = reference(m, "fire", iso, small_camera(128, 96));
  EXPECT_GT(brightness(mref), 0.02);
  EXPECT_GE(psnr(guided(m, "fire", iso, small_camera(128, 96)).image, mref),
            35.0);  // hits after a skip: approximate position
}

TEST(GuidedRenderer, ZoomingOutUsesCoarserLevelsAndFewerBricks) {
  TempDir tmp;
  const std::string f = convert("synth:mandelbulb:96x96x96:u8", tmp.file("z.brick"), opts(16, 1));
  RenderSettings rs;
  CameraSpec near = small_camera(128, 128);
  CameraSpec far = near;
  far.zoom = 0.15;  // far away: a few pixels per brick
  const Rendered a = guided(f, "fire", rs, near), b = guided(f, "fire", rs, far);
  EXPECT_TRUE(a.view.converged && b.view.converged);
  EXPECT_LT(b.view.working_set_bytes * 4, a.view.working_set_bytes);
  // A positive bias coarsens further: fewer bytes again, at some image error.
  rs.lod_bias = 2;
  const Rendered c = guided(f, "fire", rs, near);
  EXPECT_LT(c.view.working_set_bytes, a.view.working_set_bytes);
}

TEST(GuidedRenderer, HiddenDataIsSkippedNotPaged) {
  TempDir tmp;
  const std::string f = convert("synth:ct:64x64x64:i16", tmp.file("ct.brick"), opts(8, 1));
  // Everything faintly visible (never saturates) against only the top 5% of values visible.
  brickfmt::testing::TempDir tfs;
  const std::string show = tfs.file("show.tf"), hide = tfs.file("hide.tf");
  std::ofstream(show) << "0 1 1 1 0.002\n1 1 1 1 0.002\n";
  std::ofstream(hide) << "domain normalized\n0 0 0 0 0\n0.95 1 1 1 0\n1 1 1 1 1\n";
  RenderSettings rs;
  const Rendered all = guided(f, show, rs, small_camera());
  const Rendered few = guided(f, hide, rs, small_camera());
  std::uint64_t skipped_all = 0, skipped_few = 0;
  for (const auto& fr : all.frames) skipped_all += fr.rays.bricks_skipped;
  for (const auto& fr : few.frames) skipped_few += fr.rays.bricks_skipped;
  EXPECT_EQ(skipped_all, 0u);
  EXPECT_GT(skipped_few, 0u);
  EXPECT_LT(few.view.working_set_bricks * 4, all.view.working_set_bricks);
  EXPECT_GE(psnr(few.image, reference(f, hide, rs, small_camera())), 45.0);
  EXPECT_GE(psnr(all.image, reference(f, show, rs, small_camera())), 45.0);
}

TEST(GuidedRenderer, StrategiesAndSmallResourcesStillConverge) {
  TempDir tmp;
  const std::string f = convert("synth:mandelbulb:64x64x64:u8", tmp.file("m.brick"), opts(8, 1));
  RenderSettings rs;
  const Image ref = reference(f, "fire", rs, small_camera());
  SessionOptions global;
  global.strategy = RequestStrategy::kGlobal;
  SessionOptions greedy;
  const Rendered a = guided(f, "fire", rs, small_camera(), global), b = guided(f, "fire", rs, small_camera(), greedy);
  EXPECT_GE(psnr(a.image, ref), 45.0);
  EXPECT_GE(psnr(b.image, ref), 45.0);
  EXPECT_LE(a.frames.front().requested, b.frames.front().requested);  // global asks only for what it needs
  // A 16-entry missing-brick set: insertions fail, every frame still progresses.
  SessionOptions tiny_set;
  tiny_set.missing_capacity = 16;
  const Rendered c = guided(f, "fire", rs, small_camera(), tiny_set);
  EXPECT_TRUE(c.view.converged);
  EXPECT_GT(c.frames.front().rays.report_failures, 0u);
  EXPECT_GE(psnr(c.image, ref), 45.0);
  // A pool of a tenth of the working set: bricks are evicted, rays resume, the image is the same.
  const std::uint64_t ws = b.view.working_set_bytes;
  for (auto policy : {brickfmt::CachePolicy::kFrameAware, brickfmt::CachePolicy::kLru}) {
    SessionOptions small_pool;
    small_pool.pool_bytes = ws / 10;
    small_pool.policy = policy;
    const Rendered d = guided(f, "fire", rs, small_camera(), small_pool);
    EXPECT_TRUE(d.view.converged);
    std::uint64_t evicted = 0;
    for (const auto& fr : d.frames) {
      evicted += fr.page.evicted;
      EXPECT_LE(fr.pool_bytes, small_pool.pool_bytes);
    }
    EXPECT_GT(evicted, 0u);
    EXPECT_GE(psnr(d.image, ref), 45.0);
  }
}

TEST(GuidedRenderer, SpecialValuesOneVoxelAndOneSlice) {
  TempDir tmp;
  // Float data with NaN (transparent), ±Inf (the ends of the transfer function) and subnormals.
  brickfmt::VolumeDesc d;
  d.dims = {23, 19, 17};
  d.type = brickfmt::VoxelType::kF32;
  std::vector<float> v(brickfmt::product(d.dims));
  std::mt19937 rng(5);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const float x = static_cast<float>(i % 23) / 22.f;
    v[i] = x;
    switch (rng() % 16) {
      case 0:
        v[i] = std::numeric_limits<float>::quiet_NaN();
        break;
      case 1:
        v[i] = std::numeric_limits<float>::infinity();
        break;
      case 2:
        v[i] = -std::numeric_limits<float>::infinity();
        break;
      case 3:
        v[i] = std::numeric_limits<float>::denorm_min();
        break;
      default:
        break;
    }
  }
  {
    MemorySource src(d, brickfmt::testing::to_bytes(v));
    ASSERT_TRUE(brickfmt::build_file(src, opts(8, 1), tmp.file("nan.brick")).is_ok());
  }
  RenderSettings rs;
  const Rendered g = guided(tmp.file("nan.brick"), "grey", rs, small_camera());
  EXPECT_TRUE(g.view.converged);
  const Image ref = reference(tmp.file("nan.brick"), "grey", rs, small_camera());
  EXPECT_GE(psnr(g.image, ref), 45.0);
  for (float c : g.image.rgb) ASSERT_TRUE(c >= 0 && c <= 1);
  // One voxel, and one slice.
  for (brickfmt::Vec3u dims : {brickfmt::Vec3u{1, 1, 1}, brickfmt::Vec3u{32, 29, 1}}) {
    brickfmt::VolumeDesc dd;
    dd.dims = dims;
    dd.type = brickfmt::VoxelType::kU8;
    std::vector<std::uint8_t> w(brickfmt::product(dims));
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = static_cast<std::uint8_t>(100 + i % 100);
    MemorySource src(dd, brickfmt::testing::to_bytes(w));
    ASSERT_TRUE(brickfmt::build_file(src, opts(8, 1), tmp.file("thin.brick")).is_ok());
    CameraSpec cam = small_camera();
    cam.elevation_deg = 60;
    const Rendered t = guided(tmp.file("thin.brick"), "grey", rs, cam);
    EXPECT_TRUE(t.view.converged);
    EXPECT_GE(psnr(t.image, reference(tmp.file("thin.brick"), "grey", rs, cam)), 45.0);
  }
}

TEST(GuidedRenderer, RealMriMatchesTheReference) {
  const std::string mri = "/usr/share/mricron/templates/ch2.nii.gz";
  if (!std::filesystem::exists(mri)) GTEST_SKIP() << "mricron-data not installed (apt-get install mricron-data)";
  TempDir tmp;
  const std::string f = convert(mri, tmp.file("ch2.brick"), opts(32, 2, "zstd:1"));
  RenderSettings rs;
  rs.shading = true;
  CameraSpec cam = small_camera(160, 120);
  const Rendered g = guided(f, "mri", rs, cam);
  EXPECT_TRUE(g.view.converged);
  const Image ref = reference(f, "mri", rs, cam);
  EXPECT_GT(brightness(ref), 0.02);
  EXPECT_GE(psnr(g.image, ref), 45.0);
}

// The only real CT this machine has: pydicom's test files (a 128×128 slice of a
// GE scanner, and a 16×16×5 series) — small, but written by other software.
TEST(GuidedRenderer, RealCtMatchesTheReference) {
  const std::string data = "/usr/lib/python3/dist-packages/pydicom/data/test_files";
  if (!std::filesystem::exists(data))
    GTEST_SKIP() << "pydicom's test files not installed (apt-get install python3-pydicom)";
  TempDir tmp;
  for (const std::string& input : {data + "/CT_small.dcm", data + "/dicomdirtests/98892001/CT5N"}) {
    SCOPED_TRACE(input);
    const std::string f = convert(input, tmp.file("ct.brick"), opts(8, 2, "zstd:1"));
    RenderSettings rs;
    rs.shading = true;
    CameraSpec cam = small_camera(128, 96);
    cam.elevation_deg = 50;
    const Rendered g = guided(f, "ct-soft", rs, cam);
    EXPECT_TRUE(g.view.converged);
    const Image ref = reference(f, "ct-soft", rs, cam);
    EXPECT_GT(brightness(ref), 0.005);
    EXPECT_GE(psnr(g.image, ref), 45.0);
  }
}

TEST(TransferFunction, FilesPresetsAndConservativeRanges) {
  auto text = parse_tf_text("# comment\ndomain physical\n0 0 0 0 0\n100 1 0.5 0 0.5\n", "t");
  ASSERT_TRUE(text.is_ok()) << text.status().message();
  EXPECT_EQ(text->domain, TfDomain::kPhysical);
  auto json = parse_tf_text(R"({"domain":"normalized","points":[[1,1,1,1,1],[0,0,0,0,0]]})", "j");
  ASSERT_TRUE(json.is_ok());
  EXPECT_EQ(json->points.front().x, 0);  // sorted
  EXPECT_FALSE(parse_tf_text("0 0 0\n", "bad").is_ok());
  EXPECT_FALSE(parse_tf_text("0 0 0 0 2\n", "bad").is_ok());
  EXPECT_FALSE(parse_tf_text("", "empty").is_ok());
  EXPECT_FALSE(tf_preset("nope").is_ok());
  // Stored 0..4095 with slope 1, intercept -1024: physical -1024..3071 HU.
  auto tf = TransferFunction::create(*tf_preset("ct-bone"), 0, 4095, 1, -1024);
  ASSERT_TRUE(tf.is_ok());
  EXPECT_EQ(tf->lookup(1024.f)[3], 0.f);  // water is invisible for bone
  EXPECT_GT(tf->lookup(1024.f + 1000.f)[3], 0.5f);
  EXPECT_EQ(tf->lookup(std::numeric_limits<float>::quiet_NaN())[3], 0.f);
  std::mt19937 rng(3);
  for (int i = 0; i < 2000; ++i) {
    double a = rng() % 5000 - 500.0, b = a + rng() % 700;
    float seen = 0;
    for (double x = a; x <= b; x += 0.37) seen = std::max(seen, tf->lookup(static_cast<float>(x))[3]);
    ASSERT_GE(tf->max_alpha(a, b), seen) << a << ".." << b;
  }
  EXPECT_EQ(tf->max_alpha(0, 1000), 0.f);  // air to soft tissue: empty for bone
  EXPECT_EQ(tf->max_alpha(std::nan(""), std::nan("")), 0.f);
  EXPECT_FALSE(TransferFunction::create(*tf_preset("grey"), 0, std::numeric_limits<double>::infinity(), 1, 0).is_ok());
}

TEST(ImageCompare, PsnrOfKnownDifferences) {
  Image a, b;
  a.resize(10, 10);
  b.resize(10, 10);
  auto same = compare_images(a, b);
  ASSERT_TRUE(same.is_ok());
  EXPECT_TRUE(std::isinf(same->psnr_db));
  b.rgb[0] = 10.f / 255.f;  // one channel off by 10 of 300
  auto d = compare_images(a, b);
  ASSERT_TRUE(d.is_ok());
  EXPECT_NEAR(d->psnr_db, 10 * std::log10(255.0 * 255.0 / (100.0 / 300.0)), 1e-9);
  EXPECT_EQ(d->max_channel_error, 10);
  EXPECT_EQ(d->differing_pixels, 1u);
  Image c;
  c.resize(5, 10);
  EXPECT_FALSE(compare_images(a, c).is_ok());
  TempDir tmp;
  ASSERT_TRUE(write_png(tmp.file("a.png"), b).is_ok());
  auto back = read_image(tmp.file("a.png"));
  ASSERT_TRUE(back.is_ok());
  EXPECT_TRUE(std::isinf(compare_images(*back, b)->psnr_db));
  EXPECT_FALSE(read_image(tmp.file("missing.png")).is_ok());
}

}  // namespace
}  // namespace brickview
