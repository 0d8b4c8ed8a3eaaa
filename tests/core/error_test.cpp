#include "clothmix/core/error.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/progress.hpp"

namespace clothmix {
namespace {

TEST(InputError, MessageNamesFileLineAndExpectation) {
  const InputError e({.file = "cloth.obj", .line = 12}, "face index 99", "indices below 40");
  EXPECT_STREQ(e.what(), "cloth.obj:12: face index 99 (expected indices below 40)");
  EXPECT_EQ(e.where().line.value(), 12);
}

TEST(InputError, MessageNamesFrameAndKey) {
  const InputError e({.file = "a.pc2", .frame = 3}, "NaN", "finite");
  EXPECT_STREQ(e.what(), "a.pc2: frame 3: NaN (expected finite)");
  const InputError k({.file = "scene.toml", .key = "material.density"}, "is negative");
  EXPECT_STREQ(k.what(), "scene.toml: key 'material.density': is negative");
}

TEST(SimulationDiverged, CarriesFrameAndCause) {
  const SimulationDiverged e(17, "NaN in velocities");
  EXPECT_EQ(e.frame(), 17);
  EXPECT_EQ(e.cause(), "NaN in velocities");
  EXPECT_NE(std::string(e.what()).find("frame 17"), std::string::npos);
}

TEST(Progress, FalseFromCallbackCancels) {
  int calls = 0;
  ProgressCallback cb = [&](const ProgressEvent& ev) {
    ++calls;
    return ev.fraction < 0.5;
  };
  EXPECT_NO_THROW(report_progress(cb, {.stage = "s", .fraction = 0.1}));
  EXPECT_THROW(report_progress(cb, {.stage = "s", .fraction = 0.9}), Cancelled);
  EXPECT_EQ(calls, 2);
  EXPECT_NO_THROW(report_progress(ProgressCallback{}, {.stage = "s"}));
}

}  // namespace
}  // namespace clothmix
