// The view stage. Part 1, ray casting throughput: coverpath's RayCaster
// (segments, stream mode, parallel) against raw Embree calls on the same scene
// and rays; target (issue 5) >= 80 % of raw throughput on igea.ply. Part 2, the
// whole stage (candidate set, BVH, occlusion and correction, jet visibility)
// on the Bunny (target <= 0.3 s) and two printed parts, with the default
// nozzle. Needs COVERPATH_TEST_MESHES.
#include "coverpath/io/read_mesh.h"
#include "coverpath/view/ray_caster.h"
#include "coverpath/view/viewpoints.h"
#include "bench_support.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>

namespace {

void whole_stage(const std::filesystem::path& file) {
  const auto loaded = coverpath::read_mesh(file);
  const coverpath::Segmentation seg = coverpath::segment_ccvt(loaded.mesh);
  coverpath::ViewResult best;
  double best_s = 1e30;
  for (int run = 0; run < 3; ++run) {  // best of three
    coverpath::ViewResult r = coverpath::plan_viewpoints(loaded.mesh, seg);
    if (r.seconds < best_s) {
      best_s = r.seconds;
      best = std::move(r);
    }
  }
  std::printf("  %-34s %7d faces %4zu viewpoints: %4lld clear %3lld corrected %3lld occluded | jet visibility mean "
              "%5.1f %% worst %5.1f %% | %3zu candidates | stage %.3f s (candidates %.3f, BVH %.3f, occlusion %.4f, "
              "visibility %.3f; %lld rays)\n",
              file.filename().c_str(), loaded.mesh.num_faces(), best.viewpoints.size(),
              static_cast<long long>(best.clear), static_cast<long long>(best.corrected),
              static_cast<long long>(best.occluded), 100.0 * best.jet_visibility_mean, 100.0 * best.jet_visibility_min,
              best.candidates.directions.size(), best.seconds, best.seconds_candidates, best.seconds_bvh,
              best.seconds_occlusion, best.seconds_visibility, static_cast<long long>(best.rays_cast));
}

}  // namespace

int main() {
  const auto dir = coverpath::bench::mesh_dir_or_exit("bench_view");
  std::printf("whole view stage, default nozzle (best of 3):\n");
  for (const char* name : {"bun_zipper.ply", "prusa_fan_shroud.stl", "sls_reduced_diamond_lattice.stl"}) {
    whole_stage(dir / name);
  }
  const auto loaded = coverpath::read_mesh(dir / "igea.ply");
  const coverpath::TriMesh& mesh = loaded.mesh;
  // Viewpoint-like segments: from just off a random surface point to 5 cm
  // out in a random direction of its hemisphere.
  const std::size_t n = 2'000'000;
  std::vector<coverpath::Segment> segments(n);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0, 1);
  for (auto& s : segments) {
    const auto f = static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(mesh.num_faces()));
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    d.normalize();
    if (d.dot(mesh.normal(f)) < 0) d = -d;
    s.from = mesh.centroid(f) + 1e-6 * d;
    s.to = s.from + 0.05 * d;
  }
  const coverpath::RayCaster caster(mesh);
  caster.occluded(std::span(segments.data(), 10000));  // warm up
  const coverpath::bench::Stopwatch ours_watch;
  const auto blocked = caster.occluded(segments);
  const double ours = ours_watch.seconds();
  std::size_t count = 0;
  for (const auto b : blocked) count += b;

  // Raw Embree: the same scene, the same rays, rtcOccluded1 in a parallel loop.
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12,
                                                        static_cast<std::size_t>(mesh.num_vertices())));
  auto* f = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12,
                                                           static_cast<std::size_t>(mesh.num_faces())));
  for (std::int32_t i = 0; i < mesh.num_vertices(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(mesh.vertices()(i, k));
  for (std::int32_t i = 0; i < mesh.num_faces(); ++i)
    for (int k = 0; k < 3; ++k) f[3 * i + k] = static_cast<unsigned>(mesh.faces()(i, k));
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  std::vector<std::uint8_t> raw(n);
  const coverpath::bench::Stopwatch raw_watch;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& range) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Eigen::Vector3d d = (segments[i].to - segments[i].from).normalized();
      RTCRay ray{};
      ray.org_x = static_cast<float>(segments[i].from.x());
      ray.org_y = static_cast<float>(segments[i].from.y());
      ray.org_z = static_cast<float>(segments[i].from.z());
      ray.dir_x = static_cast<float>(d.x());
      ray.dir_y = static_cast<float>(d.y());
      ray.dir_z = static_cast<float>(d.z());
      ray.tnear = 0.0f;
      ray.tfar = 0.05f;
      ray.mask = 0xFFFFFFFFu;
      rtcOccluded1(scene, &context, &ray);
      raw[i] = ray.tfar == -std::numeric_limits<float>::infinity();
    }
  });
  const double raw_s = raw_watch.seconds();
  std::size_t raw_count = 0;
  for (const auto b : raw) raw_count += b;
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  std::printf("igea.ply: %d faces, %zu segments of 5 cm\n", mesh.num_faces(), n);
  std::printf("  RayCaster::occluded  %.3f s  %.2f M rays/s  (%zu blocked)\n", ours, n / ours / 1e6, count);
  std::printf("  raw rtcOccluded1     %.3f s  %.2f M rays/s  (%zu blocked)\n", raw_s, n / raw_s / 1e6, raw_count);
  std::printf("  ratio ours / raw     %.1f %%\n", 100.0 * raw_s / ours);
  return 0;
}
