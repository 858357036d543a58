// Corruption sweep over plain and packed target files built in code (tests/fuzz/sample_sets.h)
// and over the committed *.mtp files of testdata/: every truncation, every single-bit flip and
// thousands of seeded random multi-bit flips and byte overwrites must be rejected with a clean
// error (kInvalidInput and a message; kUnsupported only when the flip lands in the version
// field), never crash or hang, and never decode silently to something else. The runtime reader
// (runtime.h) reads every case too and must not crash or disagree. Also replays every
// fuzzing finding kept in testdata/fuzz-regressions/. The counts are printed for
// docs/reliability.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "../fuzz/check.h"
#include "../fuzz/sample_sets.h"
#include "../fuzz/targets.h"
#include "mutation_sweep.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/obj.h"
#include "morphpack/formats/target_file.h"

using namespace morphpack;
namespace fs = std::filesystem;

namespace {

constexpr size_t kVersionMajorOffset = 4;  // u16 after the magic
constexpr int kRandomMutationsPerFile = 2000;
constexpr double kMaxSecondsPerRead = 1.0;

struct SweepCounts {
  size_t truncations = 0;
  size_t single_flips = 0;
  size_t random_mutations = 0;
  size_t rejected = 0;
  size_t accepted_identical = 0;
};

// Reads `bytes` and records a failure unless the result is a clean rejection (or, which the
// checksums should make impossible, the identical set). `touched` lists the mutated offsets.
void expectRejected(const std::string& what, const std::vector<uint8_t>& bytes,
                    const TargetSet& original, const std::vector<size_t>& touched,
                    SweepCounts& counts) {
  auto start = std::chrono::steady_clock::now();
  Result<TargetSet> r = readTargetFile(bytes.data(), bytes.size());
#ifdef MORPHPACK_HAVE_RUNTIME
  // The runtime reader sees the same input: no crash, and no disagreement with the library.
  fuzzcheck::fuzzRuntime(bytes.data(), bytes.size(), false);
#endif
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, kMaxSecondsPerRead) << what << ": reading took too long";
  if (r.isOk()) {
    ++counts.accepted_identical;
    std::string d = fuzzcheck::targetSetDifference(original, *r);
    EXPECT_TRUE(d.empty()) << what << ": a corrupted file decoded to a different set (" << d << ")";
    ADD_FAILURE() << what << ": a corrupted file was accepted (a checksum or padding gap?)";
    return;
  }
  ++counts.rejected;
  bool in_version = false;
  for (size_t o : touched) in_version |= o == kVersionMajorOffset || o == kVersionMajorOffset + 1;
  ErrorCode code = r.status().code();
  if (!(code == ErrorCode::kInvalidInput || (in_version && code == ErrorCode::kUnsupported)))
    ADD_FAILURE() << what << ": error code " << int(code) << ": " << r.status().message();
  std::string p = fuzzcheck::cleanErrorProblem(r.status());
  EXPECT_TRUE(p.empty()) << what << ": " << p;
}

