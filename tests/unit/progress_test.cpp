// The library's progress hooks (Progress): what they are told, from any thread count, and that
// the results do not depend on them.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "face_testdata.h"
#include "morphpack/codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/progress.h"
#include "morphpack/quantize.h"

namespace morphpack {
namespace {

using testing_data::faceMesh;
using testing_data::readSet;
using testing_data::testdata;

/// Records every call of a Progress; checks that each step's counts run 0, 1, ... total.
struct Recorder {
  std::vector<std::string> steps;  // in order, each once per run of the step
  std::map<std::string, size_t> last;
  std::thread::id caller;
  std::atomic<bool> in_call{false};  // set during a call: a second call meanwhile overlaps
  bool ordered = true;
  bool overlapped = false;

  Progress fn() {
    return [this](const char* what, size_t done, size_t total) {
      if (in_call.exchange(true)) overlapped = true;
      const std::string w = what;
      if (done == 0) {  // a step starts
        steps.push_back(w);
        ordered = ordered && (!last.count(w) || last[w] == SIZE_MAX);
      } else {
        ordered = ordered && last.count(w) && last[w] + 1 == done && done <= total;
      }
      last[w] = done == total ? SIZE_MAX : done;
      in_call = false;
    };
  }
};

TEST(Progress, QuantizeDeltasTellsEachTargetOfEachPassAndGivesTheSameSet) {
  const TargetSet diff = readSet(testdata("golden/face.diff.v1.mtf"));
  const Mesh mesh = faceMesh();
  Result<PredictionGraph> graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk());
  for (unsigned threads : {1u, 2u}) {
    QuantizeOptions o;
    o.max_error = 1e-3;
    o.threads = threads;
    Recorder plain;
    o.progress = plain.fn();
    Result<TargetSet> with = quantizeDeltas(diff, o);
    ASSERT_TRUE(with.isOk()) << with.status().message();
    o.progress = {};
    Result<TargetSet> without = quantizeDeltas(diff, o);
    ASSERT_TRUE(without.isOk());
    testing_data::expectSameChannels(*with, *without);
    EXPECT_EQ(plain.steps, std::vector<std::string>{"quantizing"});
    EXPECT_TRUE(plain.ordered);
    EXPECT_FALSE(plain.overlapped);

    // The rate choice with the graph: every pass is a step, the nearest candidate last.
    o.rounding = Rounding::kRate;
    o.graphs = {&*graph};
    Recorder rate;
    o.progress = rate.fn();
    Result<TargetSet> r1 = quantizeDeltas(diff, o);
    ASSERT_TRUE(r1.isOk()) << r1.status().message();
    o.progress = {};
    Result<TargetSet> r2 = quantizeDeltas(diff, o);
    ASSERT_TRUE(r2.isOk());
    testing_data::expectSameChannels(*r1, *r2);
    ASSERT_GE(rate.steps.size(), 2u);
    EXPECT_EQ(rate.steps.front(), "quantizing (graph aim, largest steps, cubic)");
    EXPECT_EQ(rate.steps[1], "packing to compare");
    EXPECT_EQ(rate.steps.back(), "packing to compare");
    // The nearest candidate, then only its packings.
    const auto nearest = std::find(rate.steps.begin(), rate.steps.end(), "quantizing (nearest)");
    ASSERT_NE(nearest, rate.steps.end());
    EXPECT_TRUE(std::all_of(nearest + 1, rate.steps.end(), [](const std::string& s) { return s == "packing to compare"; }));
    EXPECT_TRUE(rate.ordered);
    EXPECT_FALSE(rate.overlapped);
  }
}

TEST(Progress, TheWriterTellsEachChannelItEncodesAndWritesTheSameBytes) {
  const TargetSet diff = readSet(testdata("golden/face.diff.v1.mtf"));
  const Mesh mesh = faceMesh();
  size_t channels = 0;
  for (const Target& t : diff.targets) channels += t.channels.size();
  for (unsigned threads : {1u, 2u}) {
    WriteOptions wo;
    wo.packed = true;
    wo.threads = threads;
    wo.prediction_bases = {&mesh};
    Recorder r;
    wo.progress = r.fn();
    Result<std::vector<uint8_t>> with = writeTargetFile(diff, wo);
    ASSERT_TRUE(with.isOk()) << with.status().message();
    wo.progress = {};
    Result<std::vector<uint8_t>> without = writeTargetFile(diff, wo);
    ASSERT_TRUE(without.isOk());
    EXPECT_EQ(*with, *without);
    ASSERT_FALSE(r.steps.empty());
    EXPECT_EQ(r.steps.front(), "encoding");
    EXPECT_TRUE(r.ordered);
    EXPECT_FALSE(r.overlapped);

    Recorder e;
    Result<std::vector<std::vector<uint8_t>>> payloads =
        encodePackedChannels(diff, threads, {}, nullptr, false, nullptr, false, nullptr, e.fn());
    ASSERT_TRUE(payloads.isOk());
    EXPECT_EQ(payloads->size(), channels);
    EXPECT_EQ(e.steps, std::vector<std::string>{"encoding"});
    EXPECT_TRUE(e.ordered);
  }
}

}  // namespace
}  // namespace morphpack
