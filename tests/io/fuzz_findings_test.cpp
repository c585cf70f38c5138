// What the fuzzers found (fuzz/corpus/NAME/regression-*), each written out
// here so that the message a user gets is checked, not only that the process
// survives. Before the fixes each of these aborted the process or ran into
// undefined behaviour inside a parser.

#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/robot/cell.h"
#include "coverpath/segment/ccvt.h"
#include "coverpath/segment/segmentation_io.h"
#include "support/fixtures.h"

#include "../../fuzz/fuzz_meshes.h"

#include <gtest/gtest.h>
#include <minizip/unzip.h>
#include <minizip/zip.h>

#include <functional>
#include <map>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

template <class E>
void expect_message(const std::function<void()>& run, const std::string& phrase, ErrorKind kind) {
  try {
    run();
    ADD_FAILURE() << "no error; wanted '" << phrase << "'";
  } catch (const E& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
  }
}

void expect_mesh_error(const fs::path& path, const std::string& phrase, ErrorKind kind = ErrorKind::kMalformedFile) {
  expect_message<InputError>([&] { read_mesh(path); }, phrase, kind);
}

const char* kPlyVertices = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";

TEST(FuzzFindings, PlyHeaders) {
  test::TempDir dir;
  // CGAL appends a property to the last element without checking there is one.
  test::write_text(dir / "orphan.ply", "ply\nformat ascii 1.0\nproperty float x\n" + std::string(kPlyVertices) +
                                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n");
  expect_mesh_error(dir / "orphan.ply", "line 3 declares a property before any 'element'");
  // A count too large for an integer was cast to one while writing the message.
  test::write_text(dir / "count.ply", "ply\nformat ascii 1.0\nelement vertex 1e109\nproperty float x\n"
                                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n");
  expect_mesh_error(dir / "count.ply", "1e+109 vertex elements", ErrorKind::kSizeLimit);
  // NaN passed the "not negative" test of the counts.
  test::write_text(dir / "nan.ply", "ply\nformat ascii 1.0\nelement vertex nan\nproperty float x\n"
                                    "element face 1\nproperty list uchar int vertex_indices\nend_header\n");
  expect_mesh_error(dir / "nan.ply", "element 'vertex' has an invalid count 'nan'");
  // 26 million items with no properties: CGAL looped over them for minutes.
  test::write_text(dir / "empty.ply", "ply\nformat binary_little_endian 1.0\nelement marker 25989493\n" +
                                          std::string(kPlyVertices) +
                                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n");
  expect_mesh_error(dir / "empty.ply", "element 'marker' declares 25989493 items but no properties");
  test::write_text(dir / "type.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty quad x\n"
                                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n");
  expect_mesh_error(dir / "type.ply", "unknown type");
}

TEST(FuzzFindings, PlyListCounts) {
  test::TempDir dir;
  // A 32-bit list count is an allocation CGAL makes before it reads the list.
  const std::string header = "ply\nformat ascii 1.0\n" + std::string(kPlyVertices) +
                             "element face 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  test::write_text(dir / "ascii.ply", header + "2000000000 0 1 2\n");
  expect_mesh_error(dir / "ascii.ply", "face 0 has a list of 2000000000 items, more corners than the file's 3 vertices");
  test::write_text(dir / "negative.ply", header + "-3 0 1 2\n");
  expect_mesh_error(dir / "negative.ply", "a list of -3 items");
  // The same in binary, big-endian, after a vertex element.
  std::string binary = "ply\nformat binary_big_endian 1.0\n" + std::string(kPlyVertices) +
                       "element face 1\nproperty list uint int vertex_indices\nend_header\n";
  binary += std::string(36, '\0');
  binary += std::string("\x7f\xff\xff\xff", 4) + std::string(12, '\0');
  test::write_text(dir / "binary.ply", binary);
  expect_mesh_error(dir / "binary.ply", "a list of 2147483647 items");
  // A sound file with 32-bit counts still reads.
  test::write_text(dir / "fine.ply", header + "3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "fine.ply").mesh.num_faces(), 1);
}

// A second format line (CGAL switched to it) and an element declared twice:
// the header check and CGAL disagreed on the body, and CGAL allocated a
// 5 GB list (found by CI's 30 s run).
TEST(FuzzFindings, PlyHeaderRepeats) {
  test::TempDir dir;
  test::write_text(dir / "formats.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                        "format ascii 1.0\nend_header\n");
  expect_mesh_error(dir / "formats.ply", "PLY header line 5 repeats 'format'");
  test::write_text(dir / "twice.ply", "ply\nformat ascii 1.0\nelement face 0\nelement face 12\n"
                                      "property list uchar int vertex_indices\nend_header\n");
  expect_mesh_error(dir / "twice.ply", "declares element 'face' a second time");
  // Binary bytes in the header, with "format ascii" run in after them (CI's
  // 30 s run: CGAL read a list count from uninitialised data and looped for
  // seconds to minutes, differently each run). Only the PLY keywords pass.
  std::string garbled = "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\n";
  garbled += std::string("pro\xa3<\0\0\0\0\n", 10) + "format ascii 1.0\nelement face 1\n"
             "property list uchar int vertex_indices\nend_header\n";
  test::write_text(dir / "garbled.ply", garbled);
  expect_mesh_error(dir / "garbled.ply", "PLY header line 5 starts with 'pro");
  expect_mesh_error(dir / "garbled.ply", "which is not a PLY header keyword");
  test::write_text(dir / "keywords.ply", "ply\nformat ascii 1.0\ncomment made by hand\nobj_info one triangle\n"
                                         "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                         "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                         "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "keywords.ply").mesh.num_faces(), 1);
}

TEST(FuzzFindings, OffFaces) {
  test::TempDir dir;
  const std::string vertices = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  test::write_text(dir / "corners.off", vertices + "4294967295 0 1 2\n");
  expect_mesh_error(dir / "corners.off", "face 0 claims 4294967295 corners, more than the file's 3 vertices");
  test::write_text(dir / "negative.off", vertices + "-118 0 1 2\n");
  expect_mesh_error(dir / "negative.off", "starts with '-118' where its number of corners belongs");
  test::write_text(dir / "nan.off", "OFF\nnan 1 0\n0 0 0\n");
  expect_mesh_error(dir / "nan.off", "line 2: the OFF header's vertex count 'nan' is not a whole number");
  // CGAL doubled an edge count of 2^31 - 1 in an int; coverpath's reader
  // does not use the edge count.
  test::write_text(dir / "edges.off", "OFF\n3 1 2147483647\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "edges.off").mesh.num_faces(), 1);
  // BINARY on its own line, or run into other letters: CGAL reads the
  // counts as big-endian integers from the next line ("4 1 " is 875,569,440
  // vertices) and overflowed an int estimating the half-edges.
  test::write_text(dir / "binary.off", "OFF\n# a\nBINARY\n4 1 0\nNA X# a q0\n0 1 0\n4 0 1 2 0\n");
  expect_mesh_error(dir / "binary.off", "is a binary OFF", ErrorKind::kUnsupportedFormat);
  test::write_text(dir / "binary-n.off", "nOFF BINARY-1OFF\n42 80 0\n");
  expect_mesh_error(dir / "binary-n.off", "is a binary OFF", ErrorKind::kUnsupportedFormat);
  // nOFF's dimension "1-111": CGAL read 1, then -111 vertices.
  test::write_text(dir / "dimension.off", "nOFF\n#0.\n1-111  \n1 1");
  expect_mesh_error(dir / "dimension.off", "gives the dimension '1-111'");
  test::write_text(dir / "n3.off", "nOFF 3\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "n3.off").mesh.num_faces(), 1);
  test::write_text(dir / "billion.off", "OFF\n600000000 600000000 0\n");
  expect_mesh_error(dir / "billion.off", "600000000 vertices and 600000000 faces", ErrorKind::kSizeLimit);
  // STOFF vertices carry texture coordinates, which CGAL read out of bounds
  // even on a sound file. coverpath's reader skips them, and still wants them.
  test::write_text(dir / "texture.off", "STOFF\n3 1 0\n0 0 0\n1 0 0 0.5 0.5\n0 1 0 1 1\n3 0 1 2\n");
  expect_mesh_error(dir / "texture.off", "line 3: OFF vertex 0 has 3 numbers; a vertex of 'STOFF' needs at least 5");
  test::write_text(dir / "textured.off", "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 0.5 0.5\n0 1 0 1 1\n3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "textured.off").mesh.num_faces(), 1);
  test::write_text(dir / "normals.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0\n3 0 1 2\n");
  expect_mesh_error(dir / "normals.off", "OFF vertex 2 has 3 numbers; a vertex of 'NOFF' needs at least 6");
  // COFF colours: CGAL indexed its colour map with a negative number and
  // cast out-of-range values to bytes (UB). coverpath does not use colours:
  // any up to four numbers read, words and a fifth number are refused.
  const std::string coff = "COFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2";
  for (const char* fine : {" -10\n", " 300 0 0\n", " 0.5 0.5\n", " 255 0 128\n", " 0.5 0.25 1 1\n", " 7\n", "\n"}) {
    test::write_text(dir / "coloured.off", coff + fine);
    EXPECT_EQ(read_mesh(dir / "coloured.off").mesh.num_faces(), 1) << fine;
  }
  test::write_text(dir / "vertex-colour.off", "COFF\n3 1 0\n0 0 0 -0.5 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "vertex-colour.off").mesh.num_faces(), 1);
  test::write_text(dir / "five-colour.off", coff + " 1 2 3 4 5\n");
  expect_mesh_error(dir / "five-colour.off", "line 6: OFF face 0 has 5 numbers after its 3 corners");
  test::write_text(dir / "word-colour.off", coff + " red\n");
  expect_mesh_error(dir / "word-colour.off", "OFF face 0 has 'red' after its corners");
  // Fewer indices than corners: CGAL counted the shortfall as colours.
  test::write_text(dir / "short-face.off", "COFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 2\n");
  expect_mesh_error(dir / "short-face.off", "OFF face 0 lists 3 of its 4 corners on its line");
  test::write_text(dir / "empty-face.off", "COFF\n0 1 12 0 -10\n");
  expect_mesh_error(dir / "empty-face.off", "OFF face 0 has 0 corners");
  // A binary OFF is refused: CGAL's binary reader trusts every count in it.
  std::string binary_off = "OFF BINARY\n";
  for (const std::uint32_t n : {3u, 1u, 0u}) {
    for (int b = 3; b >= 0; --b) binary_off += static_cast<char>((n >> (8 * b)) & 0xff);
  }
  binary_off += std::string(3 * 12 + 4 * 4, '\0');
  test::write_text(dir / "sound-binary.off", binary_off);
  expect_mesh_error(dir / "sound-binary.off", "is a binary OFF, which coverpath does not read",
                    ErrorKind::kUnsupportedFormat);
  test::write_text(dir / "index.off", vertices + "3 0 1 -1\n");
  expect_mesh_error(dir / "index.off", "names vertex -1");
  // A face may start on the line of the counts, as CGAL reads it.
  test::write_text(dir / "shared.off", "OFF\n#\"a quad\n0\n4 1 0100000000000 2 -0.\n");
  expect_mesh_error(dir / "shared.off", "face 0 claims 100000000000 corners");
  // Comments, blank lines and counts on the magic's line are skipped alike.
  test::write_text(dir / "fine.off", "OFF 3 1 0\n# vertices\n0 0 0\n\n1 0 0\n0 1 0 # last\n3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "fine.off").mesh.num_faces(), 1);
}

// Overwrites `length` bytes at every offset where `find` occurs plus `skip`.
void patch_all(std::string& bytes, const std::string& find, std::size_t skip, const std::string& with) {
  for (std::size_t at = bytes.find(find); at != std::string::npos; at = bytes.find(find, at + 1)) {
    bytes.replace(at + skip, with.size(), with);
  }
}

// The parts of a zip, by name.
std::map<std::string, std::string> zip_parts(const fs::path& path) {
  std::map<std::string, std::string> parts;
  unzFile zip = unzOpen64(path.c_str());
  for (int status = unzGoToFirstFile(zip); status == UNZ_OK; status = unzGoToNextFile(zip)) {
    char name[256] = {};
    unzGetCurrentFileInfo64(zip, nullptr, name, sizeof(name) - 1, nullptr, 0, nullptr, 0);
    unzOpenCurrentFile(zip);
    std::string data;
    char buffer[4096];
    for (int got; (got = unzReadCurrentFile(zip, buffer, sizeof(buffer))) > 0;) data.append(buffer, got);
    unzCloseCurrentFile(zip);
    parts[name] = data;
  }
  unzClose(zip);
  return parts;
}

void write_zip(const fs::path& path, const std::map<std::string, std::string>& parts) {
  zipFile zip = zipOpen64(path.c_str(), APPEND_STATUS_CREATE);
  for (const auto& [name, data] : parts) {
    zipOpenNewFileInZip(zip, name.c_str(), nullptr, nullptr, 0, nullptr, 0, nullptr, Z_DEFLATED, Z_DEFAULT_COMPRESSION);
    zipWriteInFileInZip(zip, data.data(), static_cast<unsigned>(data.size()));
    zipCloseFileInZip(zip);
  }
  zipClose(zip, nullptr);
}

TEST(FuzzFindings, ThreeMfZips) {
  test::TempDir dir;
  test::write_3mf(dir / "cube.3mf", test::make_cube(0.02));
  const std::string good = test::read_text(dir / "cube.3mf");
  ASSERT_EQ(read_mesh(dir / "cube.3mf").mesh.num_faces(), 12);
  // Assimp asserts (aborts) when a part's checksum is wrong: here every CRC
  // field, local (offset 14) and central (offset 16), is changed.
  std::string crc = good;
  patch_all(crc, std::string("PK\x03\x04", 4), 14, "\x01\x02\x03\x04");
  patch_all(crc, std::string("PK\x01\x02", 4), 16, "\x01\x02\x03\x04");
  test::write_text(dir / "crc.3mf", crc);
  expect_mesh_error(dir / "crc.3mf", "checksum is wrong");
  // ... and when the package has no model part to open.
  std::string renamed = good;
  patch_all(renamed, "3DModel.model", 0, "3DModel.mode_");
  test::write_text(dir / "nomodel.3mf", renamed);
  expect_mesh_error(dir / "nomodel.3mf", "holds no 3D model part");
  // A sound zip whose relationships name a model part it lacks reaches an
  // assertion inside Assimp: it throws instead of aborting.
  std::map<std::string, std::string> parts = zip_parts(dir / "cube.3mf");
  ASSERT_TRUE(parts.contains("_rels/.rels"));
  std::string& rels = parts["_rels/.rels"];
  const std::size_t at = rels.find("3DModel.model");
  ASSERT_NE(at, std::string::npos);
  rels.replace(at, 13, "Missing.model");
  write_zip(dir / "rels.3mf", parts);
  expect_mesh_error(dir / "rels.3mf", "Assimp's check");
}

TEST(FuzzFindings, CellKeysThatAreNotNames) {
  test::TempDir dir;
  // yaml-cpp threw a conversion error past the reader when a key was a list.
  test::write_text(dir / "cell.yaml", "part: {position: auto, [0.3, 0.6]: 1}\n");
  expect_message<CellError>([&] { read_cell_file(dir / "cell.yaml"); }, "'part' has a key that is a list or a map",
                            ErrorKind::kBadCell);
  test::write_text(dir / "top.yaml", "? [1, 2]\n: 3\n");
  expect_message<CellError>([&] { read_cell_file(dir / "top.yaml"); }, "has a key that is a list or a map",
                            ErrorKind::kBadCell);
}

TEST(FuzzFindings, SegmentationGeneratorsAndNormals) {
  test::TempDir dir;
  const TriMesh grid = fuzz::segmentation_mesh();
  const Segmentation seg = segment_ccvt(grid, {.num_clusters = 3});
  const Json good = segmentation_to_json(seg, {.num_clusters = 3});
  auto expect_refused = [&](const Json& json, const std::string& phrase) {
    test::write_text(dir / "seg.json", json.dump());
    expect_message<InputError>([&] { segmentation_from_json(dir / "seg.json", grid); }, phrase,
                               ErrorKind::kMalformedFile);
  };
  Json zero = good;
  zero["clusters"][2]["normal"] = {0.0, 0.0, 0.0};
  expect_refused(zero, "cluster 2 has a normal that is not a direction");
  Json moved = good;
  moved["clusters"][1]["generator"][2] = 0.5;  // off the grid's plane
  expect_refused(moved, "cluster 1's generator is not the point its generator_barycentric give");
  Json weights = good;
  weights["clusters"][0]["generator_barycentric"] = {2.0, -0.5, -0.5};
  expect_refused(weights, "cluster 0's generator is not the point");
  // A face index of 44 digits, which the JSON parser holds as a float (CI's
  // 30 s run: converting it to an integer overflowed, UBSan's abort).
  Json huge = good;
  huge["clusters"][0]["generator_face"] = 5.5555555555555555e43;
  expect_refused(huge, "cluster 0 has an invalid generator_face (not a face index)");
  Json fraction = good;
  fraction["clusters"][0]["generator_face"] = 1.5;
  expect_refused(fraction, "cluster 0 has an invalid generator_face");
  // The file as written still reads, generators and all.
  test::write_text(dir / "seg.json", good.dump());
  const Segmentation back = segmentation_from_json(dir / "seg.json", grid);
  for (std::size_t c = 0; c < seg.clusters.size(); ++c) {
    EXPECT_EQ(back.clusters[c].generator, seg.clusters[c].generator);
  }
}

}  // namespace
}  // namespace coverpath
