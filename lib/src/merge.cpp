#include "morphpack/merge.h"

#include <map>
#include <string>
#include <utility>

namespace morphpack {

Result<TargetSet> mergeTargetSets(const std::vector<TargetSet>& sets, MergeFailure* failure) {
  TargetSet out;
  if (sets.empty()) return usageError("merge: no inputs");
  out.bases = sets.front().bases;
  std::map<std::pair<uint32_t, std::string>, size_t> names;  // (base, name) -> the set that has it
  auto fail = [&](size_t input, size_t other, std::string message) {
    if (failure) *failure = {input, other};
    return invalidInput(std::move(message));
  };
  for (size_t i = 0; i < sets.size(); ++i) {
    const TargetSet& s = sets[i];
    if (s.bases.size() != out.bases.size())
      return fail(i, 0, "has " + std::to_string(s.bases.size()) + " bases, the first input has " +
                            std::to_string(out.bases.size()));
    for (size_t b = 0; b < s.bases.size(); ++b)
      if (!s.bases[b].sameGeometry(out.bases[b]))
        return fail(i, 0,
                    "was made from a different base mesh" +
                        (s.bases.size() > 1 ? " (base " + std::to_string(b) + ")" : std::string()) +
                        " than the first input");
    for (const Target& t : s.targets) {
      auto [at, fresh] = names.insert({{t.base, t.name}, i});
      if (!fresh) return fail(i, at->second, "target " + quotedName(t.name) + " is also in an earlier input");
      out.targets.push_back(t);
    }
  }
  return out;
}

}  // namespace morphpack
