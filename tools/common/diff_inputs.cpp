#include "diff_inputs.h"

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "morphpack/formats/file_io.h"  // pathStem, sameFile, readInputInto
#include "morphpack/normals.h"

namespace morphpack {

void keepFreedMeshMemory() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
}

namespace {
std::string shownPath(const std::string& p) { return p == "-" ? "<stdin>" : p; }

/// One target's outcome, filled by a worker: the sparse Target (the parsed mesh is dropped at
/// once), or the failing status, plus the reader's warnings.
struct Slot {
  bool done = false;
  Status status = Status::ok();
  std::optional<Target> target;
  std::vector<size_t> differing;  // per channel: vertices that differ, before `step`
  std::vector<std::string> warnings;
  std::vector<std::string> files_read;  // by the reader itself (a .gltf's external buffers)
  std::vector<PrimitivePositions> primitives;  // a glTF target's primitives, while it is diffed
  std::vector<std::string> edited;             // the other primitives that move (otherPrimitivesEdited)
};

// The primitives of a glTF target file that move against the same primitives of the base by
// more than `tolerance` (one file per shape exported whole: only one primitive is diffed), as
// "mesh M primitive P (moves up to D)" or "... (N vertices, the base's has V)".
std::vector<std::string> otherPrimitivesEdited(const std::vector<PrimitivePositions>& base,
                                               const std::vector<PrimitivePositions>& target, double tolerance) {
  std::vector<std::string> out;
  for (const PrimitivePositions& t : target)
    for (const PrimitivePositions& b : base) {
      if (b.read || t.read || b.mesh_index != t.mesh_index || b.primitive_index != t.primitive_index) continue;
      const std::string label = "mesh " + std::to_string(t.mesh_index) + " primitive " + std::to_string(t.primitive_index);
      if (b.positions.size() != t.positions.size()) {
        out.push_back(label + " (" + std::to_string(t.positions.size() / 3) + " vertices, the base's has " +
                      std::to_string(b.positions.size() / 3) + ")");
        continue;
      }
      double worst2 = 0;
      for (size_t v = 0; v + 2 < t.positions.size(); v += 3) {
        double d2 = 0;
        for (size_t k = 0; k < 3; ++k) {
          const double d = double(t.positions[v + k]) - double(b.positions[v + k]);
          d2 += d * d;
        }
        worst2 = std::max(worst2, d2);
      }
      const double worst = std::sqrt(worst2);
      if (worst > tolerance) {
        char text[32];
        std::snprintf(text, sizeof text, "%.6g", worst);
        out.push_back(label + " (moves up to " + text + ")");
      }
    }
  return out;
}
}  // namespace

