// The fixture of the command-line tests: the real `hrad` binary run in a
// folder of the test's own, its exit code and output captured.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace hrad_cli_test {

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // The process id too: two suites run at once (a CI clone beside a
    // sanitizer build) must not share, and remove, each other's folders.
    dir_ = std::filesystem::temp_directory_path() /
           ("hrad_cli_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Runs hrad with `args` (a shell-quoted string), stdin closed.
  RunResult Run(const std::string& args) const {
    const std::string cmd = std::string(HRAD_BINARY_DIR) + "/tools/hrad " + args + " >" + Path("stdout") +
                            " 2>" + Path("stderr") + " </dev/null";
    int raw = std::system(cmd.c_str());
    RunResult r;
    r.exit_code = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    r.out = ReadFile(Path("stdout"));
    r.err = ReadFile(Path("stderr"));
    return r;
  }

  nlohmann::json Info(const std::string& scene) const {
    RunResult r = Run("info --json " + scene);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  }

  std::filesystem::path dir_;
};

}  // namespace hrad_cli_test
