// Every kind of bad input gets one clear message naming the file, and a kind
// that maps to a distinct exit code. The files are generated here.
#include "coverpath/io/read_mesh.h"

#include "coverpath/core/exceptions.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>
#include <limits>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

// Reads `path` and expects an InputError of `kind` whose message names the
// file and contains `phrase`.
void expect_error(const fs::path& path, ErrorKind kind, const std::string& phrase) {
  try {
    read_mesh(path);
    ADD_FAILURE() << path << ": no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find(phrase), std::string::npos) << message;
  }
}

std::string binary_stl_bytes(const TriMesh& mesh) {
  test::TempDir dir;
  test::write_stl_binary(dir / "x.stl", mesh);
  return test::read_text(dir / "x.stl");
}

class BadInput : public ::testing::Test {
 protected:
  test::TempDir dir;
};

TEST_F(BadInput, MissingFile) { expect_error(dir / "nope.stl", ErrorKind::kFileNotFound, "no such file"); }

TEST_F(BadInput, Directory) {
  fs::create_directory(dir / "folder.stl");
  expect_error(dir / "folder.stl", ErrorKind::kNotAFile, "is a directory");
}

TEST_F(BadInput, FifoDoesNotHang) {
  ASSERT_EQ(::mkfifo((dir / "pipe.stl").c_str(), 0600), 0);
  expect_error(dir / "pipe.stl", ErrorKind::kNotAFile, "not a regular file");
}