SweepCounts sweep(const std::string& label, const std::vector<uint8_t>& file, const TargetSet& original,
                  uint32_t seed) {
  SweepCounts counts;
  for (size_t n = 0; n < file.size(); ++n) {
    std::vector<uint8_t> cut(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(n));
    Result<TargetSet> r = readTargetFile(cut.data(), cut.size());
    ++counts.truncations;
    if (r.isOk()) {
      ADD_FAILURE() << label << ": truncation to " << n << " bytes was accepted";
      continue;
    }
    ++counts.rejected;
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput) << label << " cut " << n << ": " << r.status().message();
    std::string p = fuzzcheck::cleanErrorProblem(r.status());
    EXPECT_TRUE(p.empty()) << label << " cut " << n << ": " << p;
  }
  std::vector<uint8_t> m = file;
  for (size_t bit = 0; bit < file.size() * 8; ++bit) {
    m[bit / 8] ^= uint8_t(1u << (bit % 8));
    expectRejected(label + " flip bit " + std::to_string(bit), m, original, {bit / 8}, counts);
    m[bit / 8] = file[bit / 8];
    ++counts.single_flips;
  }
  // std::mt19937's output sequence is fixed by the standard: the same mutations everywhere.
  std::mt19937 rng(seed);
  for (int i = 0; i < kRandomMutationsPerFile; ++i) {
    m = file;
    std::vector<size_t> touched;
    std::string what = label + " mutation " + std::to_string(i) + ":";
    if (i % 4 == 3) {  // overwrite one byte with a different value
      size_t at = rng() % file.size();
      uint8_t v = uint8_t(1 + rng() % 255);
      m[at] ^= v;
      touched.push_back(at);
      what += " byte " + std::to_string(at) + "^=" + std::to_string(v);
    } else {  // flip 2..8 bits anywhere
      int flips = 2 + int(rng() % 7);
      for (int k = 0; k < flips; ++k) {
        size_t bit = rng() % (file.size() * 8);
        m[bit / 8] ^= uint8_t(1u << (bit % 8));
        touched.push_back(bit / 8);
        what += " " + std::to_string(bit);
      }
      if (m == file) continue;  // two flips cancelled out
    }
    ++counts.random_mutations;
    expectRejected(what, m, original, touched, counts);
  }
  std::printf("[ sweep    ] %-28s %6zu bytes: %6zu truncations, %7zu single-bit flips, %5zu random "
              "mutations; %zu rejected cleanly, %zu accepted\n",
              label.c_str(), file.size(), counts.truncations, counts.single_flips,
              counts.random_mutations, counts.rejected, counts.accepted_identical);
  return counts;
}

std::vector<uint8_t> readBytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// testdata/golden/`name` and its layout in `info`; empty (a failure) when it does not read.
std::vector<uint8_t> readGolden(const char* name, TargetFileInfo& info) {
  fs::path p = fs::path(MORPHPACK_TESTDATA) / "golden" / name;
  std::vector<uint8_t> file = readBytes(p);
  EXPECT_FALSE(file.empty()) << p;
  auto original = readTargetFile(file.data(), file.size(), &info);
  EXPECT_TRUE(original.isOk()) << p << ": " << original.status().message();
  return original.isOk() ? file : std::vector<uint8_t>{};
}

}  // namespace

TEST(CorruptionSweep, BuiltInFilesRejectEveryCorruption) {
  SweepCounts total;
  uint32_t seed = 20261213;
  for (const auto& [name, set] : samples::sampleSets()) {
    ASSERT_TRUE(validateTargetSet(set).isOk()) << name;
    for (bool packed : {false, true}) {
      Result<std::vector<uint8_t>> bytes = writeTargetFile(set, WriteOptions{packed});
      ASSERT_TRUE(bytes.isOk()) << name << ": " << bytes.status().message();
      Result<TargetSet> back = readTargetFile(bytes->data(), bytes->size());
      ASSERT_TRUE(back.isOk()) << name << ": " << back.status().message();
      ASSERT_EQ(fuzzcheck::targetSetDifference(set, *back), "") << name;
      SweepCounts c = sweep(name + (packed ? " (packed)" : " (plain)"), *bytes, set, seed++);
      total.truncations += c.truncations;
      total.single_flips += c.single_flips;
      total.random_mutations += c.random_mutations;
      total.rejected += c.rejected;
      total.accepted_identical += c.accepted_identical;
    }
  }
  size_t cases = total.truncations + total.single_flips + total.random_mutations;
  std::printf("[ sweep    ] built-in total: %zu cases (%zu truncations, %zu single-bit flips, %zu "
              "random mutations), %zu rejected cleanly, %zu accepted\n",
              cases, total.truncations, total.single_flips, total.random_mutations, total.rejected,
              total.accepted_identical);
  EXPECT_EQ(total.rejected, cases);
  EXPECT_EQ(total.accepted_identical, 0u);
}

