// morphpack: evaluate a blend of morph targets over their base mesh (morph-apply).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// How the weights combine the targets.
enum class BlendMode : uint8_t {
  kAdditive = 0,  ///< v = v_base + sum_i w_i * d_i, any finite weights
  kAverage = 1,   ///< weighted average of the target shapes: v = sum_i w_i * (v_base + d_i);
                  ///< the weights must sum to 1 (within kWeightSumTolerance), which makes it
                  ///< equal to additive with the same weights
  kConvex = 2,    ///< additive with every weight in [0, 1] and a sum <= 1 (+ tolerance)
};

/// Lower-case name of a mode ("additive", "average", "convex").
const char* blendModeName(BlendMode mode);

/// Tolerance on the weight sum in average (|sum - 1|) and convex (sum - 1) modes, computed in
/// double over the float weights.
constexpr double kWeightSumTolerance = 1e-5;

/// A blended normal (or tangent xyz) shorter than this keeps the base value.
constexpr double kMinBlendedLength = 1e-6;

/// Options of blendTargets.
struct BlendOptions {
  BlendMode mode = BlendMode::kAdditive;
};

/// What blendTargets produced.
struct BlendResult {
  Mesh mesh;                   ///< the base with every attribute blended
  uint32_t zero_normals = 0;   ///< normals that blended to (near) zero length and kept the base
  uint32_t zero_tangents = 0;  ///< same for tangents
  uint32_t blended_targets = 0;  ///< targets with a nonzero weight
};

/// Evaluates `weights` (target name, weight) over the targets of base `base_index` of `set`.
/// `base` is that base's mesh (the caller checks the fingerprint with selectBase).
///
/// Every channel blends linearly per component; accumulation is in double, in the order of
/// `set.targets` (not of `weights`), then rounded once to float, so the result does not depend
/// on the order of the weights. Targets not named get weight 0. Normals and tangent xyz are
/// renormalized at the vertices that a target with a nonzero weight moves; a result shorter
/// than kMinBlendedLength keeps the base value and is counted. Colours, texture coordinates
/// and custom channels are never clamped. Tangent w is kept.
///
/// Errors: kUsage for a name with no target in this base (the message suggests close names),
/// a name given twice, a non-finite weight, and weights that break the mode's rule (the message
/// names the weights); kInvalidInput when a weighted target has a channel whose attribute the
/// base lacks or has with other components, or when `base` does not have the vertex count of
/// the base; kInvalidInput for a `base_index` out of range.
Result<BlendResult> blendTargets(const Mesh& base, const TargetSet& set, uint32_t base_index,
                                 const std::vector<std::pair<std::string, float>>& weights,
                                 const BlendOptions& options);

/// The base of `set` that `mesh` is: the base whose geometry (vertex count, position and
/// topology hashes) equals the mesh's; with `requested` >= 0, that base, which must match.
/// Messages name the target file as `file_label` (the tool passes "'smile.mtp'"), e.g.
/// "not the base of 'smile.mtp': the mesh has 10 vertices, the base has 12",
/// "not the base of 'smile.mtp': same 12 vertices, other positions",
/// "not a base of 'smile.mtp': the mesh matches none of its 3 bases" (all kInvalidInput);
/// "the mesh matches more than one base of 'smile.mtp' (0, 2)" and
/// "'smile.mtp' has no base 5 (it has 3)" are kUsage.
Result<uint32_t> selectBase(const Mesh& mesh, const TargetSet& set, int64_t requested = -1,
                            const std::string& file_label = "the target file");

/// Ok when `set` has a target `name` on base `base_index`; otherwise kUsage "no target 'name'",
/// with the names of that base close to it ("no target 'smle' (did you mean 'smile_L'?)"), as
/// blendTargets says it.
Status checkTargetName(const TargetSet& set, uint32_t base_index, const std::string& name);

/// Parses a weight written as a decimal or exponent number ("0.5", "-1e-3", "2"); false for
/// an empty string or trailing text. The value is rounded to float.
bool parseWeightValue(const std::string& text, float* weight);

/// Parses the text of a weights file: one `name weight` pair a line, separated by spaces or
/// tabs; `#` starts a comment; blank lines and CR line ends are fine. A name that holds spaces,
/// tabs, `#` or starts with `"` is written in double quotes, with `\"` and `\\` for `"` and `\`
/// ("\"Key 1\" 0.5"). Pairs in file order.
/// Errors: kInvalidInput "line 3: expected 'name weight'", kUsage "line 5: weight of 'a' given
/// twice (first on line 1)". `lines`, when given, receives the line (from 1) of each pair.
Result<std::vector<std::pair<std::string, float>>> parseWeightsText(const std::string& text,
                                                                   std::vector<size_t>* lines = nullptr);

/// Sets the weight of `name` in `weights` (replacing an earlier value, else appending).
void setWeight(std::vector<std::pair<std::string, float>>& weights, const std::string& name, float weight);

/// Names among `candidates` close to `name`: case-insensitive Levenshtein distance at most
/// L / 2 (rounded down), L the longer of the two lengths. Closest first, ties in candidate order; at most
/// `limit` names.
std::vector<std::string> suggestNames(const std::string& name,
                                      const std::vector<std::string>& candidates,
                                      size_t limit = 3);

}  // namespace morphpack
