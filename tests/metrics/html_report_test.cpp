// report.html's data block against the plan it shows; the page's escaping.
// (tests/browser/report_test.mjs renders the page in chromium.)

#include "coverpath/report/html_report.h"

#include "coverpath/io/artifacts.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <algorithm>
#include <cctype>
#include <cstring>

namespace coverpath {
namespace {

// The bytes of a {dtype, count, base64} blob, decoded by OpenSSL.
template <typename T>
std::vector<T> decode(const Json& blob) {
  const std::string text = blob.at("base64").get<std::string>();
  std::vector<unsigned char> bytes(3 * text.size() / 4 + 3);
  const int n = EVP_DecodeBlock(bytes.data(), reinterpret_cast<const unsigned char*>(text.data()), static_cast<int>(text.size()));
  EXPECT_GE(n, 0);
  std::size_t size = static_cast<std::size_t>(n);
  // EVP_DecodeBlock counts the padding's zero bytes too.
  if (text.size() >= 1 && text.back() == '=') --size;
  if (text.size() >= 2 && text[text.size() - 2] == '=') --size;
  const std::size_t count = blob.at("count").get<std::size_t>();
  EXPECT_EQ(size, count * sizeof(T));
  std::vector<T> out(count);
  std::memcpy(out.data(), bytes.data(), std::min(size, count * sizeof(T)));
  return out;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

class HtmlReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    // "<!--<script>" and "</script" in the part's path: the data block must
    // neither close its <script> nor put the HTML parser into a state where
    // the real end tag no longer closes it.
    std::filesystem::create_directories(dir_->path() / "x<!--<script>" / "y<");
    path_ = new std::filesystem::path(dir_->path() / "x<!--<script>" / "y<" / "script.obj");
    test::write_obj(*path_, test::make_icosphere(3, 0.03));
    PlanOptions options;
    options.read.units = Units::kMetres;
    options_ = new PlanOptions(options);
    result_ = new PlanResult(run_plan(*path_, options));
    report_ = new Json{{"input", {{"path", path_->string()}}},
                       {"metrics", {{"coverage_pct", result_->coverage->coverage_pct}}}};
  }
  static void TearDownTestSuite() {
    delete report_;
    delete result_;
    delete options_;
    delete path_;
    delete dir_;
  }
  static test::TempDir* dir_;
  static std::filesystem::path* path_;
  static PlanOptions* options_;
  static PlanResult* result_;
  static Json* report_;
};
test::TempDir* HtmlReport::dir_ = nullptr;
std::filesystem::path* HtmlReport::path_ = nullptr;
PlanOptions* HtmlReport::options_ = nullptr;
PlanResult* HtmlReport::result_ = nullptr;
Json* HtmlReport::report_ = nullptr;

TEST_F(HtmlReport, ArraysRoundTripTheMeshAndTheClusters) {
  const Json data = plan_report_data(*result_, *options_, *report_);
  const TriMesh& mesh = result_->input.mesh;
  const auto vertices = decode<float>(data["mesh"]["vertices"]);
  ASSERT_EQ(vertices.size(), 3u * mesh.num_vertices());
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(vertices[3 * v + k], static_cast<float>(mesh.vertex(v)[k]));
  }
  const auto faces = decode<std::uint32_t>(data["mesh"]["faces"]);
  ASSERT_EQ(faces.size(), 3u * mesh.num_faces());
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(faces[3 * f + k], static_cast<std::uint32_t>(mesh.faces()(f, k)));
  }
  const Segmentation& seg = *result_->segmentation;
  EXPECT_EQ(decode<std::int32_t>(data["clusters"]["face_cluster"]), seg.face_cluster);
  const auto colours = decode<std::uint8_t>(data["clusters"]["colours"]);
  ASSERT_EQ(colours.size(), 3 * seg.clusters.size());
  // Neighbouring clusters are told apart by colour.
  for (const Cluster& c : seg.clusters) {
    for (const std::int32_t n : c.neighbors) {
      EXPECT_NE(std::memcmp(&colours[3 * c.id], &colours[3 * n], 3), 0) << c.id << " and " << n;
    }
  }
  const auto generators = decode<float>(data["clusters"]["generators"]);
  ASSERT_EQ(generators.size(), 3 * seg.clusters.size());
  EXPECT_EQ(generators[0], static_cast<float>(seg.clusters[0].generator.x()));
}

