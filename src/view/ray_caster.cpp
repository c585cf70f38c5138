// The only translation unit that includes Embree.
#include "coverpath/view/ray_caster.h"

#include "coverpath/core/exceptions.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <limits>
#include <string>

namespace coverpath {
namespace {

void on_embree_error(void* user, RTCError code, const char* message) {
  // Keep the first error; the caller turns it into an exception.
  auto* last = static_cast<std::string*>(user);
  if (last->empty()) last->assign("Embree error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : ""));
}

RTCRay make_ray(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max) {
  RTCRay ray{};
  ray.org_x = static_cast<float>(o.x());
  ray.org_y = static_cast<float>(o.y());
  ray.org_z = static_cast<float>(o.z());
  ray.dir_x = static_cast<float>(d.x());
  ray.dir_y = static_cast<float>(d.y());
  ray.dir_z = static_cast<float>(d.z());
  ray.tnear = static_cast<float>(t_min);
  ray.tfar = t_max >= 3e38 ? std::numeric_limits<float>::infinity() : static_cast<float>(t_max);
  ray.mask = 0xFFFFFFFFu;
  ray.time = 0.0f;
  ray.flags = 0;
  return ray;
}

}  // namespace

struct RayCaster::Impl {
  std::string error;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;

  void check(const char* what) {
    if (!error.empty()) throw Error(ErrorKind::kInternal, std::string("RayCaster: ") + what + ": " + error);
  }
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

RayCaster::RayCaster(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.device = rtcNewDevice(nullptr);
  if (s.device == nullptr) throw Error(ErrorKind::kInternal, "RayCaster: Embree could not create a device");
  rtcSetDeviceErrorFunction(s.device, on_embree_error, &s.error);
  s.scene = rtcNewScene(s.device);
  rtcSetSceneFlags(s.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(s.scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), static_cast<std::size_t>(mesh.num_vertices())));
  auto* f = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), static_cast<std::size_t>(mesh.num_faces())));
  s.check("allocating buffers");
  for (std::int32_t i = 0; i < mesh.num_vertices(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(mesh.vertices()(i, k));
  for (std::int32_t i = 0; i < mesh.num_faces(); ++i)
    for (int k = 0; k < 3; ++k) f[3 * i + k] = static_cast<unsigned>(mesh.faces()(i, k));
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(s.scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(s.scene);
  s.check("building the scene");
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

RayHit RayCaster::first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                            double t_max) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray = make_ray(origin, direction, t_min, t_max);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  RayHit out;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    out.hit = true;
    out.distance = rh.ray.tfar;
    out.face = static_cast<std::int32_t>(rh.hit.primID);
  }
  return out;
}

bool RayCaster::occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                         double t_max) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = make_ray(origin, direction, t_min, t_max);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar == -std::numeric_limits<float>::infinity();
}

std::int32_t RayCaster::crossings(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const {
  std::int32_t count = 0;
  double t = 0.0;
  for (int guard = 0; guard < 100000; ++guard) {
    const RayHit hit = first_hit(origin, direction, t);
    if (!hit.hit) break;
    ++count;
    // Step past this hit; single precision needs a relative margin.
    t = std::max(hit.distance * (1.0 + 1e-6), hit.distance + 1e-9);
  }
  return count;
}

std::vector<std::uint8_t> RayCaster::occluded(std::span<const Segment> segments, double end_gap_m) const {
  std::vector<std::uint8_t> out(segments.size(), 0);
  constexpr std::size_t kBlock = 256;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, segments.size(), kBlock), [&](const auto& range) {
    std::vector<RTCRay> rays;
    rays.reserve(range.size());
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Eigen::Vector3d d = segments[i].to - segments[i].from;
      const double length = d.norm();
      const Eigen::Vector3d u = length > 0 ? Eigen::Vector3d(d / length) : Eigen::Vector3d::UnitZ();
      rays.push_back(make_ray(segments[i].from, u, end_gap_m, std::max(end_gap_m, length - end_gap_m)));
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    rtcOccluded1M(impl_->scene, &context, rays.data(), static_cast<unsigned>(rays.size()), sizeof(RTCRay));
    for (std::size_t k = 0; k < rays.size(); ++k) {
      out[range.begin() + k] = rays[k].tfar == -std::numeric_limits<float>::infinity() ? 1 : 0;
    }
  });
  return out;
}

}  // namespace coverpath