// Runs `check` as an unprivileged user when the suite runs as root (where
// file permissions stop nothing), in a child process so the suite keeps its
// rights: the child exits 0 when every expectation held.
void as_unprivileged_user(const std::function<void()>& check) {
  if (::geteuid() != 0) {
    check();
    return;
  }
  const pid_t child = ::fork();
  ASSERT_GE(child, 0) << std::strerror(errno);
  if (child == 0) {
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(3);
    check();
    ::_exit(::testing::Test::HasFailure() ? 1 : 0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "expectations failed as user nobody (3: could not drop privileges)";
}

TEST_F(BadInput, Unreadable) {
  fs::permissions(dir.path(), fs::perms::owner_all | fs::perms::group_exec | fs::perms::others_exec);
  test::write_ply_binary(dir / "locked.ply", test::make_cube());
  fs::permissions(dir / "locked.ply", fs::perms::none);
  // A folder on the path that may not be searched: the file exists, so it is
  // unreadable, not missing.
  fs::create_directory(dir / "closed");
  test::write_ply_binary(dir / "closed" / "part.ply", test::make_cube());
  fs::permissions(dir / "closed", fs::perms::none);
  as_unprivileged_user([&] {
    expect_error(dir / "locked.ply", ErrorKind::kFileUnreadable, "cannot be opened");
    expect_error(dir / "closed" / "part.ply", ErrorKind::kFileUnreadable, "permission");
  });
  fs::permissions(dir / "closed", fs::perms::owner_all);  // so TempDir can remove it
}

TEST_F(BadInput, EmptyFile) {
  test::write_text(dir / "empty.stl", "");
  expect_error(dir / "empty.stl", ErrorKind::kEmptyMesh, "is empty");
}

TEST_F(BadInput, TruncatedBinaryStl) {
  std::string bytes = binary_stl_bytes(test::make_icosphere(1));
  bytes.resize(bytes.size() - 30);
  test::write_text(dir / "cut.stl", bytes);
  expect_error(dir / "cut.stl", ErrorKind::kMalformedFile, "truncated");
}

TEST_F(BadInput, HugeTriangleCountInStlHeader) {
  std::string bytes = binary_stl_bytes(test::make_cube());
  const std::uint32_t ten_gb = 200'000'000;  // 200 M triangles = 10 GB of records
  std::memcpy(bytes.data() + 80, &ten_gb, 4);
  test::write_text(dir / "huge.stl", bytes);
  expect_error(dir / "huge.stl", ErrorKind::kSizeLimit, "200000000 triangles");
}

TEST_F(BadInput, HugeCountsInPlyAndOffHeaders) {
  test::write_text(dir / "huge.ply",
                   "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                   "property float z\nelement face 1000000000\nproperty list uchar int vertex_indices\nend_header\n");
  expect_error(dir / "huge.ply", ErrorKind::kSizeLimit, "1000000000 face");
  test::write_text(dir / "huge.off", "OFF\n100000000000 1 0\n0 0 0\n");
  expect_error(dir / "huge.off", ErrorKind::kSizeLimit, "2^31");
  test::write_text(dir / "big.off", "OFF\n300000000 300000000 0\n0 0 0\n");
  expect_error(dir / "big.off", ErrorKind::kSizeLimit, "300000000 vertices");
}

TEST_F(BadInput, FaceIndexOutOfRange) {
  test::write_text(dir / "index.ply",
                   "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  expect_error(dir / "index.ply", ErrorKind::kInvalidMesh, "refers to vertex 7");
  test::write_text(dir / "index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n");
  // CGAL casts OFF indices unchecked: the preflight checks them first.
  expect_error(dir / "index.off", ErrorKind::kMalformedFile, "names vertex 9, not one of the file's 3");
  test::write_text(dir / "negative.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -4\n");
  expect_error(dir / "negative.off", ErrorKind::kMalformedFile, "names vertex -4");
}

TEST_F(BadInput, NanAndInfCoordinates) {
  std::string bytes = binary_stl_bytes(test::make_cube());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bytes.data() + 84 + 12, &nan, 4);
  test::write_text(dir / "nan.stl", bytes);
  expect_error(dir / "nan.stl", ErrorKind::kInvalidMesh, "non-finite");

  test::write_ply_binary(dir / "inf.ply", test::make_cube());
  std::string ply = test::read_text(dir / "inf.ply");
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(ply.data() + ply.find("end_header\n") + 11 + 4, &inf, 4);
  test::write_text(dir / "inf.ply", ply);
  expect_error(dir / "inf.ply", ErrorKind::kInvalidMesh, "non-finite");
}

TEST_F(BadInput, ZeroFaces) {
  test::write_text(dir / "points.ply",
                   "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  expect_error(dir / "points.ply", ErrorKind::kEmptyMesh, "no faces");
  std::string header(80, ' ');
  header += std::string(4, '\0');
  test::write_text(dir / "zero.stl", header);
  expect_error(dir / "zero.stl", ErrorKind::kEmptyMesh, "no vertices and no faces");
  test::write_text(dir / "cloud.ply",
                   "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                   "end_header\n0 0 0\n");
  expect_error(dir / "cloud.ply", ErrorKind::kEmptyMesh, "point cloud");
}

TEST_F(BadInput, NotAMesh) {
  test::write_text(dir / "notes.txt", "shopping list\n");
  expect_error(dir / "notes.txt", ErrorKind::kUnsupportedFormat, "unknown mesh format");
  test::write_text(dir / "photo.ply", std::string("\x89PNG\r\n\x1a\n", 8) + std::string(100, '\0'));
  expect_error(dir / "photo.ply", ErrorKind::kMalformedFile, "not a PLY file");
  test::write_text(dir / "prose.stl", "hello, world\n");
  expect_error(dir / "prose.stl", ErrorKind::kMalformedFile, "too short for a binary STL");
  test::write_text(dir / "prose.obj", "This is not geometry.\nJust words.\n");
  expect_error(dir / "prose.obj", ErrorKind::kMalformedFile, "not a valid obj file");
  test::write_text(dir / "points.obj", "v 0 0 0\nv 1 0 0\n");
  expect_error(dir / "points.obj", ErrorKind::kMalformedFile, "empty file?");
  test::write_text(dir / "binary.obj", std::string("v 0 0 0\n\0\0\0", 11));
  expect_error(dir / "binary.obj", ErrorKind::kMalformedFile, "binary data");
  test::write_text(dir / "bad.3mf", "not a zip archive");
  expect_error(dir / "bad.3mf", ErrorKind::kMalformedFile, "is not a zip archive");
}

TEST_F(BadInput, BrokenAsciiFiles) {
  test::write_text(dir / "cut.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0");
  expect_error(dir / "cut.stl", ErrorKind::kMalformedFile, "not a valid stl file");
  test::write_text(dir / "noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  expect_error(dir / "noend.ply", ErrorKind::kMalformedFile, "end_header");
  test::write_text(dir / "short.ply",
                   "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0 3 0 1\n");
  expect_error(dir / "short.ply", ErrorKind::kMalformedFile, "not a valid ply file");
  test::write_text(dir / "line.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
  expect_error(dir / "line.off", ErrorKind::kMalformedFile, "at least 3");
}

}  // namespace
}  // namespace coverpath
