// A directory of the running GoogleTest case's own, for the files it writes.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace heft::test {

/// HEFT_TEST_TMPDIR/<suite>.<test>/ (made if missing), the directory of the running case alone.
/// CTest runs every GoogleTest case as a process of its own, several at once, so two cases that
/// write a file of the same name must never share a directory. A '/' of a parameterised name
/// becomes '_'. Outside a case (a suite's set-up) the directory is <suite> or, with no suite
/// running either, "no_test".
inline std::filesystem::path TestTmpDir() {
  const ::testing::UnitTest* unit = ::testing::UnitTest::GetInstance();
  std::string leaf = "no_test";
  if (const ::testing::TestInfo* info = unit->current_test_info()) {
    leaf = std::string(info->test_suite_name()) + "." + info->name();
  } else if (const ::testing::TestSuite* suite = unit->current_test_suite()) {
    leaf = suite->name();
  }
  for (char& c : leaf) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path dir = std::filesystem::path(HEFT_TEST_TMPDIR) / leaf;
  std::filesystem::create_directories(dir);
  return dir;
}

/// The path of the file `name` in TestTmpDir().
inline std::string TestTmpPath(const std::string& name) { return (TestTmpDir() / name).string(); }

}  // namespace heft::test