void DiffFlags::addTo(CLI::App& app, std::string& output, const char* output_help) {
  app.add_option("inputs", inputs, "BASE then TARGET... meshes ('-' = stdin, at most once)")
      ->required();
  app.add_option("-o,--output", output, output_help)->required();
  app.add_option("--name", names, "Target name, once per TARGET in order (default: file stems)")
      ->allow_extra_args(false);
  app.add_option("--channels", channels,
                 "Channels to diff: all, or a comma list of position, normal, tangent, "
                 "texcoordN, colorN, custom:NAME")
      ->capture_default_str();
  app.add_option("--normals", normals,
                 "Normals: 'file' (as the files carry them) or 'recompute' (area-weighted face "
                 "normals from each mesh's geometry, for files without normals)")
      ->check(CLI::IsMember({"file", "recompute"}))
      ->capture_default_str();
  app.add_option("--format", format, "Format of every input (default: each file's extension; "
                                     "required for '-')")
      ->check(CLI::IsMember({"obj", "gltf", "glb", "ply", "drc"}));
  app.add_flag("--allow-external", read_options.allow_external,
               "glTF: allow buffers outside the file's own folder");
  app.add_option("--mesh", read_options.mesh_index,
                 "glTF: the mesh to read (-1 = the first with targets, else 0; when extracting "
                 "targets: every mesh)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 30));
  app.add_option("--primitive", read_options.primitive_index,
                 "glTF: the primitive of that mesh (-1 = the first with targets, else 0; when "
                 "extracting targets: every primitive)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 30));
}

int diffInputs(const Tool& tool, DiffFlags& flags, const std::string& output, unsigned threads,
               const TargetStep& step, TargetSet& set, Mesh* base_mesh, const DiffObserver* observer) {
  const std::vector<std::string>& inputs = flags.inputs;
  const std::string& format = flags.format;
  MeshReadOptions& read_options = flags.read_options;
  DiffOptions opt;
  if (Status s = parseDiffChannels(flags.channels, opt); !s)
    return tool.usage("--channels: " + s.message());
  size_t stdin_count = 0;
  for (const std::string& in : inputs) {
    stdin_count += in == "-";
    if (sameFile(in, output)) return tool.usage("the output '" + output + "' is also an input");
  }
  if (stdin_count > 1) return tool.usage("'-' (stdin) can be given only once");
  if (stdin_count == 1 && format.empty()) return tool.usage("reading '-' (stdin) needs --format");

  std::vector<std::string> warnings, files_read;
  read_options.warnings = &warnings;
  read_options.files_read = &files_read;
  auto flushWarnings = [&](const std::string& path) {
    for (const std::string& w : warnings) tool.warn("'" + shownPath(path) + "': " + w);
    warnings.clear();
    for (const std::string& f : files_read) tool.recordInput(f);
    files_read.clear();
  };

  if (inputs.size() == 1) {
    // A glTF/GLB that already carries morph targets: extract them as they are.
    const std::string& in = inputs[0];
    if (!formatCarriesTargets(in, format))
      return tool.usage("no target meshes given (usage: " + tool.name() +
                        " BASE TARGET... -o OUT)");
    Result<std::vector<uint8_t>> bytes = tool.readFile(in);
    if (!bytes) return tool.fail(shownPath(in), bytes.status());
    if (!(opt.positions && opt.attributes && opt.attribute_labels.empty())) {  // not "all"
      if (opt.positions) read_options.target_channels.push_back("position");
      for (const std::string& l : opt.attribute_labels) read_options.target_channels.push_back(l);
    }
    Result<TargetSet> embedded = readEmbeddedTargets(in, *bytes, format, read_options);
    flushWarnings(in);
    if (!embedded) return tool.fail(shownPath(in), embedded.status());
    set = std::move(*embedded);
    if (step)
      for (Target& t : set.targets)
        if (Status s = step(t, set.bases[t.base]); !s) return tool.fail(shownPath(in), s);
    return -1;
  }

  std::vector<std::string> targets(inputs.begin() + 1, inputs.end());
  std::vector<std::string>& names = flags.names;
  if (!names.empty() && names.size() != targets.size())
    return tool.usage("--name given " + std::to_string(names.size()) + " times for " +
                      std::to_string(targets.size()) + " targets");
  const bool named = !names.empty();
  if (names.empty())
    for (const std::string& t : targets) names.push_back(t == "-" ? "stdin" : pathStem(t));
  for (size_t i = 0; i < targets.size(); ++i) {
    if (names[i].empty()) return tool.usage("target " + std::to_string(i + 1) + " has an empty name");
    // A target file holds names of at most 4096 bytes of UTF-8: refused before any work.
    if (Status s = checkName("target name", names[i]); !s) {
      if (named) return tool.usage("--name: " + s.message());
      return tool.fail(shownPath(targets[i]), invalidInput(s.message() + " (a target is named after its file: give --name)"));
    }
    for (size_t j = 0; j < i; ++j)
      if (names[j] == names[i])
        return tool.usage("targets " + std::to_string(j + 1) + " and " + std::to_string(i + 1) +
                          " are both named '" + names[i] + "' (use --name)");
  }

  const std::string& base_path = inputs[0];
  Result<std::vector<uint8_t>> base_bytes = tool.readFile(base_path);
  if (!base_bytes) return tool.fail(shownPath(base_path), base_bytes.status());
  // A glTF base read without --primitive: its other primitives (with --mesh, those of that
  // mesh), so that shape files whose other primitives move are warned about (they are not
  // diffed). A --primitive chosen diffs one primitive on purpose.
  std::vector<PrimitivePositions> base_primitives;
  MeshReadOptions base_options = read_options;
  if (read_options.primitive_index < 0) base_options.primitives = &base_primitives;
  Result<Mesh> base = readMesh(base_path, *base_bytes, format, base_options);
  flushWarnings(base_path);
  if (!base) return tool.fail(shownPath(base_path), base.status());
  const std::string base_format = format.empty() ? pathExtension(base_path) : format;
  const bool gltf_base = base_format == "gltf" || base_format == "glb";
  for (PrimitivePositions& p : base_primitives)
    if (p.read) p.positions.clear();
  base_primitives.erase(std::remove_if(base_primitives.begin(), base_primitives.end(),
                                       [&](const PrimitivePositions& p) {
                                         return !p.read && read_options.mesh_index >= 0 &&
                                                p.mesh_index != uint32_t(read_options.mesh_index);
                                       }),
                        base_primitives.end());
  const bool recompute = flags.normals == "recompute";
  // OBJ targets exported with their base mostly repeat its text but for the `v` lines: they are
  // read against the base's text and mesh as read (readObjLike; the same result, less parsing).
  // Not with --normals recompute, which changes the base below.
  MeshReadOptions target_options = read_options;
  // glTF shapes are read at the base's primitive (each file's own default choice could differ:
  // a base with targets and shapes exported without them).
  if (gltf_base) {
    target_options.mesh_index = int(std::min<uint32_t>(base->mesh_index, INT32_MAX));
    target_options.primitive_index = int(std::min<uint32_t>(base->primitive_index, INT32_MAX));
  }
  const bool obj_base = base_format == "obj";
  if (obj_base && !recompute) {
    target_options.like_obj_text = &*base_bytes;
    target_options.like_obj_mesh = &*base;
  } else {
    base_bytes = std::vector<uint8_t>();
  }
  if (recompute) tool.recomputeNormalsOf(*base, shownPath(base_path));
  if (Status s = checkDiffChannels(*base, opt); !s) return tool.fail(shownPath(base_path), s);
  set.bases.push_back(fingerprintMesh(*base));
  const BaseFingerprint& fingerprint = set.bases.back();
  opt.base_name = shownPath(base_path);

  // Workers take target indices in turn; each reads, parses and diffs one target (and runs
  // `step` on it) and keeps only the sparse result in its slot. The main thread consumes the
  // slots in input order (warnings, notes, progress, the first error), so output does not
  // depend on the thread count.
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  size_t n = targets.size();
  size_t workers = std::min<size_t>(threads, n);
  std::vector<Slot> slots(n);
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::condition_variable cv;
  auto work = [&]() {
    std::vector<uint8_t> bytes;  // one buffer per worker, reused: no fresh pages per file
    for (;;) {
      if (observer && observer->lend_thread)
        while (!stop.load() && observer->lend_thread()) {
        }
      size_t i = next.fetch_add(1);
      if (i >= n || stop.load()) return;
      Slot local;
      MeshReadOptions ro = target_options;
      ro.warnings = &local.warnings;
      ro.files_read = &local.files_read;
      if (base_primitives.size() > 1) ro.primitives = &local.primitives;  // (for glTF targets)
      if (Status s = readInputInto(targets[i], bytes); !s) {
        local.status = s;
      } else {
        const size_t warnings = local.warnings.size();
        Result<Mesh> mesh = readMesh(targets[i], bytes, format, ro);
        // A shape file without the base's mesh or primitive (a one-mesh export of the shape):
        // its own default choice, as the base's selection does not apply to it.
        if (!mesh && gltf_base && mesh.status().code() == ErrorCode::kUsage &&
            (ro.mesh_index != read_options.mesh_index || ro.primitive_index != read_options.primitive_index)) {
          MeshReadOptions own = ro;
          own.mesh_index = read_options.mesh_index;
          own.primitive_index = read_options.primitive_index;
          local.warnings.resize(warnings);
          Result<Mesh> again = readMesh(targets[i], bytes, format, own);
          if (again) mesh = std::move(again);
        }
        if (mesh && recompute) recomputeNormals(*mesh);
        if (!mesh) {
          local.status = mesh.status();
        } else {
          Result<Target> t = diffMeshes(*base, *mesh, names[i], opt);
          mesh = Mesh();
          if (!t) {
            local.status = t.status();
          } else {
            for (const Channel& c : t->channels) local.differing.push_back(c.indices.size());
            const double tolerance =
                flags.other_primitive_tolerance ? flags.other_primitive_tolerance(fingerprint) : 0.0;
            local.edited = otherPrimitivesEdited(base_primitives, local.primitives, tolerance);
            local.primitives = {};  // only the sparse result and the names are kept
            if (step) local.status = step(*t, fingerprint);
            if (local.status) local.target = std::move(*t);
          }
        }
      }
      // Every index below i is taken already and will be finished, so the first failure in
      // input order is still found; nothing after it is started.
      if (!local.status) stop = true;
      std::lock_guard<std::mutex> lock(mu);
      slots[i] = std::move(local);
      slots[i].done = true;
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  auto joinAll = [&]() {
    stop = true;
    for (std::thread& t : pool) t.join();
  };
  if (workers > 1)
    for (size_t w = 0; w < workers; ++w) pool.emplace_back(work);
  if (observer && observer->base_read)
    if (Status s = observer->base_read(*base, set); !s) {
      joinAll();
      return tool.fail(shownPath(base_path), s);
    }
  if (workers <= 1) work();  // one thread: no extra thread
  set.targets.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    Slot slot;
    {
      std::unique_lock<std::mutex> lock(mu);
      cv.wait(lock, [&] { return slots[i].done; });
      slot = std::move(slots[i]);
    }
    tool.recordInput(targets[i]);
    for (const std::string& f : slot.files_read) tool.recordInput(f);
    for (const std::string& w : slot.warnings) tool.warn("'" + shownPath(targets[i]) + "': " + w);
    if (!slot.status) {
      joinAll();
      return tool.fail(shownPath(targets[i]), slot.status);
    }
    if (const std::vector<std::string>& edited = slot.edited; !edited.empty()) {
      std::string list;
      for (size_t k = 0; k < edited.size() && k < 3; ++k) list += (k ? ", " : "") + edited[k];
      if (edited.size() > 3) list += " and " + std::to_string(edited.size() - 3) + " more";
      tool.warn("'" + shownPath(targets[i]) + "': " + list + (edited.size() == 1 ? " differs" : " differ") +
                " from the base's too, but only mesh " + std::to_string(base->mesh_index) + " primitive " +
                std::to_string(base->primitive_index) + " is diffed (run morph-diff once per primitive with --mesh and --primitive)");
    }
    const Target& t = *slot.target;
    for (size_t c = 0; c < t.channels.size(); ++c)
      tool.note("target " + quotedName(t.name) + " " + t.channels[c].label() + ": " +
                std::to_string(slot.differing[c]) + " of " + std::to_string(base->vertexCount()) +
                " vertices differ");
    set.targets.push_back(std::move(*slot.target));
    if (observer && observer->target_added)
      if (Status s = observer->target_added(set, i); !s) {
        joinAll();
        return tool.fail(shownPath(targets[i]), s);
      }
    tool.progress("diffing", i + 1, n);  // (not shown for one target)
  }
  joinAll();
  if (base_mesh) *base_mesh = std::move(*base);
  return -1;
}

}  // namespace morphpack