// The committed target files (goldens of the other tests), when there are any.
TEST(CorruptionSweep, CommittedTargetFilesRejectEveryCorruption) {
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(MORPHPACK_TESTDATA))
    if (e.is_regular_file() && e.path().extension() == ".mtp" &&
        e.path().string().find("fuzz-regressions") == std::string::npos && e.file_size() <= (64u << 10))
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) GTEST_SKIP() << "no *.mtp files (at most 64 KiB) in " << MORPHPACK_TESTDATA;
  uint32_t seed = 7;
  for (const fs::path& p : files) {
    std::vector<uint8_t> bytes = readBytes(p);
    Result<TargetSet> set = readTargetFile(bytes.data(), bytes.size());
    if (!set) continue;  // a deliberately broken input of another test
    sweep(fs::relative(p, MORPHPACK_TESTDATA).string(), bytes, *set, seed++);
  }
}

// Every fuzzing finding stays fixed: testdata/fuzz-regressions/<fuzz target>/<input> goes
// through the same checks as in the fuzz target (tests/fuzz/targets.h; a violation aborts).
namespace {
// The kept inputs; `xfail`: only those named xfail-* (findings in code not fixed yet).
std::vector<fs::path> regressionInputs(bool xfail) {
  fs::path root = fs::path(MORPHPACK_TESTDATA) / "fuzz-regressions";
  std::vector<fs::path> files;
  if (!fs::is_directory(root)) return files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file() && e.path().extension() != ".md" &&
        (e.path().filename().string().rfind("xfail-", 0) == 0) == xfail)
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

void replay(const std::vector<fs::path>& files) {
  for (const fs::path& p : files) {
    std::string target = p.parent_path().filename().string();
    std::vector<uint8_t> bytes = readBytes(p);
    SCOPED_TRACE(target + "/" + p.filename().string());
    std::fprintf(stderr, "[ fuzz-reg ] %s/%s\n", target.c_str(), p.filename().string().c_str());
    if (target == "fuzz_target_file" || target == "fuzz_target_file_fixcrc") {
      fuzzcheck::fuzzTargetFile(bytes.data(), bytes.size(), target == "fuzz_target_file_fixcrc");
    } else if (target == "fuzz_runtime" || target == "fuzz_runtime_fixcrc") {
#ifdef MORPHPACK_HAVE_RUNTIME
      fuzzcheck::fuzzRuntime(bytes.data(), bytes.size(), target == "fuzz_runtime_fixcrc");
#endif
    } else if (target == "fuzz_obj") {
      fuzzcheck::fuzzObj(bytes.data(), bytes.size());
    } else if (target == "fuzz_gltf" || target == "fuzz_glb" || target == "fuzz_ply" || target == "fuzz_drc") {
      fuzzcheck::fuzzMesh(target.substr(5), bytes.data(), bytes.size());
    } else {
      ADD_FAILURE() << "unknown fuzz target folder '" << target << "'";
    }
  }
  std::printf("[ fuzz-reg ] %zu regression inputs replayed\n", files.size());
}
}  // namespace

TEST(FuzzRegressions, EveryKeptInputGivesACleanResult) {
  ASSERT_TRUE(fs::is_directory(fs::path(MORPHPACK_TESTDATA) / "fuzz-regressions"));
  replay(regressionInputs(false));
}

// Findings in code that is not fixed yet (testdata/fuzz-regressions/*/xfail-*; see
// docs/reliability.md). They crash: run with --gtest_also_run_disabled_tests to see them.
TEST(FuzzRegressions, DISABLED_KnownFailures) { replay(regressionInputs(true)); }

// Non-finite and extreme OBJ coordinates are named (line and vertex), never passed on.
TEST(ObjValues, NonFiniteCoordinatesAreNamed) {
  for (const char* bad : {"nan", "-nan", "inf", "-inf", "infinity", "1e39", "-3.5e38"}) {
    std::string text = "v 0 0 0\nv 1 0 0\n# comment\nv 0 " + std::string(bad) + " 0\nf 1 2 3\n";
    Result<Mesh> r = readObj(text.data(), text.size());
    ASSERT_FALSE(r.isOk()) << bad;
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput) << bad;
    EXPECT_NE(r.status().message().find("line 4"), std::string::npos) << bad << ": " << r.status().message();
    EXPECT_NE(r.status().message().find("vertex 3"), std::string::npos) << bad << ": " << r.status().message();
    EXPECT_EQ(fuzzcheck::cleanErrorProblem(r.status()), "") << bad;
  }
}

