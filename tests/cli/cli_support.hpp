#pragma once
// Running the heft binary from tests, as a user runs it.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "support/test_tmp.hpp"

struct CliRun {
  int code;
  std::string out;  // stdout and stderr together
};

/// The heft binary the tests run: HEFT_CLI_PATH (the one built beside them), or the one the
/// environment variable HEFT_CLI_UNDER_TEST names — to check that a regression test fails on an
/// older heft (docs/hardening.md). Only Heft() and LiveProcess (live_support.hpp) follow it.
inline std::string HeftPath() {
  const char* other = std::getenv("HEFT_CLI_UNDER_TEST");
  return other != nullptr && *other != '\0' ? std::string(other) : std::string(HEFT_CLI_PATH);
}

/// Whether the heft under test is built with AddressSanitizer (it references __asan_init), which
/// reserves terabytes of address space and so cannot run under an address-space cap.
inline bool HeftIsSanitized() {
  static const bool sanitized = [] {
    std::FILE* f = std::fopen(HeftPath().c_str(), "rb");
    if (f == nullptr) return false;
    std::string bytes;
    std::array<char, 1 << 16> buf{};
    for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), f)) > 0;) bytes.append(buf.data(), n);
    std::fclose(f);
    return bytes.find("__asan_init") != std::string::npos;
  }();
  return sanitized;
}

inline CliRun Heft(const std::string& args) {
  const std::string cmd = HeftPath() + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  CliRun r{-1, {}};
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) r.out += buf.data();
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// A file of this test's own (tests/support/test_tmp.hpp).
inline std::string Tmp(const std::string& name) {
  return heft::test::TestTmpPath(name);
}

