// The fuzz targets' contracts in the ordinary unit suite: every seed of tests/fuzz/corpus/<target>/
// (and the shipped configs, which scripts/fuzz also seeds the config target with) and every
// reproducer of tests/fuzz/regressions/<target>/, a crash or contract violation that fuzzing
// once found, must pass the target's checks (tests/fuzz/fuzz_targets.h). So a fixed bug stays
// fixed without clang or libFuzzer, and a seed that the code stops accepting shows here first.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/telemetry_read.h"
#include "fuzz/fuzz_targets.h"
#include "protocol/protocol.h"

namespace armctl {
namespace {

namespace fs = std::filesystem;

// The regular files of `dir`, sorted so that failures read the same on every run; none if the
// directory does not exist (git keeps no empty regressions directory).
std::vector<fs::path> fz_files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string fz_read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const fuzz::Target& fz_target(std::string_view name) {
  for (const fuzz::Target& t : fuzz::kTargets) {
    if (name == t.name) return t;
  }
  throw std::logic_error("no fuzz target " + std::string(name));
}

// Runs the target over the files; returns how many there were.
std::size_t fz_run_all(const fuzz::Target& target, const std::vector<fs::path>& files) {
  for (const fs::path& p : files) {
    const std::string bytes = fz_read_bytes(p);
    EXPECT_EQ(target.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), "")
        << p.string();
  }
  return files.size();
}

const fs::path fz_fuzz_dir = fs::path(ARMCTL_SOURCE_DIR) / "tests" / "fuzz";

class FuzzRegressions : public ::testing::TestWithParam<const char*> {};

TEST_P(FuzzRegressions, SeedCorpusKeepsTheContract) {
  const fuzz::Target& t = fz_target(GetParam());
  std::vector<fs::path> files = fz_files_in(fz_fuzz_dir / "corpus" / t.name);
  if (std::string_view(t.name) == "config") {
    for (const fs::path& p : fz_files_in(fs::path(ARMCTL_SOURCE_DIR) / "config")) {
      if (p.extension() == ".yaml") files.push_back(p);
    }
  }
  // An empty corpus would make the fuzzer start from nothing and this test pass vacuously.
  EXPECT_GT(fz_run_all(t, files), 2u) << "seed corpus of " << t.name;
}

TEST_P(FuzzRegressions, FoundCrashesStayFixed) {
  const fuzz::Target& t = fz_target(GetParam());
  fz_run_all(t, fz_files_in(fz_fuzz_dir / "regressions" / t.name));
}

INSTANTIATE_TEST_SUITE_P(Fuzz, FuzzRegressions,
                         ::testing::Values("config", "request", "framer", "telemetry"),
                         [](const auto& info) { return std::string(info.param); });

// The checks themselves must bite, or the two tests above prove nothing.
TEST(FuzzContracts, CatchBrokenInputsAsTheyShould) {
  const auto run = [](std::string_view target, std::string_view text) {
    return fz_target(target).run(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  };
  // Well-formed and malformed inputs alike keep the contract...
  EXPECT_EQ(run("request", R"({"cmd":"reload","file":"/etc/armctl/x.yaml"})"), "");
  EXPECT_EQ(run("request", R"({"cmd":"launch"})"), "");
  EXPECT_EQ(run("request", "not json"), "");
  EXPECT_EQ(run("telemetry", "tick,t,state,y1,y2,yd1,yd2,u1,u2,ec\n0,0,Running,1,2,3,4,5,6,x\n"),
            "");
  EXPECT_EQ(run("config", "loop: [unclosed"), "");
  // ...and the helpers that judge them reject what they must.
  EXPECT_FALSE(fuzz::fz_is_utf8("\xC0\xAF"));      // overlong '/'
  EXPECT_FALSE(fuzz::fz_is_utf8("\xED\xA0\x80"));  // a surrogate
  EXPECT_FALSE(fuzz::fz_is_utf8("\xE2\x82"));      // truncated
  EXPECT_TRUE(fuzz::fz_is_utf8("\xE2\x82\xAC and \xF0\x9F\x98\x80"));
  EXPECT_NE(fuzz::fz_check_telemetry_error("fuzz.csv:9: x", "a\nb\n"), "");
  EXPECT_NE(fuzz::fz_check_telemetry_error("other.csv: x", "a\n"), "");
  EXPECT_EQ(fuzz::fz_check_telemetry_error("fuzz.csv:2: x", "a\nb"), "");
}

// What the fixes for the fuzzers' findings refuse, and how they say so.
TEST(FuzzFindings, RefusedWithAMessageThatNamesTheProblem) {
  std::string error;
  EXPECT_FALSE(parse_request("{\"cmd\":\"r\xe9load\"}", error));
  EXPECT_EQ(error, "request is not valid UTF-8");
  EXPECT_FALSE(parse_request(R"({"cmd":"reload","file":"/tmp/a\u0000.yaml"})", error));
  EXPECT_EQ(error, "field 'file' holds a NUL character");
  EXPECT_FALSE(parse_request("{\"\\\xd8\xa0", error));
  EXPECT_EQ(error.find('\xd8'), std::string::npos) << error;
  // yaml-cpp, which read the requests before, decoded this YAML escape to one raw byte 0x85.
  EXPECT_FALSE(parse_request(R"({"cmd":"\N"})", error));
  EXPECT_EQ(error.rfind("malformed JSON at column 10: ", 0), 0u) << error;
  EXPECT_NE(error.find("forbidden character after backslash"), std::string::npos) << error;
  EXPECT_TRUE(parse_request(R"({"cmd":"reload","file":"/tmp/\u00e9.yaml"})", error)) << error;

  const auto telemetry_error = [](const std::string& text) -> std::string {
    std::istringstream in(text);
    try {
      (void)parse_telemetry_csv(in, "run.csv");
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  const std::string head = "tick,t,state,y1,y2,yd1,yd2,u1,u2,ec,fault,wake_latency_us,exec_us\n";
  // 256 once wrapped to "none" in the uint8_t enum: a fault row read as a healthy one.
  EXPECT_EQ(telemetry_error(head + "0,0,Fault,1,2,3,4,5,6,7,256,1,1\n"),
            "run.csv:2: column fault: unknown fault code 256");
  EXPECT_EQ(telemetry_error(head + "0,0,Fault,1,2,3,4,5,6,7,17,1,1\n"),
            "run.csv:2: column fault: unknown fault code 17");
  EXPECT_NE(telemetry_error(head + "0,0,Running,1,2,3,4,5,6,7,0,5e15,1\n")
                .find("run.csv:2: column wake_latency_us"),
            std::string::npos);
  EXPECT_NE(telemetry_error(head + "0,0,Running,1,2,3,4,5,6,7,0,1,nan\n")
                .find("run.csv:2: column exec_us"),
            std::string::npos);
  EXPECT_EQ(telemetry_error(head + "0,0,Fault,1,2,3,4,5,6,7,10,999.5,-0.001\n"), "");
}

}  // namespace
}  // namespace armctl
