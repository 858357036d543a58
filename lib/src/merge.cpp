#include "morphpack/merge.h"

#include <set>
#include <string>

namespace morphpack {

Result<TargetSet> mergeTargetSets(const std::vector<TargetSet>& sets) {
  TargetSet out;
  if (sets.empty()) return usageError("merge: no inputs");
  out.bases = sets.front().bases;
  std::set<std::pair<uint32_t, std::string>> names;
  for (size_t i = 0; i < sets.size(); ++i) {
    const TargetSet& s = sets[i];
    if (s.bases.size() != out.bases.size())
      return invalidInput("input " + std::to_string(i + 1) + " has " + std::to_string(s.bases.size()) +
                          " bases, the first input has " + std::to_string(out.bases.size()));
    for (size_t b = 0; b < s.bases.size(); ++b)
      if (!s.bases[b].sameGeometry(out.bases[b]))
        return invalidInput("input " + std::to_string(i + 1) + " was made from a different base mesh" +
                            (s.bases.size() > 1 ? " (base " + std::to_string(b) + ")" : std::string()) +
                            " than the first input");
    for (const Target& t : s.targets) {
      if (!names.insert({t.base, t.name}).second)
        return invalidInput("target " + quotedName(t.name) + " appears in more than one input");
      out.targets.push_back(t);
    }
  }
  return out;
}

}  // namespace morphpack
