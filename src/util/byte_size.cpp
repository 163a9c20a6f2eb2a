#include "util/byte_size.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <string>

namespace hrad {

Expected<uint64_t> ParseByteSize(std::string_view text) {
  std::string quoted(1, '\'');
  quoted.append(text);
  quoted.push_back('\'');
  size_t i = 0;
  while (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '.')) ++i;
  if (i == 0) return Status::InvalidInput("memory size " + quoted + ": expected a number, e.g. 512MiB");
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + i, value);
  if (ec != std::errc() || end != text.data() + i)
    return Status::InvalidInput("memory size " + quoted + ": not a number");
  std::string unit;
  for (char c : text.substr(i)) unit += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  double scale = 0.0;
  if (unit.empty() || unit == "B") scale = 1.0;
  else if (unit == "K" || unit == "KIB") scale = 1024.0;
  else if (unit == "M" || unit == "MIB") scale = 1024.0 * 1024.0;
  else if (unit == "G" || unit == "GIB") scale = 1024.0 * 1024.0 * 1024.0;
  else if (unit == "T" || unit == "TIB") scale = 1024.0 * 1024.0 * 1024.0 * 1024.0;
  else if (unit == "KB") scale = 1e3;
  else if (unit == "MB") scale = 1e6;
  else if (unit == "GB") scale = 1e9;
  else if (unit == "TB") scale = 1e12;
  else return Status::InvalidInput("memory size " + quoted + ": unknown unit (B, KiB, MiB, GiB, TiB, KB, MB, GB, TB)");
  const double bytes = std::round(value * scale);
  if (!(bytes >= 1.0) || bytes > 1.8e19)
    return Status::InvalidInput("memory size " + quoted + ": must be at least one byte and below 16 EiB");
  return static_cast<uint64_t>(bytes);
}

}  // namespace hrad
