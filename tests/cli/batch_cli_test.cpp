// hrad batch through the real binary: manifests (JSON, CSV, a folder), the
// memory it shares, and the refusals of a bad manifest. The kill and resume
// of a batch is tests/cli/batch.sh.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_fixture.h"

namespace {

using hrad_cli_test::CliTest;
using hrad_cli_test::ReadFile;
using hrad_cli_test::RunResult;

std::vector<nlohmann::json> Events(const std::string& out) {
  std::vector<nlohmann::json> events;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) events.push_back(nlohmann::json::parse(line));
  return events;
}

class BatchTest : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    ASSERT_EQ(Run("-q generate cornell -o " + Path("cornell.glb")).exit_code, 0);
  }
  // The manifest `text` in the test's folder, as NAME.
  std::string Manifest(const std::string& name, const std::string& text) const {
    std::ofstream(Path(name)) << text;
    return Path(name);
  }
};

// Every refusal names the manifest and the entry, exits 1 and runs nothing.
TEST_F(BatchTest, ABadManifestIsRefusedBeforeAnythingRuns) {
  struct Case {
    const char* file;
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"a.json", "[\"cornell.glb\", {\"scene\": \"cornell.glb\", \"colour\": 1}]", "a.json: entry 2: unknown field \"colour\""},
      {"b.json", "[{\"scene\": \"cornell.glb\", \"options\": \"--store s\"}]", "b.json: entry 1: option --store is not allowed"},
      {"c.json", "[{\"scene\": \"cornell.glb\", \"options\": [\"--memory\", \"1MiB\"]}]", "c.json: entry 1: option --memory is not allowed here (give the scene's budget as its memory field)"},
      {"d.json", "[\"cornell.glb\", \"cornell.glb\"]", "d.json: entry 2: a second scene named cornell"},
      {"e.json", "[{\"scene\": \"cornell.glb\", \"memory\": \"lots\"}]", "e.json: entry 1: memory: "},
      {"f.json", "[{\"scene\": \"cornell.obj\"}]", "f.json: entry 1: cornell.obj is not a .glb, .gltf or .mgf file"},
      {"g.json", "{\"scenes\": [", "g.json: not valid JSON"},
      {"h.json", "[]", "h.json: the manifest names no scene"},
      {"i.csv", "scene,output\ncornell.glb\n", "i.csv: line 2: 1 fields where the header has 2"},
      {"j.csv", "scene,colour\n", "j.csv: line 1: unknown column \"colour\""},
      {"k.csv", "scene\n\"cornell.glb\n", "k.csv: line 2: a quoted field is not closed"},
      {"l.csv", "scene,output\ncornell.glb,lit.png\n", "l.csv: line 2: output lit.png is not a .glb or .gltf file"},
      {"m.txt", "cornell.glb\n", "m.txt: a batch is a folder of scenes or a .json or .csv manifest"},
      {"n.csv", "scene,name,output\ncornell.glb,a,lit.glb\ncornell.glb,b,./lit.glb\n", "n.csv: line 3: a second scene writes ./lit.glb"},
  };
  for (const Case& c : cases) {
    RunResult r = Run("batch " + Manifest(c.file, c.text) + " -o " + Path("out"));
    EXPECT_EQ(r.exit_code, 1) << c.file;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.file << ": " << r.err;
    EXPECT_EQ(r.out, "") << c.file;  // no event: nothing ran
  }
  std::filesystem::create_directories(Path("none"));
  RunResult r = Run("batch " + Path("none") + " -o " + Path("out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("none: the folder holds no .glb, .gltf or .mgf scene"), std::string::npos) << r.err;
}

// A CSV manifest, two scenes at once under one budget: each gets half, as
// the shooting solver's --memory, and its own output where the row says.
TEST_F(BatchTest, ACsvManifestSharesTheBatchMemory) {
  std::filesystem::create_directories(Path("lit"));
  const std::string manifest = Manifest("scenes.csv",
                                        "# name, then the scene\n"
                                        "name,scene,output,options\n"
                                        "first,cornell.glb,lit/first.glb,\n"
                                        "\"second, shot\",cornell.glb,,\"--epsilon 2e-4\"\n");
  RunResult r = Run("batch " + manifest + " -o " + Path("out") + " --jobs 2 --memory 800KB");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int started = 0, finished = 0;
  for (const nlohmann::json& e : Events(r.out)) {
    if (e["event"] == "started") {
      ++started;
      EXPECT_EQ(e["memory_bytes"].get<uint64_t>(), 400000u) << e;
    }
    finished += e["event"] == "finished";
  }
  EXPECT_EQ(started, 2);
  EXPECT_EQ(finished, 2);
  // Sampled while both ran: at least one solve's resident memory.
  const nlohmann::json summary = Events(r.out).back();
  EXPECT_EQ(summary["event"], "summary");
  EXPECT_GT(summary["peak_resident_bytes"].get<uint64_t>(), 4u << 20) << summary;
  EXPECT_TRUE(std::filesystem::exists(Path("lit/first.glb")));
  EXPECT_TRUE(std::filesystem::exists(Path("out/second__shot.glb")));  // the name made safe for a file
  const nlohmann::json stats = nlohmann::json::parse(ReadFile(Path("out/second__shot.stats.json")));
  EXPECT_EQ(stats["mem_budget_bytes"].get<uint64_t>(), 400000u);
  EXPECT_DOUBLE_EQ(stats["epsilon"].get<double>(), 2e-4);
  // A scene whose own budget is more than the batch's fails; the others run.
  const std::string big = Manifest("big.json", "[\"cornell.glb\", {\"scene\": \"cornell.glb\", \"name\": \"big\", \"memory\": \"2MB\"}]");
  r = Run("batch " + big + " -o " + Path("out2") + " --memory 1MB");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("hrad: error: big: its memory (2000000 bytes) is more than the batch's --memory"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(std::filesystem::exists(Path("out2/cornell.glb")));
}

// A folder: its scenes by name; changed options solve a finished scene again.
TEST_F(BatchTest, AFolderIsABatchAndChangedOptionsSolveAgain) {
  std::filesystem::create_directories(Path("scenes"));
  std::filesystem::copy_file(Path("cornell.glb"), Path("scenes/b.glb"));
  std::filesystem::copy_file(Path("cornell.glb"), Path("scenes/a.glb"));
  std::ofstream(Path("scenes/notes.txt")) << "not a scene";
  RunResult r = Run("batch " + Path("scenes") + " -o " + Path("out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> started;
  for (const nlohmann::json& e : Events(r.out))
    if (e["event"] == "started") started.push_back(e["scene"]);
  EXPECT_EQ(started, (std::vector<std::string>{"a", "b"}));
  EXPECT_NE(r.err.find("2 scenes: 2 finished"), std::string::npos) << r.err;

  r = Run("batch " + Path("scenes") + " -o " + Path("out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("2 scenes: 0 finished, 2 skipped"), std::string::npos) << r.err;
  // Another global option is another command: solved again.
  r = Run("batch " + Path("scenes") + " -o " + Path("out") + " --no-merge-quads");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("2 scenes: 2 finished"), std::string::npos) << r.err;
}

// Scenes without a budget at --jobs 2 plan their own, each against half of
// what the batch may use; the share, which moves with the machine's free
// memory, does not make a finished scene another command.
TEST_F(BatchTest, ScenesWithoutABudgetShareTheMemoryTheyPlanAgainst) {
  std::filesystem::create_directories(Path("scenes"));
  std::filesystem::copy_file(Path("cornell.glb"), Path("scenes/a.glb"));
  std::filesystem::copy_file(Path("cornell.glb"), Path("scenes/b.glb"));
  RunResult r = Run("batch " + Path("scenes") + " -o " + Path("out") + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json one = nlohmann::json::parse(ReadFile(Path("out/a.stats.json")));
  EXPECT_EQ(one["memory_limit_source"], "--memory-limit");
  EXPECT_GT(one["memory_limit_bytes"].get<uint64_t>(), 0u);
  EXPECT_EQ(one["memory_plan"], "auto: in core");
  r = Run("batch " + Path("scenes") + " -o " + Path("out") + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("2 scenes: 0 finished, 2 skipped"), std::string::npos) << r.err;
  // One at a time, each scene plans against all of it (its own finding).
  r = Run("batch " + Path("scenes") + " -o " + Path("one") + " --jobs 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(nlohmann::json::parse(ReadFile(Path("one/a.stats.json")))["memory_limit_source"], "--memory-limit");
}

}  // namespace