// 1e30 is a finite float32: it is read exactly, and the set built from it survives the
// container (the tools' handling of it is tests/lit/reliability/obj-values.test).
TEST(ObjValues, HugeFiniteCoordinatesAreExact) {
  std::string text = "v 0 0 0\nv 1e30 0 0\nv 0 -1e30 3.4e38\nf 1 2 3\n";
  Result<Mesh> r = readObj(text.data(), text.size());
  ASSERT_TRUE(r.isOk()) << r.status().message();
  ASSERT_EQ(r->positions.size(), 9u);
  EXPECT_EQ(r->positions[3], 1e30f);
  EXPECT_EQ(r->positions[7], -1e30f);
  EXPECT_EQ(r->positions[8], 3.4e38f);
  EXPECT_EQ(fuzzcheck::meshProblem(*r), "");
}

// Format 2.0: corruption inside the GRPH section and the payloads with every checksum repaired
// (so that the graph and payload decoders, not the CRCs, must catch it). Each mutated file is
// read by the library (a clean error or a valid set) and by the runtime, which must agree with
// the library (fuzz_runtime's differential check; a violation aborts).
TEST(CorruptionSweep, Format2GraphsAndPayloadsWithRepairedChecksums) {
  for (const char* name : {"face.quantize.v2.mtp", "face.diff.v2.mtp"}) {
    TargetFileInfo info;
    const std::vector<uint8_t> file = readGolden(name, info);
    ASSERT_FALSE(file.empty());
    ASSERT_EQ(info.sections[2].type, "GRPH");
    const size_t from = size_t(info.sections[2].offset);
    // Mostly the graph (i even), else anywhere in the payloads.
    const size_t graph_end = from + size_t(info.sections[2].size);
    const MutationCounts n = sweepRepairedMutations(
        file, 3000, [&](int i) { return std::make_pair(from, i % 2 == 0 ? graph_end : file.size()); }, name);
    std::printf("[ sweep    ] %-28s graph/payload mutations with repaired checksums: %zu rejected, %zu "
                "decoded to another valid set\n", name, n.rejected, n.accepted);
    EXPECT_GT(n.rejected, 1000u);
  }
}

// Format 4.0: corruption inside the payloads of the parity golden (channels 0, 1, 2 and 5 use
// the parity bit) with every checksum repaired: mostly the mode bytes and stream heads of the
// payloads (i even: the first 8 bytes of a payload), else anywhere in them.
TEST(CorruptionSweep, Format4ParityPayloadsWithRepairedChecksums) {
  const char* name = "face.quantize.v4.mtp";
  TargetFileInfo info;
  const std::vector<uint8_t> file = readGolden(name, info);
  ASSERT_FALSE(file.empty());
  ASSERT_EQ(info.version_major, 4u);
  ASSERT_EQ(info.sections[2].type, "CHAN");
  std::vector<size_t> heads;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN") heads.push_back(size_t(s.offset));
  const size_t from = size_t(info.sections[2].offset);
  std::mt19937 pick(4);
  const MutationCounts n = sweepRepairedMutations(
      file, 3000,
      [&](int i) {
        if (i % 2) return std::make_pair(from, file.size());
        const size_t h = heads[pick() % heads.size()];
        return std::make_pair(h, std::min(h + 8, file.size()));
      },
      name);
  std::printf("[ sweep    ] %-28s payload mutations with repaired checksums: %zu rejected, %zu "
              "decoded to another valid set\n", name, n.rejected, n.accepted);
  EXPECT_GT(n.rejected, 1000u);
}
