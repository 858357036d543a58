#include "morphpack/twin.h"

#include <utility>

namespace morphpack {

std::string twinTargetName(const std::string& name) {
  static const std::pair<const char*, const char*> kSides[] = {
      {"_L", "_R"}, {"_l", "_r"}, {"Left", "Right"}, {"left", "right"}, {"_Left", "_Right"}};
  for (const auto& [a, b] : kSides) {
    for (const auto& [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
      std::string f(from);
      size_t pos = name.rfind(f);
      if (pos != std::string::npos && (pos + f.size() == name.size() || f[0] != '_' || name[pos + f.size()] == '.'))
        return name.substr(0, pos) + to + name.substr(pos + f.size());
    }
  }
  return "";
}

}  // namespace morphpack
