#include "tool.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cerrno>
#include <clocale>
#include <cstdlib>
#include <cstring>

#include "morphpack/blend.h"
#include "morphpack/normals.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/gltf.h"
#include "morphpack/runtime.h"

#ifndef MORPHPACK_VERSION
#define MORPHPACK_VERSION "0.0.0"
#endif

namespace morphpack {

namespace {
std::string lowerFirst(std::string s) {
  if (!s.empty() && s[0] >= 'A' && s[0] <= 'Z') s[0] = static_cast<char>(s[0] - 'A' + 'a');
  while (!s.empty() && (s.back() == '.' || s.back() == '\n')) s.pop_back();
  return s;
}
}  // namespace

Tool::Tool(const char* name, const char* description) : name_(name), app_(description, name) {
  std::setlocale(LC_ALL, "C");
  app_.set_help_flag("-h,--help", "Print this help and exit");
  app_.add_flag("-q,--quiet", quiet_, "Print nothing but errors");
  app_.add_flag("-v,--verbose", verbose_, "Explain each decision on stderr");
  app_.set_version_flag("--version",
                        std::string(name) + " (morphpack) " + MORPHPACK_VERSION + ", target file format " +
                            std::to_string(kFormatVersionMajor) + "." + std::to_string(kFormatVersionMinor) +
                            " (2.0 with a prediction graph, 3.0 with the block layout, 4.0 with parity-coupled"
                            " payloads, 5.0 with derived prediction graphs, 6.0 with graph contexts, 7.0 with shared tables,"
                            " 8.0 with two references, 9.0 with plain payloads, 10.0 with the compact payload framing, 11.0 with short plain payloads)",
                        "Print the tool and format versions and exit");
  app_.add_option("--depfile", depfile_,
                  "Also write a Make dependency file listing the inputs this run read");
  app_.add_option("--depfile-target", depfile_target_,
                  "The rule target named in --depfile (default: the output file)");
  progress_enabled_ = isatty(STDERR_FILENO) != 0;
}

namespace {
// Expands @FILE arguments in place. Returns the failing response file's name on error.
Status expandResponseFiles(std::vector<std::string>& args, int depth) {
  std::vector<std::string> out;
  for (const std::string& a : args) {
    if (a.size() < 2 || a[0] != '@') {
      out.push_back(a);
      continue;
    }
    std::string path = a.substr(1);
    if (depth >= 8) return usageError("response file '" + path + "' nests more than 8 deep");
    Result<std::vector<uint8_t>> bytes = readInput(path);
    if (!bytes) return Status(bytes.status().code(), "cannot read response file '" + path + "': " + bytes.status().message());
    std::vector<std::string> lines;
    std::string line;
    auto flush = [&] {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!line.empty()) lines.push_back(line);
      line.clear();
    };
    for (uint8_t c : *bytes) {
      if (c == '\n') flush();
      else line.push_back(static_cast<char>(c));
    }
    flush();
    MORPHPACK_RETURN_IF_ERROR(expandResponseFiles(lines, depth + 1));
    out.insert(out.end(), lines.begin(), lines.end());
  }
  args = std::move(out);
  return Status::ok();
}

// True when `a` and `b` name the same file, existing or not: the same file, or the same name in
// the same folder ("a.d" and "./a.d" before either exists).
bool sameDestination(const std::string& a, const std::string& b) {
  if (a == b || sameFile(a, b)) return true;
  auto where = [](const std::string& p) {
    const size_t slash = p.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : p.substr(0, slash);
    std::string out;
    if (char* real = ::realpath(dir.c_str(), nullptr)) {
      out = std::string(real) + "/" + (slash == std::string::npos ? p : p.substr(slash + 1));
      std::free(real);
    }
    return out;
  };
  const std::string x = where(a);
  return !x.empty() && x == where(b);
}

// Escapes a path for a Make rule: spaces, tabs, '#' and ':' with a backslash, '$' doubled.
std::string makeEscape(const std::string& p) {
  std::string o;
  for (char c : p) {
    if (c == ' ' || c == '#' || c == '\t' || c == ':') o.push_back('\\');
    if (c == '$') o.push_back('$');
    o.push_back(c);
  }
  return o;
}
}  // namespace

