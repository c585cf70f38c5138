#include "coverpath/io/artifacts.h"

#include "coverpath/core/exceptions.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

TEST(Artifacts, AtomicWriteReplacesWholeFile) {
  test::TempDir dir;
  write_file_atomic(dir / "a.json", "first version, longer than the second\n");
  write_file_atomic(dir / "a.json", "second\n");
  EXPECT_EQ(test::read_text(dir / "a.json"), "second\n");
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);  // no temporary left
}

TEST(Artifacts, AtomicWriteIntoMissingFolderFailsCleanly) {
  test::TempDir dir;
  try {
    write_file_atomic(dir / "no" / "such" / "a.json", "x");
    FAIL();
  } catch (const OutputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kOutputFailed);
    EXPECT_NE(std::string(e.what()).find("a.json"), std::string::npos);
  }
}

// The temporary goes beside its target, never into the working folder: a
// rename is atomic only within one file system, and a crash must not leave
// litter where the user runs the tool. Here the working folder is gone.
TEST(Artifacts, AtomicWriteDoesNotUseTheWorkingFolder) {
  test::TempDir out;
  const fs::path before = fs::current_path();
  {
    test::TempDir gone;
    fs::current_path(gone.path());
    fs::remove(gone.path());
    EXPECT_NO_THROW(write_file_atomic(out / "a.json", "{}\n"));
    fs::current_path(before);
    fs::create_directory(gone.path());  // for its destructor
  }
  EXPECT_EQ(test::read_text(out / "a.json"), "{}\n");
}

TEST(Artifacts, OutputDirRules) {
  test::TempDir dir;
  prepare_output_dir(dir / "new" / "nested", false);
  EXPECT_TRUE(fs::is_directory(dir / "new" / "nested"));
  prepare_output_dir(dir / "new" / "nested", false);  // empty: fine
  test::write_text(dir / "new" / "nested" / "x", "x");
  try {
    prepare_output_dir(dir / "new" / "nested", false);
    FAIL();
  } catch (const OutputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kOutputExists);
  }
  // --force: the folder is taken as it is; files of other names stay, a
  // file of the same name is replaced whole when it is written.
  test::write_text(dir / "new" / "nested" / "report.json", "stale, and longer than what replaces it");
  EXPECT_NO_THROW(prepare_output_dir(dir / "new" / "nested", true));
  EXPECT_EQ(test::read_text(dir / "new" / "nested" / "x"), "x");
  EXPECT_EQ(test::read_text(dir / "new" / "nested" / "report.json"), "stale, and longer than what replaces it");
  write_file_atomic(dir / "new" / "nested" / "report.json", "{}\n");
  EXPECT_EQ(test::read_text(dir / "new" / "nested" / "report.json"), "{}\n");
  EXPECT_EQ(test::read_text(dir / "new" / "nested" / "x"), "x");
  test::write_text(dir / "plain", "x");
  EXPECT_THROW(prepare_output_dir(dir / "plain", true), OutputError);
}

}  // namespace
}  // namespace coverpath
