#include <unistd.h>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "render/image.h"
#include "render/raycast.h"

namespace hrad {
namespace {

class ImageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("hrad_image_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

Image Gradient() {
  Image img(7, 5);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) img.at(x, y) = {0.1f * static_cast<float>(x), 1e-3f * static_cast<float>(y), 123.5f};
  return img;
}

TEST_F(ImageTest, PfmRoundTripIsExactAndKeepsRowOrder) {
  Image img = Gradient();
  ASSERT_TRUE(WriteImage(img, Path("a.pfm")).ok());
  Expected<Image> back = ReadPfm(Path("a.pfm"));
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->width, 7);
  ASSERT_EQ(back->height, 5);
  for (size_t i = 0; i < img.pixels.size(); ++i) EXPECT_EQ(back->pixels[i], img.pixels[i]) << i;
  EXPECT_FALSE(std::filesystem::exists(Path("a.pfm.tmp")));
}

TEST_F(ImageTest, PngIsWrittenWithSignature) {
  ASSERT_TRUE(WriteImage(Gradient(), Path("a.png")).ok());
  std::ifstream in(Path("a.png"), std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
}

TEST_F(ImageTest, UnknownExtensionAndUnwritablePathAreErrors) {
  Status st = WriteImage(Gradient(), Path("a.bmp"));
  EXPECT_EQ(st.code(), StatusCode::kInvalidInput);
  EXPECT_NE(st.message().find("a.bmp"), std::string::npos);
  st = WriteImage(Gradient(), Path("no/such/dir/a.pfm"));
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("no/such/dir/a.pfm"), std::string::npos);
}

TEST_F(ImageTest, TruncatedPfmIsRefused) {
  ASSERT_TRUE(WriteImage(Gradient(), Path("a.pfm")).ok());
  std::filesystem::resize_file(Path("a.pfm"), std::filesystem::file_size(Path("a.pfm")) - 5);
  Expected<Image> back = ReadPfm(Path("a.pfm"));
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.status().message().find("truncated"), std::string::npos);
}

TEST(ParseCameraTest, ParsesTenNumbers) {
  Expected<Camera> c = ParseCamera("1,2,3,1,2,4,0,1,0,90");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->eye, glm::vec3(1, 2, 3));
  EXPECT_EQ(c->target, glm::vec3(1, 2, 4));
  EXPECT_NEAR(c->yfov, 1.5707963f, 1e-6f);
}

TEST(ParseCameraTest, RefusesBadInput) {
  EXPECT_NE(ParseCamera("1,2,3").status().message().find("expected 10 numbers"), std::string::npos);
  EXPECT_NE(ParseCamera("1,2,x,1,2,4,0,1,0,90").status().message().find("'x' is not a number"), std::string::npos);
  EXPECT_NE(ParseCamera("1,2,3,1,2,3,0,1,0,90").status().message().find("eye equals target"), std::string::npos);
  EXPECT_NE(ParseCamera("0,0,0,0,1,0,0,1,0,90").status().message().find("parallel"), std::string::npos);
  EXPECT_NE(ParseCamera("0,0,0,0,0,1,0,1,0,180").status().message().find("field of view"), std::string::npos);
  EXPECT_FALSE(ParseCamera("0,0,0,0,0,1,0,1,0,nan").ok());
}

TEST(ChooseCameraTest, FallsBackToSceneCameraOrFails) {
  Scene scene;
  EXPECT_NE(ChooseCamera(scene, "s.glb", std::nullopt).status().message().find("s.glb: the scene has no camera"),
            std::string::npos);
  // A bad spec is named with the option that gave it.
  EXPECT_EQ(ChooseCamera(scene, "s.glb", std::string("1,2"), "--view").status().message().rfind("--view '1,2': ", 0),
            0u);
  EXPECT_NE(ChooseCamera(scene, "s.glb", std::nullopt, "--view").status().message().find("give one with --view"),
            std::string::npos);
  Camera cam;
  cam.name = "first";
  scene.cameras.push_back(cam);
  EXPECT_EQ(ChooseCamera(scene, "s.glb", std::nullopt)->name, "first");
}

}  // namespace
}  // namespace hrad