int Tool::parse(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (Status s = expandResponseFiles(args, 0); !s) {
    std::fprintf(stderr, "%s: error: %s\n", name_.c_str(), s.message().c_str());
    return static_cast<int>(s.code());
  }
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments in reverse order
  try {
    app_.parse(args);
  } catch (const CLI::CallForHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app_.exit(e);
  } catch (const CLI::RequiredError& e) {
    // A missing positional argument is named by what it is ("missing the input file: Target
    // file ('-' = stdin)"), not by CLI11's internal name ("input is required").
    std::string message = lowerFirst(e.what());
    for (const CLI::Option* opt : app_.get_options())
      if (opt->get_positional() && opt->get_required() && opt->count() == 0) {
        std::string what = opt->get_description();
        if (what.size() > 1 && !std::isupper(static_cast<unsigned char>(what[1]))) what = lowerFirst(what);
        message = "missing " + opt->get_name() + ": " + what;
        break;
      }
    std::fprintf(stderr, "%s: error: %s\n", name_.c_str(), message.c_str());
    std::fprintf(stderr, "Run '%s --help' for usage.\n", name_.c_str());
    return static_cast<int>(ErrorCode::kUsage);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: error: %s\n", name_.c_str(), lowerFirst(e.what()).c_str());
    std::fprintf(stderr, "Run '%s --help' for usage.\n", name_.c_str());
    return static_cast<int>(ErrorCode::kUsage);
  }
  if (quiet_) progress_enabled_ = false;
  // An empty path names no file: a usage error before any work, rather than an I/O error (an
  // input) or nothing to stage (an output).
  static const char* const kPathOptions[] = {"--output", "--depfile", "--depfile-target", "--html", "--heatmap",
                                             "--weights-file", "--base", "--base-mesh", "--reference", "--input"};
  for (const CLI::Option* opt : app_.get_options()) {
    if (opt->count() == 0) continue;
    const std::vector<std::string>& names = opt->get_lnames();
    const bool path = opt->get_positional() ||
                      std::any_of(std::begin(kPathOptions), std::end(kPathOptions), [&](const char* n) {
                        return std::find(names.begin(), names.end(), std::string(n + 2)) != names.end();
                      });
    if (!path) continue;
    for (const std::string& r : opt->results())
      if (r.empty())
        return usage(opt->get_positional() ? std::string("an empty input path names no file")
                                           : "--" + names.front() + ": an empty path names no file");
  }
  // A binary output to a terminal is refused before any work, not after it (as the write would).
  if (binary_output_)
    if (const CLI::Option* out = app_.get_option_no_throw("--output"); out && out->count() &&
        out->results().back() == "-" && isatty(STDOUT_FILENO))
      return usage("refusing to write binary output to a terminal");
  return -1;
}

int Tool::fail(const std::string& given_path, const Status& status) const {
  const std::string path = failed_path_.empty() ? given_path : failed_path_;
  failed_path_.clear();
  endProgressLine();
  if (path.empty())
    std::fprintf(stderr, "%s: error: %s\n", name_.c_str(), status.message().c_str());
  else
    std::fprintf(stderr, "%s: error: '%s': %s\n", name_.c_str(), printableText(path).c_str(),
                 status.message().c_str());
  return static_cast<int>(status.code());
}

int Tool::usage(const std::string& message) const {
  endProgressLine();
  std::fprintf(stderr, "%s: error: %s\n", name_.c_str(), message.c_str());
  return static_cast<int>(ErrorCode::kUsage);
}

void Tool::warn(const std::string& message) const {
  if (quiet_) return;
  endProgressLine();
  std::fprintf(stderr, "%s: warning: %s\n", name_.c_str(), message.c_str());
}

void Tool::note(const std::string& message) const {
  if (!verbose()) return;
  endProgressLine();
  std::fprintf(stderr, "%s: %s\n", name_.c_str(), message.c_str());
}

void Tool::addBaseMeshOption() {
  app_.add_option("--base-mesh", base_mesh_paths_,
                  "Base mesh whose faces give the prediction graphs of a file packed with --graph "
                  "faces; repeatable");
}