TEST_F(HtmlReport, FaceFlagsAreFUnreachAndUncoveredFaces) {
  const Json data = plan_report_data(*result_, *options_, *report_);
  const auto flags = decode<std::uint8_t>(data["face_flags"]);
  const TriMesh& mesh = result_->input.mesh;
  ASSERT_EQ(flags.size(), static_cast<std::size_t>(mesh.num_faces()));
  std::int64_t unreached = 0, uncovered = 0, unplanned = 0, uncleaned = 0;
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    EXPECT_LT(flags[f], 32);
    unreached += flags[f] & 1;
    uncovered += (flags[f] >> 1) & 1;
    unplanned += (flags[f] >> 2) & 1;
    uncleaned += (flags[f] >> 3) & 1;
    EXPECT_EQ((flags[f] >> 1) & 1, result_->coverage_counts[f] == 0 ? 1 : 0);
    EXPECT_EQ((flags[f] >> 2) & 1, result_->planned_counts[f] == 0 ? 1 : 0);
    EXPECT_EQ((flags[f] >> 3) & 1, result_->delivered_counts[f] == 0 ? 1 : 0);
    EXPECT_EQ((flags[f] >> 4) & 1, result_->unblowable[f]);
  }
  EXPECT_EQ(unreached, result_->segmentation->metrics.f_unreach_faces);
  EXPECT_NEAR(100.0 * static_cast<double>(mesh.num_faces() - uncovered) / mesh.num_faces(),
              result_->coverage->coverage_faces_pct, 1e-9);
  EXPECT_NEAR(100.0 * static_cast<double>(mesh.num_faces() - unplanned) / mesh.num_faces(),
              result_->planned_coverage->coverage_faces_pct, 1e-9);
  EXPECT_NEAR(100.0 * static_cast<double>(mesh.num_faces() - uncleaned) / mesh.num_faces(),
              result_->delivered_coverage->coverage_faces_pct, 1e-9);
  EXPECT_TRUE(data["planned_known"].get<bool>() && data["delivered_known"].get<bool>() &&
              data["unblowable_known"].get<bool>());
}

TEST_F(HtmlReport, RaysAndStatusesFollowTheRobotStage) {
  const Json data = plan_report_data(*result_, *options_, *report_);
  const auto status = decode<std::uint8_t>(data["viewpoints"]["status"]);
  const auto tips = decode<float>(data["viewpoints"]["tips"]);
  const RobotPlan& robot = *result_->robot;
  ASSERT_EQ(status.size(), result_->view->viewpoints.size());
  std::int64_t counts[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < status.size(); ++i) {
    ASSERT_LE(status[i], 3);
    ++counts[status[i]];
    const RobotViewpoint& r = robot.viewpoints[i];
    if (r.status != RobotStatus::kUnrecoverable) {
      EXPECT_EQ(tips[3 * i], static_cast<float>(r.chosen_position.x()));  // the ray the arm uses
    }
  }
  EXPECT_EQ(counts[0], robot.reachable);
  EXPECT_EQ(counts[1], robot.corrected);
  EXPECT_EQ(counts[2] + counts[3], robot.unrecoverable);
  // Every dwell of the trajectory is listed with the TCP the planner chose.
  std::size_t dwells = 0;
  for (const TimedMove& m : robot.setups.front().moves) dwells += m.viewpoint >= 0 ? 1 : 0;
  ASSERT_EQ(data["robot"]["dwells"].size(), dwells);
  EXPECT_EQ(data["robot"]["trajectory"]["positions"]["count"].get<std::size_t>(),
            6 * data["robot"]["trajectory"]["times"]["count"].get<std::size_t>());
  EXPECT_DOUBLE_EQ(data["robot"]["execution_s"].get<double>(), robot.execution_s);
}

// A viewpoint whose every ray the view stage found occluded is drawn as
// occluded, though the robot leaves it out too; one the view stage cleared
// but the arm cannot reach is unrecoverable.
TEST_F(HtmlReport, AnOccludedViewpointStaysOccludedWhenTheRobotDropsIt) {
  PlanResult changed = *result_;
  ASSERT_GE(changed.view->viewpoints.size(), 2u);
  changed.view->viewpoints[0].status = ViewStatus::kOccluded;
  changed.view->viewpoints[1].status = ViewStatus::kClear;
  for (const std::size_t i : {std::size_t{0}, std::size_t{1}}) {
    changed.robot->viewpoints[i].status = RobotStatus::kUnrecoverable;
    changed.robot->viewpoints[i].candidate = -1;
  }
  const auto status = decode<std::uint8_t>(plan_report_data(changed, *options_, *report_)["viewpoints"]["status"]);
  EXPECT_EQ(status[0], 2);
  EXPECT_EQ(status[1], 3);
}

