#include "render/image.h"
#include "util/path.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wnull-dereference"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#endif
#include <stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace hrad {

namespace {

uint8_t ToSrgb8(float linear) {
  float v = std::clamp(std::isfinite(linear) ? linear : 0.f, 0.f, 1.f);
  float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
  return static_cast<uint8_t>(std::lround(s * 255.f));
}

Status WritePng(const Image& image, const std::string& tmp, float exposure) {
  std::vector<uint8_t> rgb(image.pixels.size() * 3);
  for (size_t i = 0; i < image.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) rgb[3 * i + static_cast<size_t>(c)] = ToSrgb8(image.pixels[i][c] * exposure);
  if (!stbi_write_png(tmp.c_str(), image.width, image.height, 3, rgb.data(), image.width * 3))
    return Status::IoError("cannot write PNG");
  return Status::Ok();
}

Status WritePfm(const Image& image, const std::string& tmp) {
  std::ofstream out(tmp, std::ios::binary);
  if (!out) return Status::IoError("cannot open for writing");
  // Negative scale: little-endian floats. PFM rows run bottom to top.
  out << "PF\n" << image.width << " " << image.height << "\n-1.0\n";
  for (int y = image.height - 1; y >= 0; --y)
    for (int x = 0; x < image.width; ++x) {
      const glm::vec3& p = image.at(x, y);
      float v[3] = {p.x, p.y, p.z};
      if constexpr (std::endian::native != std::endian::little)
        for (float& f : v) f = std::bit_cast<float>(__builtin_bswap32(std::bit_cast<uint32_t>(f)));
      out.write(reinterpret_cast<const char*>(v), sizeof v);
    }
  out.close();
  if (!out) return Status::IoError("write failed");
  return Status::Ok();
}

}  // namespace

Status WriteImage(const Image& image, const std::string& path, float exposure) {
  const std::string tmp = path + ".tmp";
  Status st;
  if (HasExtension(path, ".png")) {
    st = WritePng(image, tmp, exposure);
  } else if (HasExtension(path, ".pfm")) {
    st = WritePfm(image, tmp);
  } else {
    return Status::InvalidInput(path + ": unknown image format (use .png or .pfm)");
  }
  std::error_code ec;
  if (!st.ok()) {
    std::filesystem::remove(tmp, ec);
    return st.WithPrefix(path);
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Status::IoError(path + ": cannot rename temporary file: " + ec.message());
  }
  return Status::Ok();
}

Expected<Image> ReadPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(path + ": cannot open");
  std::string magic;
  int w = 0, h = 0;
  double scale = 0.0;
  in >> magic >> w >> h >> scale;
  if (!in || magic != "PF") return Status::InvalidInput(path + ": not a colour PFM (expected 'PF' header)");
  if (w <= 0 || h <= 0 || w > 1 << 16 || h > 1 << 16 || scale == 0.0)
    return Status::InvalidInput(path + ": bad PFM size or scale");
  in.get();  // the single whitespace after the scale
  Image image(w, h);
  const bool little = scale < 0.0;
  for (int y = h - 1; y >= 0; --y)
    for (int x = 0; x < w; ++x) {
      uint32_t raw[3];
      if (!in.read(reinterpret_cast<char*>(raw), sizeof raw)) return Status::InvalidInput(path + ": PFM truncated");
      for (int c = 0; c < 3; ++c) {
        uint32_t r = raw[c];
        if (little != (std::endian::native == std::endian::little)) r = __builtin_bswap32(r);
        image.at(x, y)[c] = std::bit_cast<float>(r);
      }
    }
  return image;
}

}  // namespace hrad