void Tool::addGraphOption(std::string* mode, const std::string& help) {
  *mode = "stored";
  app_.add_option("--graph", *mode, help)->capture_default_str()->check(CLI::IsMember({"stored", "faces"}));
}

void Tool::addBaseMesh(const Mesh& mesh) { base_meshes_given_.push_back(&mesh); }

void Tool::addBaseInputOptions(MeshReadOptions* options, int64_t* base_index) {
  app_.add_flag("--allow-external", options->allow_external, "glTF base: allow buffers outside the file's own folder");
  app_.add_option("--mesh", options->mesh_index, "glTF base: the mesh to read (-1 = the first with targets, else 0)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 30));
  app_.add_option("--primitive", options->primitive_index,
                  "glTF base: the primitive of that mesh (-1 = the first with targets, else 0)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 30));
  // CLI11's NonNegativeNumber names a range up to DBL_MAX; say what the option wants instead, and
  // where a mesh goes (--base takes a mesh file in morph-quantize, morph-pack and morph-build).
  const CLI::Validator base_index_check(
      [](std::string& value) -> std::string {
        const bool digits = !value.empty() && value.size() <= 18 &&
                            value.find_first_not_of("0123456789") == std::string::npos;
        if (digits) return {};
        return "expected a base index of the target file (0, 1, ...), got '" + value +
               "' (the base mesh is the first positional argument)";
      },
      "INDEX");
  app_.add_option("--base", *base_index, "Base index in the target file (default: the base the mesh matches)")
      ->check(base_index_check);
  app_.add_option("--normals", base_normals_,
                  "Base normals the normal deltas apply to: 'file' (as BASE carries them) or 'recompute' "
                  "(area-weighted face normals, as morph-diff --normals recompute measured the deltas against)")
      ->check(CLI::IsMember({"file", "recompute"}))
      ->capture_default_str();
}

void Tool::PackFeatures::applyTo(WriteOptions& wo) const {
  wo.graph_contexts = !no_graph_contexts;
  wo.shared_tables = !no_shared_tables;
  wo.two_references = !no_two_references;
  wo.plain_payloads = !no_plain_payloads;
  wo.compact_framing = !no_compact_framing;
  wo.short_plain = !no_short_plain;
}

std::string Tool::PackFeatures::conflict(bool block_layout, bool unpacked) const {
  if (plain_payloads && unpacked) return "--plain-payloads codes the payloads of a packed file: drop --plain";
  if (no_compact_framing && unpacked) return "--no-compact-framing frames the payloads of a packed file: drop --plain";
  if (no_short_plain && unpacked) return "--no-short-plain codes the payloads of a packed file: drop --plain";
  if (plain_payloads && block_layout)
    return "--plain-payloads codes payloads of the entropy layout: drop it or --layout block";
  return "";
}

void Tool::addPackFeatureOptions(PackFeatures* features, bool needs_base) {
  // "With --base: code ..." or "Code ...".
  auto help = [&](std::string text) {
    if (!needs_base) text[0] = char(std::toupper(static_cast<unsigned char>(text[0])));
    return needs_base ? "With --base: " + text : text;
  };
  app_.add_flag("--no-graph-contexts", features->no_graph_contexts,
                help("code the channels that predict from the graph with the contexts of formats 2.0 to 5.0 "
                     "instead of contexts from the graph neighbours (format 6.0): larger; with "
                     "--no-shared-tables, --no-two-references, --no-plain-payloads and --no-compact-framing "
                     "too, readable by readers of those formats"));
  app_.add_flag("--no-shared-tables", features->no_shared_tables,
                "Give every channel its own frequency tables instead of letting channels take tables shared by "
                "the whole file (format 7.0, or 9.0 in a file without a prediction graph): larger, but "
                "with the other --no-* flags readable by readers of formats 1.0 to 6.0");
  app_.add_flag("--no-two-references", features->no_two_references,
                help("never let a channel predict from two earlier targets (predictor 8, format 8.0, used "
                     "where it saves at least 1/64 of the payloads): larger where it would be used, but "
                     "with --no-plain-payloads and --no-compact-framing readable by readers of formats 2.0 to 7.0"));
  CLI::Option* no_plain = app_.add_flag(
      "--no-plain-payloads", features->no_plain_payloads,
      "Entropy-code every channel instead of storing a channel without entropy coding where that is "
      "smaller (format 9.0 plain payloads: channels of a few entries, whose tables and coder states "
      "outweigh their values): larger tiny files, but with --no-compact-framing readable by readers of "
      "formats 1.0 to 8.0");
  app_.add_flag("--no-compact-framing", features->no_compact_framing,
                "Frame the entropy-coded payloads and shared tables as formats 1.0 to 9.0 do (a raw "
                "stream size, two rANS states in every payload, a flag per context for shared tables, "
                "longer table headers, scales to 1/4096) instead of in format 10.0's compact framing: "
                "10 to 20 bytes a small payload larger, but readable by readers of formats 1.0 to 9.0 "
                "(it implies --no-short-plain)");
  app_.add_flag("--no-short-plain", features->no_short_plain,
                "Write plain payloads as formats 9.0 and 10.0 do (the raw stream after the mode byte, "
                "every component coded) instead of in format 11.0's short form (the mode byte holds the "
                "stream's first bits; components that are zero in every entry are not coded): about a "
                "byte a plain payload larger, but readable by readers of formats 1.0 to 10.0");
  app_.add_flag("--plain-payloads", features->plain_payloads,
                "Store a channel without entropy coding where that is smaller (the default; kept for "
                "scripts that ask for it)")
      ->excludes(no_plain);
}

int Tool::readBaseAndTargets(const std::string& base_path, const MeshReadOptions& options,
                             const std::string& targets_path, int64_t base_index, const std::string& out_path,
                             BaseAndTargets* out) {
  if (sameFile(out_path, base_path) || sameFile(out_path, targets_path))
    return usage("the output '" + out_path + "' is also an input");
  const bool gltf = isGltfPath(base_path);
  // Without --mesh and --primitive a glTF base is read at the primitive its base records where
  // that is needed (the default choice, the first primitive with targets, may be another base's
  // or another file's layout): first the one --base N names, else the default choice; and where
  // the mesh read is not the base (or cannot be read) but the base the target file means (--base
  // N, or its only base) records another primitive, that one. A recorded primitive that is not
  // in the file, or not the base, changes nothing: the file may be another export of the same
  // geometry (morph-gltf's own, of one mesh).
  const bool chosen = options.mesh_index >= 0 || options.primitive_index >= 0;
  auto atPrimitive = [&](uint32_t mesh, uint32_t primitive) {
    MeshReadOptions o = options;
    o.mesh_index = int(std::min<uint32_t>(mesh, INT32_MAX));
    o.primitive_index = int(std::min<uint32_t>(primitive, INT32_MAX));
    return o;
  };
  std::optional<Result<std::vector<uint8_t>>> target_bytes;  // read once, for both uses
  std::optional<MeshReadOptions> recorded;
  if (gltf) {
    if (base_index >= 0 && !chosen && targets_path != "-") {
      rt::TargetFile file;
      target_bytes = readInput(targets_path);  // a failure is reported below, after the mesh's
      const Result<std::vector<uint8_t>>& bytes = *target_bytes;
      if (bytes && file.open(bytes->data(), bytes->size(), nullptr) && uint64_t(base_index) < file.baseCount())
        recorded = atPrimitive(file.base(uint32_t(base_index)).mesh_index, file.base(uint32_t(base_index)).primitive_index);
    }
    gltf_base_paths_.push_back(base_path);
  }
  // (--normals recompute changes no fingerprint: the normals are recomputed once the mesh is
  // chosen, so that a primitive tried and left warns about nothing.)
  auto readBase = [&](const MeshReadOptions& o) { return readMeshFile(base_path, o); };
  Result<Mesh> mesh = recorded ? readBase(*recorded) : readBase(options);
  bool read_recorded = recorded && mesh;
  if (!mesh && recorded) mesh = readBase(options);
  // A glTF mesh that cannot be read by the default choice may still be read at the primitive
  // the target file records: the failure is reported only if that does not give the base.
  if (!mesh && (!gltf || chosen)) return fail(base_path, mesh.status());
  const Status mesh_status = mesh ? Status::ok() : mesh.status();
  if (mesh) out->mesh = std::move(*mesh);
  addBaseMesh(out->mesh);
  Result<TargetSet> set = readTargets(targets_path, nullptr, target_bytes ? &*target_bytes : nullptr);
  if (!set) return fail(mesh_status ? targets_path : base_path, mesh_status ? set.status() : mesh_status);
  out->set = std::move(*set);
  Result<uint32_t> base = mesh_status ? selectBase(out->mesh, out->set, base_index, "'" + targets_path + "'")
                                      : Result<uint32_t>(mesh_status);
  if (!base && base.status().code() != ErrorCode::kUsage && gltf && !chosen) {
    const BaseFingerprint* wanted = nullptr;
    if (base_index >= 0 && uint64_t(base_index) < out->set.bases.size())
      wanted = &out->set.bases[size_t(base_index)];
    else if (base_index < 0 && out->set.bases.size() == 1)
      wanted = &out->set.bases[0];
    std::vector<MeshReadOptions> retry;
    if (read_recorded) retry.push_back(options);  // the recorded primitive is not the base here
    // (not the recorded primitive again where reading it failed above)
    const bool failed_before = recorded && !read_recorded && wanted &&
                               recorded->mesh_index == int(std::min<uint32_t>(wanted->mesh_index, INT32_MAX)) &&
                               recorded->primitive_index == int(std::min<uint32_t>(wanted->primitive_index, INT32_MAX));
    if (wanted && !failed_before &&
        (!mesh_status || wanted->mesh_index != out->mesh.mesh_index ||
         wanted->primitive_index != out->mesh.primitive_index))
      retry.push_back(atPrimitive(wanted->mesh_index, wanted->primitive_index));
    for (const MeshReadOptions& o : retry) {
      Result<Mesh> other = readBase(o);
      if (!other) continue;
      if (Result<uint32_t> b = selectBase(*other, out->set, base_index, "'" + targets_path + "'")) {
        out->mesh = std::move(*other);
        base = b;
        break;
      }
    }
  }
  if (!base && !mesh_status) {
    // A --base out of range is still said first, as when the mesh can be read.
    if (base_index >= 0) {
      Result<uint32_t> range = selectBase(out->mesh, out->set, base_index, "'" + targets_path + "'");
      if (!range && range.status().code() == ErrorCode::kUsage) return usage(range.status().message());
    }
    return fail(base_path, mesh_status);
  }
  // A --base out of range is about the command line (the message names the target file); a
  // mesh that matches no base, or several without --base, is the mesh's.
  if (!base) {
    if (base_index >= 0 && base.status().code() == ErrorCode::kUsage) return usage(base.status().message());
    if (base.status().code() == ErrorCode::kUsage)  // several bases have this geometry
      return fail(base_path, Status(ErrorCode::kUsage, base.status().message() + "; give --base with one of them"));
    return fail(base_path, base.status());
  }
  out->base = *base;
  if (base_normals_ == "recompute") recomputeNormalsOf(out->mesh, base_path);
  return -1;
}

Result<TargetSet> Tool::readTargets(const std::string& path, TargetFileInfo* info,
                                    Result<std::vector<uint8_t>>* preread) const {
  if (!base_meshes_read_) {
    base_meshes_read_ = true;
    for (const std::string& p : base_mesh_paths_) {
      Result<Mesh> mesh = readMeshFile(p, MeshReadOptions{});
      // A glTF whose default primitive cannot be read (lines first) may still hold the
      // primitives the bases name (below): its failure stands only where none of them is there.
      if (!mesh && isGltfPath(p) && mesh.status().code() != ErrorCode::kIo) {
        unread_base_meshes_.emplace_back(p, mesh.status());
        continue;
      }
      if (!mesh) {
        failed_path_ = p;
        return mesh.status();
      }
      base_mesh_files_.push_back(std::move(mesh).value());
    }
  }
  if (preread && path != "-") inputs_.push_back(path);  // as readFile records it
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, preread ? std::move(*preread) : readFile(path));
  if (output_over_targets_ && path != "-") replaceable_inputs_.push_back(path);
  // A glTF/GLB --base-mesh holds one base per primitive, and a plain read gives one: for each
  // base of this file whose derived graph still needs its mesh, the primitive the base names
  // (its mesh and primitive index), where it is that base.
  std::vector<std::string> gltf_paths;
  for (const std::string& p : base_mesh_paths_)
    if (isGltfPath(p)) gltf_paths.push_back(p);
  for (const std::string& p : gltf_base_paths_)
    if (std::find(gltf_paths.begin(), gltf_paths.end(), p) == gltf_paths.end()) gltf_paths.push_back(p);
  rt::TargetFile file;  // its BASE and GRPH say which bases need a mesh
  if (!gltf_paths.empty() && file.open(bytes.data(), bytes.size(), nullptr)) {
    for (const std::string& p : gltf_paths) {
      std::vector<uint32_t> wanted;  // the bases whose primitive this file is read for
      std::vector<std::pair<uint32_t, uint32_t>> primitives;
      for (uint32_t b = 0; b < file.baseCount(); ++b) {
        const rt::BaseInfo& base = file.base(b);
        if (!file.needsBaseMesh(b) || !gltf_primitives_read_.insert({p, base.mesh_index, base.primitive_index}).second)
          continue;
        wanted.push_back(b);
        primitives.push_back({base.mesh_index, base.primitive_index});
      }
      if (primitives.empty()) continue;
      std::vector<Result<Mesh>> meshes = readGltfPrimitives(p, primitives);
      for (size_t k = 0; k < wanted.size(); ++k) {
        const rt::BaseInfo& base = file.base(wanted[k]);
        Result<Mesh>& mesh = meshes[k];
        if (!mesh) continue;  // not in this file: the reader names the base that lacks its mesh
        const BaseFingerprint fp = fingerprintMesh(*mesh);
        if (fp.vertex_count == base.vertex_count && fp.position_hash == base.position_hash &&
            fp.topology_hash == base.topology_hash) {
          base_mesh_files_.push_back(std::move(mesh).value());
          unread_base_meshes_.erase(std::remove_if(unread_base_meshes_.begin(), unread_base_meshes_.end(),
                                                   [&](const auto& u) { return u.first == p; }),
                                    unread_base_meshes_.end());
        }
      }
    }
  }
  if (!unread_base_meshes_.empty()) {
    failed_path_ = unread_base_meshes_.front().first;
    return unread_base_meshes_.front().second;
  }
  ReadOptions options;
  options.base_meshes = base_meshes_given_;
  for (const Mesh& m : base_mesh_files_) options.base_meshes.push_back(&m);
  return readTargetFile(bytes.data(), bytes.size(), info, options);
}

bool Tool::isGltfPath(const std::string& path) {
  const size_t dot = path.rfind('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".gltf" || ext == ".glb";
}

Status Tool::writeTargets(const std::string& path, const TargetSet& set,
                          const WriteOptions& options) const {
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, writeTargetFile(set, options));
  return writeFile(path, bytes.data(), bytes.size(), true);
}

Status Tool::writeTargets(const std::string& path, TargetSet&& set,
                          const WriteOptions& options) const {
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, writeTargetFile(std::move(set), options));
  return writeFile(path, bytes.data(), bytes.size(), true);
}

