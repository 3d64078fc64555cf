// `trajlut fit` through the real binary on the mesh-described arm of
// test_support/mesh_arm.h: every mesh reported, every vertex inside its fit,
// the fitted model written as JSON; a missing mesh exits 2 naming its link.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.h"
#include "trajlut/test_support/mesh_arm.h"

namespace trajlut::test {
namespace {

namespace fs = std::filesystem;

const std::string kTrajlut = TRAJLUT_BIN;

class FitCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("trajlut-fit-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    test_support::write_mesh_arm(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  ChildResult fit(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {kTrajlut, "fit", (dir_ / "arm.urdf").string(), "--lock", "finger_left_joint=0.02"};
    argv.insert(argv.end(), args.begin(), args.end());
    return run_child(argv, dir_.string());
  }
  fs::path dir_;
};

TEST_F(FitCommandTest, ReportsAndWritesEveryMeshFit) {
  for (const std::string shape : {"capsule", "box", "spheres"}) {
    const std::string out = (dir_ / ("fit-" + shape + ".json")).string();
    const ChildResult r = fit({"--shape", shape, "--spheres", "3", "--out", out});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* link : test_support::kMeshArmLinks) EXPECT_NE(r.out.find(link), std::string::npos) << r.out;
    const nlohmann::json j = nlohmann::json::parse(read_file(out));
    EXPECT_EQ(j["fit"], shape);
    ASSERT_EQ(j["meshes"].size(), 7u);
    for (const auto& m : j["meshes"]) {
      EXPECT_LE(m["max_vertex_excess"].get<double>(), 0.0) << m["link"];
      EXPECT_GT(m["fitted_volume"].get<double>(), m["mesh_volume"].get<double>()) << m["link"];
      EXPECT_EQ(m["shapes"].size(), shape == "spheres" ? 3u : 1u) << m["link"];
    }
  }
}

TEST_F(FitCommandTest, MissingMeshExitsTwoNamingTheLink) {
  fs::remove(dir_ / "meshes" / "forearm.stl");
  const ChildResult r = fit({});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("link 'forearm_link': collision 'forearm_shell': cannot read mesh file 'meshes/forearm.stl'"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace trajlut::test