TEST_F(HtmlReport, ArmJointsReproduceTheFlange) {
  // The viewer composes frame k = frame k−1 · origin · R(axis, q_k) · post
  // from the page's numbers: redo that here and compare with
  // forward_kinematics.
  const Json joints = plan_report_data(*result_, *options_, *report_)["robot"]["joints"];
  ASSERT_EQ(joints.size(), 6u);
  const Joints q = (Joints(6) << 0.3, -1.1, 1.4, -0.2, 0.9, 2.0).finished();
  auto matrix = [](const Json& values) {
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) m(k % 4, k / 4) = values[static_cast<std::size_t>(k)].get<double>();
    return m;
  };
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int j = 0; j < 6; ++j) {
    const Json& joint = joints[static_cast<std::size_t>(j)];
    const Eigen::Vector3d axis(joint["axis"][0].get<double>(), joint["axis"][1].get<double>(), joint["axis"][2].get<double>());
    Eigen::Matrix4d turn = Eigen::Matrix4d::Identity();
    turn.topLeftCorner<3, 3>() = Eigen::AngleAxisd(q[j], axis).toRotationMatrix();
    t = t * matrix(joint["origin"]) * turn * matrix(joint["post"]);
  }
  const Eigen::Isometry3d expected = forward_kinematics(options_->cell.robot, q);
  EXPECT_LT((t - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(HtmlReport, PageIsSelfContainedAndItsDataCannotCloseTheScript) {
  const std::string html = plan_report_html(*result_, *options_, *report_);
  // Two <script> elements (data, viewer), closed once each, though the part's
  // path holds "<!--<script>" and "</script"; no markup character is left in
  // the data.
  EXPECT_EQ(occurrences(html, "<script"), 2u);
  EXPECT_EQ(occurrences(html, "</script"), 2u);
  EXPECT_EQ(occurrences(html, "<!--"), 0u);
  std::string lower = html;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  EXPECT_EQ(occurrences(lower, "<script"), 2u);  // nor in the bundle, in any case
  EXPECT_EQ(occurrences(lower, "</script"), 2u);
  EXPECT_NE(html.find("x\\u003c!--\\u003cscript\\u003e/y\\u003c/script.obj"), std::string::npos);
  EXPECT_EQ(html.find("/*@COVERPATH_"), std::string::npos);  // every slot filled
  EXPECT_EQ(occurrences(html, "<script src"), 0u);
  EXPECT_EQ(occurrences(html, "<link"), 0u);
  // Same input, a fresh plan, same bytes: nothing of the run's own (addresses,
  // thread timing, hash order) reaches the page but the report it is given.
  const PlanResult again = run_plan(*path_, *options_);
  EXPECT_EQ(html, plan_report_html(again, *options_, *report_));
}

TEST_F(HtmlReport, TooLargeAPartGetsThePageWithoutThe3dView) {
  const std::int32_t faces = result_->input.mesh.num_faces();
  const Json data = plan_report_data(*result_, *options_, *report_, faces - 1);
  EXPECT_FALSE(data.contains("mesh"));
  EXPECT_FALSE(data.contains("clusters"));
  EXPECT_NE(data["mesh_left_out"].get<std::string>().find(std::to_string(faces) + " faces"), std::string::npos);
  EXPECT_EQ(data["report"], *report_);  // the figures stay
  EXPECT_TRUE(plan_report_data(*result_, *options_, *report_, faces).contains("mesh"));
}

TEST_F(HtmlReport, PlanArtifactsIncludeTheReport) {
  test::TempDir out;
  write_plan_artifacts(*result_, *options_, out.path());
  const std::string html = test::read_text(out / "report.html");
  EXPECT_NE(html.find("\"coverage_pct\""), std::string::npos);
  EXPECT_NE(html.find("Three.js Authors"), std::string::npos);  // the bundle's licence comment
}

}  // namespace
}  // namespace coverpath