Result<std::vector<uint8_t>> Tool::readFile(const std::string& path) const {
  if (path != "-") {
    inputs_.push_back(path);
  } else {
    // Two inputs given as '-' would read one stream twice: the second would get nothing.
    if (stdin_read_) return usageError("'-' (stdin) can be given only once");
    stdin_read_ = true;
  }
  return readInput(path);
}

Result<Mesh> Tool::readMeshFile(const std::string& path, MeshReadOptions options) const {
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, readFile(path));
  ReaderReport report;
  Result<Mesh> mesh = readMesh(path, bytes, {}, report.into(options));
  reportReader(path, report);
  return mesh;
}

std::vector<Result<Mesh>> Tool::readGltfPrimitives(const std::string& path,
                                                   const std::vector<std::pair<uint32_t, uint32_t>>& primitives) const {
  Result<std::vector<uint8_t>> bytes = readFile(path);
  if (!bytes) return std::vector<Result<Mesh>>(primitives.size(), Result<Mesh>(bytes.status()));
  ReaderReport report;
  std::vector<Result<Mesh>> meshes = readGltfMeshes(path, *bytes, primitives, report.into({}));
  reportReader(path, report);
  return meshes;
}

void Tool::reportReader(const std::string& path, const ReaderReport& report) const {
  for (const std::string& f : report.files) recordInput(f);
  for (const std::string& w : report.warnings) warn("'" + path + "': " + w);
}

