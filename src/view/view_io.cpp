#include "coverpath/view/view_io.h"

#include "../io/detail/binary_out.h"

#include <array>

namespace coverpath {
namespace {

Json quaternion_xyzw(const Eigen::Quaterniond& q) { return Json::array({q.x(), q.y(), q.z(), q.w()}); }

// Green, amber, red: the colours the report uses for the three verdicts.
constexpr std::array<std::array<std::uint8_t, 3>, 3> kStatusColour{{{46, 160, 67}, {230, 159, 0}, {213, 46, 46}}};

}  // namespace

Json viewpoints_to_json(const ViewResult& view, const ViewOptions& options) {
  Json j;
  j["frame"] = "part";
  j["standoff_m"] = options.standoff_m;
  j["nozzle_radius_m"] = options.nozzle_radius_m;
  j["cap_angle_rad"] = options.cap_angle_rad;
  j["surface_offset_rel"] = options.surface_offset_rel;
  const CandidateRays& c = view.candidates;
  Json directions = Json::array();
  for (const auto& d : c.directions) directions.push_back(json_vec3(d));
  j["candidate_rays"] = {{"count", c.directions.size()},
                         {"spacing_m", c.spacing_m},
                         {"objective_m2", c.objective_m2},
                         {"max_violation_m", c.max_violation_m},
                         {"directions", std::move(directions)}};
  j["counts"] = {{"clear", view.clear}, {"corrected", view.corrected}, {"occluded", view.occluded}};
  j["jet_visibility"] = {{"computed", !view.face_seen.empty()},
                         {"mean", view.jet_visibility_mean},
                         {"min", view.jet_visibility_min}};
  Json list = Json::array();
  for (const Viewpoint& v : view.viewpoints) {
    Json e;
    e["cluster"] = v.cluster;
    e["surface_point"] = json_vec3(v.surface_point);
    e["normal"] = json_vec3(v.normal);
    e["position"] = json_vec3(v.position);
    // A fill-in shot closer than r_s says so; every other one is at r_s.
    if (const double s = (v.position - v.surface_point).norm(); std::abs(s - options.standoff_m) > 1e-9 * options.standoff_m) {
      e["standoff_m"] = s;
    }
    e["direction"] = json_vec3(v.direction);
    e["quaternion_xyzw"] = quaternion_xyzw(v.orientation);
    e["status"] = to_string(v.status);
    e["candidate"] = v.candidate;
    e["ray_angle_rad"] = v.ray_angle_rad;
    if (!view.face_seen.empty()) e["jet_visibility"] = v.jet_visibility;
    list.push_back(std::move(e));
  }
  j["viewpoints"] = std::move(list);
  return j;
}

std::string viewpoints_ply(const ViewResult& view) {
  const std::size_t n = view.viewpoints.size();
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment coverpath viewpoints.ply: nozzle tip and surface point per viewpoint\n"
                    "element vertex " + std::to_string(2 * n) +
                    "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
                    "property uchar blue\nproperty int cluster\nproperty uchar status\nelement edge " +
                    std::to_string(n) + "\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  auto put = [&](auto value) { detail::append_binary(out, value); };
  for (const Viewpoint& v : view.viewpoints) {
    const auto status = static_cast<std::uint8_t>(v.status);
    for (const Eigen::Vector3d& p : {v.position, v.surface_point}) {
      put(static_cast<float>(p.x()));
      put(static_cast<float>(p.y()));
      put(static_cast<float>(p.z()));
      for (const auto channel : kStatusColour[status]) put(channel);
      put(v.cluster);
      put(status);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    put(static_cast<std::int32_t>(2 * i));
    put(static_cast<std::int32_t>(2 * i + 1));
  }
  return out;
}

}  // namespace coverpath