void Tool::recordInput(const std::string& path) const {
  if (path != "-") inputs_.push_back(path);
}

Status Tool::writeFile(const std::string& path, const void* data, size_t size, bool binary) const {
  return writeFiles(path, data, size, binary, {});
}

Status Tool::writeFiles(const std::string& path, const void* data, size_t size, bool binary,
                        const std::vector<ExtraOutput>& extras, const std::function<Status()>& print) const {
  // With `print` the tool prints the output to stdout itself; otherwise "-" is staged like a
  // file (StagedOutput writes it to stdout on commit).
  // Every destination once; the main output is checked against the depfile by checkDepfile.
  std::vector<ExtraOutput> all;
  if (!print) all.push_back({path, data, size, binary});
  all.insert(all.end(), extras.begin(), extras.end());
  for (const ExtraOutput& e : all) {
    if (Status s = checkNotInput(e.path); !s) {
      failed_path_ = e.path;
      return s;
    }
    if (!depfile_.empty() && e.path != path && sameDestination(e.path, depfile_)) {
      failed_path_ = depfile_;
      return usageError("is given for two outputs (--depfile and another): not overwritten");
    }
  }
  for (size_t i = 0; i < all.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (all[i].path != "-" && sameDestination(all[i].path, all[j].path)) {
        failed_path_ = all[i].path;
        return usageError("is given for two outputs: not overwritten");
      }
  MORPHPACK_RETURN_IF_ERROR(checkDepfile(path));
  std::vector<StagedOutput> staged;
  for (const ExtraOutput& e : all) {
    OutputOptions o;
    o.binary = e.binary;
    Result<StagedOutput> st = StagedOutput::stage(e.path, e.data, e.size, o);
    if (!st) {
      failed_path_ = e.path;
      return st.status();
    }
    staged.push_back(std::move(*st));
  }
  std::string text;
  if (!depfile_.empty()) {
    text = depfileText(path);
    OutputOptions o;
    o.binary = false;
    Result<StagedOutput> d = StagedOutput::stage(depfile_, text.data(), text.size(), o);
    if (!d) {
      failed_path_ = depfile_;
      return d.status();
    }
    staged.push_back(std::move(*d));
    all.push_back({depfile_, text.data(), text.size(), false});  // names it when it fails
  }
  // Printing to stdout cannot be taken back either: it comes before any file is replaced.
  if (print) {
    if (Status s = print(); !s) {
      failed_path_ = "-";
      return s;
    }
  }
  // All or nothing: a failure puts back every file already replaced (commitAll).
  size_t failed = 0;
  Status s = StagedOutput::commitAll(staged, &failed);
  if (!s) failed_path_ = all[failed].path;
  return s;
}

Status Tool::checkNotInput(const std::string& path) const {
  if (path != "-")
    for (const std::string& in : inputs_)
      if ((path == in || sameFile(path, in)) &&
          std::find(replaceable_inputs_.begin(), replaceable_inputs_.end(), in) == replaceable_inputs_.end())
        return usageError("is also an input of this run: not overwritten");
  return Status::ok();
}

Status Tool::checkDepfile(const std::string& target) const {
  if (depfile_.empty()) return Status::ok();
  const std::string t = depfile_target_.empty() ? target : depfile_target_;
  if (t.empty() || t == "-") return usageError("--depfile needs --depfile-target when the output is stdout");
  if (depfile_ == "-") return usageError("--depfile cannot be stdout: give a file");
  Status refused = Status::ok();
  if (target != "-" && sameDestination(depfile_, target))
    refused = usageError("--depfile names the output: not overwritten");
  for (const std::string& in : inputs_)
    if (refused && (depfile_ == in || sameFile(depfile_, in)))
      refused = usageError("--depfile names an input of this run: not overwritten");
  if (!refused) {
    failed_path_ = depfile_;
    return refused;
  }
  // make reads a depfile line by line: no escape holds a line break.
  auto breaks = [](const std::string& p) { return p.find_first_of("\n\r") != std::string::npos; };
  for (const std::string& in : inputs_)
    if (breaks(in)) {
      failed_path_ = in;
      return usageError("a depfile cannot name a path with a line break (make reads it line by line)");
    }
  if (breaks(t)) {
    failed_path_ = t;
    return usageError("a depfile cannot name a path with a line break (make reads it line by line)");
  }
  return refused;
}

std::string Tool::depfileText(const std::string& target) const {
  const std::string t = depfile_target_.empty() ? target : depfile_target_;
  std::vector<std::string> deps;  // input order, each once
  for (const std::string& d : inputs_)
    if (std::find(deps.begin(), deps.end(), d) == deps.end()) deps.push_back(d);
  std::string text = makeEscape(t) + ":";
  for (const std::string& d : deps) text += " \\\n  " + makeEscape(d);
  text += "\n";
  for (const std::string& d : deps) text += "\n" + makeEscape(d) + ":\n";
  return text;
}

Status Tool::writeDepfile(const std::string& target) const {
  if (depfile_.empty()) return Status::ok();
  MORPHPACK_RETURN_IF_ERROR(checkDepfile(target));
  const std::string text = depfileText(target);
  OutputOptions o;
  o.binary = false;
  Status s = writeOutput(depfile_, text.data(), text.size(), o);
  if (!s) failed_path_ = depfile_;
  return s;
}

void Tool::recomputeNormalsOf(Mesh& mesh, const std::string& shown_path) const {
  if (size_t degenerate = recomputeNormals(mesh); degenerate > 0)
    warn("'" + shown_path + "': " + std::to_string(degenerate) + (degenerate == 1 ? " vertex has" : " vertices have") +
         " no face of non-zero area; its recomputed normal is (0, 0, 0)");
}

Status Tool::flushStdout() {
  // errno is what the failed write set; printf and fwrite may have failed before this flush.
  if (std::fflush(stdout) == 0 && !std::ferror(stdout)) return Status::ok();
  return ioError(errno ? lowerFirst(std::strerror(errno)) : "cannot write to stdout");
}

void Tool::progress(const char* what, size_t done, size_t total) const {
  // A step of one unit says nothing a user waits for.
  if (!progress_enabled_ || total <= 1) return;
  // One terminal row redrawn in place: cut to the terminal's width (the count kept) and padded
  // with spaces to it, so that a shorter line, or another tool's on the same terminal (make -j),
  // leaves no tail behind.
  struct winsize ws {};
  const size_t columns = ::ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0 ? ws.ws_col : 80;
  const size_t width = columns > 20 ? columns - 1 : 19;  // the last column would wrap on some terminals
  const std::string count = " " + std::to_string(done) + "/" + std::to_string(total);
  std::string line = name_ + ": " + what;
  if (line.size() + count.size() > width) line = line.substr(0, width > count.size() + 3 ? width - count.size() - 3 : 0) + "...";
  line += count;
  if (line.size() < width) line.append(width - line.size(), ' ');
  std::fprintf(stderr, "\r%s", line.c_str());
  progress_open_ = done != total;
  if (!progress_open_) std::fputc('\n', stderr);
  std::fflush(stderr);
}

Progress Tool::progressFn() const {
  if (!progress_enabled_) return {};
  return [this](const char* what, size_t done, size_t total) { progress(what, done, total); };
}

void Tool::endProgressLine() const {
  if (!progress_open_) return;
  std::fputc('\n', stderr);  // a message starts on a line of its own
  progress_open_ = false;
}

int checkThresholdFlags(const Tool& tool, const ThresholdOptions& options) {
  for (auto [flag, v] : {std::pair<const char*, double>{"--position", options.position},
                         {"--normal", options.normal}, {"--tangent", options.tangent}, {"--other", options.other}})
    if (!(v >= 0) || !std::isfinite(v))
      return tool.usage(std::string(flag) + (v >= 0 ? " must be finite" : " must be >= 0") + ", got " + formatFloat(v));
  return -1;
}

std::string formatFloat(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace morphpack
