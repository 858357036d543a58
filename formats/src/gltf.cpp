// glTF 2.0 / GLB reader on top of tinygltf (JSON, data URIs, GLB chunks) with our own accessor
// decoding (quantized, sparse, interleaved), EXT/KHR_meshopt_compression decoding and
// KHR_draco_mesh_compression primitives through Draco's decoder.
//
// tinygltf 2.7 copies the GLB BIN chunk into every buffer without a `uri` and refuses one whose
// byteLength exceeds the chunk, so meshopt fallback buffers (no data, only a byteLength) would
// fail the load. We therefore inspect `buffers` with our own JSON reader first, hand tinygltf a
// GLB whose BIN chunk is zero-padded to the largest fallback buffer, then zero the fallback
// buffers and decode the compressed buffer views into them before reading any accessor.
#include "morphpack/formats/gltf.h"

#include <dlfcn.h>
#include <draco/mesh/mesh.h>
#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <tuple>

#include "draco_decode.h"
#include "gltf_json.h"
#include "morphpack/formats/file_io.h"

namespace morphpack {

namespace {

using gltf_json::Value;

constexpr size_t kMaxElements = size_t(1) << 26;  // components per accessor (bounds memory)
constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;

// "0.18" from MESHOPTIMIZER_VERSION 180, for messages about what this build cannot decode.
std::string meshoptVersion() {
  return std::to_string(MESHOPTIMIZER_VERSION / 1000) + "." + std::to_string(MESHOPTIMIZER_VERSION / 10 % 100);
}

uint32_t readU32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
void appendU32(std::vector<uint8_t>* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

// ---- extensions --------------------------------------------------------------------------

bool isGeometryIrrelevantExtension(const std::string& name) {
  static const char* const kIgnored[] = {
      "KHR_texture_basisu",  "KHR_texture_transform", "EXT_texture_webp", "EXT_texture_avif",
      "KHR_lights_punctual", "KHR_xmp_json_ld",       "EXT_mesh_gpu_instancing"};
  for (const char* e : kIgnored)
    if (name == e) return true;
  return name.rfind("KHR_materials_", 0) == 0;
}

bool isSupportedExtension(const std::string& name) {
  return name == "KHR_mesh_quantization" || name == "EXT_meshopt_compression" ||
         name == "KHR_meshopt_compression" || name == "KHR_draco_mesh_compression" ||
         isGeometryIrrelevantExtension(name);
}

const Value* meshoptExtension(const Value* extensions) {
  if (!extensions) return nullptr;
  if (const Value* v = extensions->find("EXT_meshopt_compression")) return v;
  return extensions->find("KHR_meshopt_compression");
}

// ---- external files -----------------------------------------------------------------------

// The percent-decoding tinygltf applies to buffer URIs (its dlib::urldecode, '+' = space).
std::string decodeUri(const std::string& s) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;
  };
  std::string r;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
      r += ' ';
    } else if (s[i] == '%' && s.size() > i + 2) {
      r += static_cast<char>((hex(s[i + 1]) << 4) | hex(s[i + 2]));
      i += 2;
    } else {
      r += s[i];
    }
  }
  return r;
}

// tinygltf's JoinPath.
std::string joinPath(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  return dir.back() == '/' ? dir + name : dir + "/" + name;
}

// Why `uri` may not be read without allow_external, or "".
std::string externalUriProblem(const std::string& uri) {
  if (uri.empty()) return "is empty";
  if (uri[0] == '/' || uri[0] == '\\') return "is an absolute path";
  size_t colon = uri.find(':');
  size_t slash = uri.find_first_of("/\\");
  if (colon != std::string::npos && (slash == std::string::npos || colon < slash))
    return "is not a relative file path";
  size_t start = 0;
  while (start <= uri.size()) {
    size_t end = uri.find_first_of("/\\", start);
    if (end == std::string::npos) end = uri.size();
    if (uri.compare(start, end - start, "..") == 0) return "leaves the file's folder ('..')";
    start = end + 1;
  }
  return "";
}

struct FsContext {
  std::map<std::string, std::vector<uint8_t>> files;  // the only files tinygltf may read
};

bool fsFileExists(const std::string& path, void* user) {
  return static_cast<FsContext*>(user)->files.count(path) > 0;
}
std::string fsExpandFilePath(const std::string& path, void*) { return path; }
bool fsReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                     void* user) {
  auto& files = static_cast<FsContext*>(user)->files;
  auto it = files.find(path);
  if (it == files.end()) {
    if (err) *err = "not readable";
    return false;
  }
  out->assign(it->second.begin(), it->second.end());
  return true;
}
bool fsWriteWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&,
                      void*) {
  if (err) *err = "writing is disabled";
  return false;
}
bool skipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
               const unsigned char*, int, void*) {
  return true;  // images are irrelevant to geometry: never decode them
}

// ---- the loaded file ----------------------------------------------------------------------

struct Gltf {
  Value doc;
  tinygltf::Model model;
  std::vector<bool> view_readable;  // false: a view into a fallback buffer that was not decoded
};

std::string tinygltfMessage(std::string err) {
  while (!err.empty() && (err.back() == '\n' || err.back() == '.' || err.back() == ' '))
    err.pop_back();
  for (char& c : err)
    if (c == '\n') c = ';';
  return "tinygltf: " + err;
}

size_t numberOr(const Value* obj, const char* key, size_t fallback, bool* ok) {
  const Value* v = obj ? obj->find(key) : nullptr;
  if (!v) return fallback;
  if (!v->isNumber() || v->number < 0 || v->number != std::floor(v->number) ||
      v->number > 9.0e15) {
    *ok = false;
    return 0;
  }
  return static_cast<size_t>(v->number);
}

Status decodeMeshoptView(Gltf* g, size_t view_index, const Value& ext) {
  auto& model = g->model;
  const std::string where = "buffer view " + std::to_string(view_index) + ": meshopt: ";
  bool ok = true;
  size_t src_buffer = numberOr(&ext, "buffer", SIZE_MAX, &ok);
  size_t src_offset = numberOr(&ext, "byteOffset", 0, &ok);
  size_t src_length = numberOr(&ext, "byteLength", SIZE_MAX, &ok);
  size_t stride = numberOr(&ext, "byteStride", SIZE_MAX, &ok);
  size_t count = numberOr(&ext, "count", SIZE_MAX, &ok);
  const Value* mode_v = ext.find("mode");
  const Value* filter_v = ext.find("filter");
  if (!ok || src_buffer == SIZE_MAX || src_length == SIZE_MAX || stride == SIZE_MAX ||
      count == SIZE_MAX || !mode_v || !mode_v->isString() || (filter_v && !filter_v->isString()))
    return invalidInput(where + "missing or malformed properties");
  std::string mode = mode_v->string;
  std::string filter = filter_v ? filter_v->string : "NONE";
  if (src_buffer >= model.buffers.size()) return invalidInput(where + "bad buffer index");
  const std::vector<unsigned char>& src = model.buffers[src_buffer].data;
  if (src_offset > src.size() || src_length > src.size() - src_offset)
    return invalidInput(where + "compressed data lies outside buffer " + std::to_string(src_buffer));
  const tinygltf::BufferView& bv = model.bufferViews[view_index];
  if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
    return invalidInput("buffer view " + std::to_string(view_index) + ": bad buffer index");
  std::vector<unsigned char>& dst = model.buffers[bv.buffer].data;
  if (count > kMaxElements || stride == 0 || stride > 256 || count * stride > bv.byteLength ||
      bv.byteOffset > dst.size() || bv.byteLength > dst.size() - bv.byteOffset)
    return invalidInput(where + "count * byteStride does not fit the buffer view");
  const unsigned char* data = src.data() + src_offset;
  // What the installed meshoptimizer lacks (Debian's 0.18 has neither the vertex codec v1 of
  // KHR_meshopt_compression, meshoptimizer 0.23+, nor its COLOR filter, 0.25+): exit 5, named.
  if (filter == "COLOR")
    return unsupported(where + "filter 'COLOR' is not supported: the installed meshoptimizer " +
                       meshoptVersion() + " has no colour filter decoder (meshoptimizer 0.25 and newer)");
  if (filter != "NONE" && filter != "OCTAHEDRAL" && filter != "QUATERNION" && filter != "EXPONENTIAL")
    return unsupported(where + "filter " + quotedName(filter) + " is not supported");
  std::vector<unsigned char> out(count * stride);
  int rc = 0;
  if (mode == "ATTRIBUTES") {
    if (stride % 4 != 0) return invalidInput(where + "byteStride must be a multiple of 4");
    if (src_length > 0 && (data[0] & 0xF0) == 0xA0 && (data[0] & 0x0F) != 0)
      return unsupported(where + "vertex codec version " + std::to_string(data[0] & 0x0F) +
                         " is not supported: the installed meshoptimizer " + meshoptVersion() +
                         " decodes only version 0 (version 1 needs meshoptimizer 0.23 or newer)");
    rc = meshopt_decodeVertexBuffer(out.data(), count, stride, data, src_length);
  } else if (mode == "TRIANGLES" || mode == "INDICES") {
    if (stride != 2 && stride != 4) return invalidInput(where + "index byteStride must be 2 or 4");
    if (mode == "TRIANGLES") {
      if (count % 3 != 0) return invalidInput(where + "triangle count is not a multiple of 3");
      rc = meshopt_decodeIndexBuffer(out.data(), count, stride, data, src_length);
    } else {
      rc = meshopt_decodeIndexSequence(out.data(), count, stride, data, src_length);
    }
    if (filter != "NONE") return invalidInput(where + "filter " + quotedName(filter) + " on index data");
  } else {
    return unsupported(where + "mode " + quotedName(mode) + " is not supported");
  }
  if (rc != 0) return invalidInput(where + "compressed data is corrupt (error " + std::to_string(rc) + ")");
  if (filter == "OCTAHEDRAL") {
    if (stride != 4 && stride != 8) return invalidInput(where + "OCTAHEDRAL needs byteStride 4 or 8");
    meshopt_decodeFilterOct(out.data(), count, stride);
  } else if (filter == "QUATERNION") {
    if (stride != 8) return invalidInput(where + "QUATERNION needs byteStride 8");
    meshopt_decodeFilterQuat(out.data(), count, stride);
  } else if (filter == "EXPONENTIAL") {
    meshopt_decodeFilterExp(out.data(), count, stride);
  }
  if (!out.empty()) std::memcpy(dst.data() + bv.byteOffset, out.data(), out.size());
  g->view_readable[view_index] = true;
  return Status::ok();
}

// Debian's libdraco.so exports its own, incompatible build of the tinygltf classes. When it comes
// before libtinygltf.so in symbol lookup order, tinygltf calls land in Draco's copy and corrupt
// memory. Refuse to load instead (the build links TinyGLTF first; see CMakeLists.txt).
Status checkTinygltfBinding() {
  bool (tinygltf::TinyGLTF::*load)(tinygltf::Model*, std::string*, std::string*, const unsigned char*,
                                   const unsigned int, const std::string&, unsigned int) =
      &tinygltf::TinyGLTF::LoadBinaryFromMemory;
  void* address = nullptr;
  std::memcpy(&address, &load, sizeof address);  // Itanium ABI: a non-virtual PMF starts with the address
  Dl_info info;
  if (dladdr(address, &info) && info.dli_fname && std::strstr(info.dli_fname, "libdraco"))
    return internalError(std::string("tinygltf is bound to the copy inside ") + info.dli_fname +
                         " (link libtinygltf before libdraco)");
  return Status::ok();
}

Result<Gltf> loadGltf(const std::string& path, const std::vector<uint8_t>& bytes,
                      const MeshReadOptions& options) {
  MORPHPACK_RETURN_IF_ERROR(checkTinygltfBinding());
  // 1. Container: GLB (by magic) or JSON text.
  const bool glb = bytes.size() >= 4 && readU32(bytes.data()) == kGlbMagic;
  const char* json = reinterpret_cast<const char*>(bytes.data());
  size_t json_size = bytes.size();
  const uint8_t* bin = nullptr;
  size_t bin_size = 0;
  if (glb) {
    if (bytes.size() < 20) return invalidInput("glb: file too short for a GLB header");
    uint32_t version = readU32(&bytes[4]);
    if (version != 2) return unsupported("glb: container version " + std::to_string(version) + " is not supported (only 2)");
    uint32_t length = readU32(&bytes[8]);
    if (length > bytes.size() || length < 20) return invalidInput("glb: header length " + std::to_string(length) + " does not match the file size " + std::to_string(bytes.size()));
    uint64_t json_len = readU32(&bytes[12]);
    if (readU32(&bytes[16]) != kChunkJson || 20 + json_len > length)
      return invalidInput("glb: the first chunk is not a valid JSON chunk");
    json = reinterpret_cast<const char*>(&bytes[20]);
    json_size = json_len;
    uint64_t next = 20 + json_len;
    if (next + 8 <= length) {
      uint64_t chunk_len = readU32(&bytes[next]);
      if (readU32(&bytes[next + 4]) == kChunkBin) {
        if (next + 8 + chunk_len > length) return invalidInput("glb: BIN chunk exceeds the file");
        bin = &bytes[next + 8];
        bin_size = chunk_len;
      }
    }
  } else if (json_size >= 3 && std::memcmp(json, "\xEF\xBB\xBF", 3) == 0) {
    json += 3;
    json_size -= 3;
  }

  Gltf g;
  {
    auto parsed = gltf_json::parseJson(json, json_size);
    if (!parsed) return parsed.status();
    g.doc = std::move(parsed).value();
  }
  const Value& doc = g.doc;
  if (!doc.isObject()) return invalidInput("json: the document is not an object");
  const Value* asset = doc.find("asset");
  const Value* version = asset ? asset->find("version") : nullptr;
  if (!version || !version->isString()) return invalidInput("asset.version is missing");
  if (version->string.rfind("2.", 0) != 0)
    return unsupported("glTF version " + version->string + " is not supported (only 2.x)");

  // 2. Extensions: refuse what we cannot honour.
  if (const Value* req = doc.find("extensionsRequired")) {
    if (!req->isArray()) return invalidInput("extensionsRequired is not an array");
    for (const Value& e : req->array) {
      if (!e.isString()) return invalidInput("extensionsRequired holds a non-string");
      if (!isSupportedExtension(e.string))
        return unsupported("required extension " + quotedName(e.string) + " is not supported");
    }
  }

  // tinygltf 2.7 (built without Draco) insists that an `indices` accessor has a bufferView, which
  // that of a KHR_draco_mesh_compression primitive need not have: hand it the JSON without those
  // primitives' `indices` (the triangles come from the Draco data; readPrimitive finds the
  // accessor in g.doc).
  std::string patched_json;
  if (const Value* meshes = doc.find("meshes"); meshes && meshes->isArray()) {
    Value copy;
    bool patched = false;
    for (size_t m = 0; m < meshes->array.size(); ++m) {
      const Value* prims = meshes->array[m].find("primitives");
      for (size_t p = 0; prims && prims->isArray() && p < prims->array.size(); ++p) {
        const Value* ext = prims->array[p].find("extensions");
        if (!ext || !ext->find("KHR_draco_mesh_compression") || !prims->array[p].find("indices")) continue;
        if (!patched) copy = doc;
        patched = true;
        // The members Value::find picks (the first of a repeated name), as found in `doc` above.
        auto member = [](Value& v, const char* key) -> Value& {
          return std::find_if(v.object.begin(), v.object.end(), [&](const auto& e) { return e.first == key; })->second;
        };
        auto& pm = member(member(copy, "meshes").array[m], "primitives").array[p].object;
        pm.erase(std::remove_if(pm.begin(), pm.end(), [](const auto& e) { return e.first == "indices"; }), pm.end());
      }
    }
    if (patched) {
      patched_json = gltf_json::writeJson(copy);
      json = patched_json.data();
      json_size = patched_json.size();
    }
  }

  // 3. Buffers: external files (policy, existence), fallback buffers (padding).
  FsContext fs_context;
  const std::string base_dir = path == "-" ? std::string() : [&] {
    size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? std::string() : path.substr(0, slash == 0 ? 1 : slash);
  }();
  std::vector<size_t> fallback_buffers;
  uint64_t padded_bin = bin_size;
  bool need_glb = false;
  if (const Value* buffers = doc.find("buffers")) {
    if (!buffers->isArray()) return invalidInput("buffers is not an array");
    for (size_t i = 0; i < buffers->array.size(); ++i) {
      const Value& b = buffers->array[i];
      const std::string where = "buffer " + std::to_string(i);
      bool ok = true;
      size_t byte_length = numberOr(&b, "byteLength", SIZE_MAX, &ok);
      if (!b.isObject() || !ok || byte_length == SIZE_MAX) return invalidInput(where + ": byteLength is missing or malformed");
      const Value* uri = b.find("uri");
      const Value* ext = meshoptExtension(b.find("extensions"));
      const Value* fallback = ext ? ext->find("fallback") : nullptr;
      bool is_fallback = fallback && fallback->type == Value::Type::kBool && fallback->boolean;
      if (!uri) {
        if (glb && i == 0 && !is_fallback) {
          if (!bin) return invalidInput(where + ": refers to the GLB BIN chunk, which is missing");
          if (byte_length > bin_size) return invalidInput(where + ": byteLength " + std::to_string(byte_length) + " exceeds the BIN chunk (" + std::to_string(bin_size) + " bytes)");
          continue;
        }
        if (!is_fallback) return invalidInput(where + ": has no uri");
        if (byte_length > (uint64_t(1) << 31)) return invalidInput(where + ": fallback buffer too large");
        fallback_buffers.push_back(i);
        padded_bin = std::max<uint64_t>(padded_bin, byte_length);
        need_glb = true;
        continue;
      }
      if (!uri->isString()) return invalidInput(where + ": uri is not a string");
      if (uri->string.rfind("data:", 0) == 0) continue;  // tinygltf decodes data URIs
      std::string name = decodeUri(uri->string);
      if (path == "-")
        return unsupported(where + ": external buffer " + quotedName(name) + " cannot be read when the glTF comes from stdin");
      size_t colon = name.find(':'), slash = name.find_first_of("/\\");
      if (colon != std::string::npos && colon > 1 && (slash == std::string::npos || colon < slash))
        return unsupported(where + ": external buffer " + quotedName(name) + " is a URL; only local files are read");
      if (!options.allow_external) {
        std::string problem = externalUriProblem(name);
        if (!problem.empty())
          return unsupported(where + ": external buffer " + quotedName(name) + " " + problem + " (allowed only with --allow-external)");
      }
      std::string file = joinPath(base_dir, name);
      if (fs_context.files.count(file)) continue;
      if (options.files_read &&
          std::find(options.files_read->begin(), options.files_read->end(), file) == options.files_read->end())
        options.files_read->push_back(file);
      auto content = readInput(file);
      if (!content)
        return Status(content.status().code(), where + ": external buffer " + quotedName(name) + ": " + content.status().message());
      if (content->size() < byte_length)
        return invalidInput(where + ": external buffer " + quotedName(name) + " has " + std::to_string(content->size()) + " bytes, byteLength is " + std::to_string(byte_length));
      content->resize(byte_length);  // tinygltf wants the exact byteLength
      fs_context.files[file] = std::move(content).value();
    }
  }

  // 4. tinygltf.
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&skipImage, nullptr);
  tinygltf::FsCallbacks fs = {&fsFileExists, &fsExpandFilePath, &fsReadWholeFile,
                              &fsWriteWholeFile, &fs_context};
  loader.SetFsCallbacks(fs);
  std::string err, warn;
  bool loaded = false;
  try {
    if (glb || need_glb) {
      std::vector<uint8_t> wrapped;
      size_t json_padded = (json_size + 3) & ~size_t(3);
      size_t bin_padded = (padded_bin + 3) & ~uint64_t(3);
      wrapped.reserve(28 + json_padded + bin_padded);
      appendU32(&wrapped, kGlbMagic);
      appendU32(&wrapped, 2);
      appendU32(&wrapped, 0);  // length, patched below
      appendU32(&wrapped, static_cast<uint32_t>(json_padded));
      appendU32(&wrapped, kChunkJson);
      wrapped.insert(wrapped.end(), json, json + json_size);
      wrapped.resize(20 + json_padded, ' ');
      if (bin_padded > 0) {
        appendU32(&wrapped, static_cast<uint32_t>(bin_padded));
        appendU32(&wrapped, kChunkBin);
        if (bin) wrapped.insert(wrapped.end(), bin, bin + bin_size);
        wrapped.resize(28 + json_padded + bin_padded, 0);
      }
      if (wrapped.size() > 0xFFFFFFF0u) return unsupported("glb: files of 4 GiB or more are not supported");
      uint32_t total = static_cast<uint32_t>(wrapped.size());
      for (int k = 0; k < 4; ++k) wrapped[8 + k] = static_cast<uint8_t>(total >> (8 * k));
      loaded = loader.LoadBinaryFromMemory(&g.model, &err, &warn, wrapped.data(), total, base_dir);
    } else {
      if (json_size > 0xFFFFFFF0u) return unsupported("gltf: files of 4 GiB or more are not supported");
      loaded = loader.LoadASCIIFromString(&g.model, &err, &warn, json,
                                          static_cast<unsigned int>(json_size), base_dir);
    }
  } catch (const std::exception& e) {
    return invalidInput(tinygltfMessage(e.what()));
  }
  if (!loaded) return invalidInput(tinygltfMessage(err.empty() ? "cannot load the file" : err));

  // 5. Meshopt: zero the fallback buffers, then decode every compressed view into them.
  tinygltf::Model& model = g.model;
  for (size_t i : fallback_buffers) {
    if (i >= model.buffers.size()) return internalError("fallback buffer index out of range");
    bool ok = true;
    size_t byte_length = numberOr(&doc.find("buffers")->array[i], "byteLength", 0, &ok);
    model.buffers[i].data.assign(byte_length, 0);
  }
  g.view_readable.assign(model.bufferViews.size(), true);
  for (size_t v = 0; v < model.bufferViews.size(); ++v) {
    int b = model.bufferViews[v].buffer;
    if (std::find(fallback_buffers.begin(), fallback_buffers.end(), size_t(b)) != fallback_buffers.end())
      g.view_readable[v] = false;
  }
  const Value* views = doc.find("bufferViews");
  if (views && views->isArray() && views->array.size() == model.bufferViews.size()) {
    for (size_t v = 0; v < views->array.size(); ++v) {
      const Value* ext = meshoptExtension(views->array[v].find("extensions"));
      if (ext) MORPHPACK_RETURN_IF_ERROR(decodeMeshoptView(&g, v, *ext));
    }
  }
  return g;
}

// ---- accessors ----------------------------------------------------------------------------

uint32_t componentsOf(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

size_t componentSize(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

// One component as the glTF spec (and KHR_mesh_quantization) dequantizes it. The float32 result
// is exact and held in a double, which also holds any uint32 exactly.
double decodeComponent(const uint8_t* p, int component_type, bool normalized) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      float c = static_cast<float>(static_cast<int8_t>(p[0]));
      return normalized ? std::max(c / 127.0f, -1.0f) : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      float c = static_cast<float>(p[0]);
      return normalized ? c / 255.0f : c;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      float c = static_cast<float>(static_cast<int16_t>(uint16_t(p[0] | p[1] << 8)));
      return normalized ? std::max(c / 32767.0f, -1.0f) : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      float c = static_cast<float>(uint16_t(p[0] | p[1] << 8));
      return normalized ? c / 65535.0f : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return static_cast<double>(readU32(p));
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      uint32_t bits = readU32(p);
      float f;
      std::memcpy(&f, &bits, 4);
      return f;
    }
    default:
      return 0;
  }
}

struct AccessorData {
  uint32_t count = 0;
  uint32_t components = 0;
  int component_type = 0;
  std::vector<double> values;  // count * components
};

// Buffer view `view`, checked to exist, be readable and lie inside its buffer; messages start
// with `prefix`.
Result<const tinygltf::BufferView*> checkedView(const Gltf& g, int view, const std::string& prefix) {
  const auto& model = g.model;
  if (view < 0 || size_t(view) >= model.bufferViews.size())
    return invalidInput(prefix + "buffer view " + std::to_string(view) + " does not exist");
  if (!g.view_readable[view])
    return invalidInput(prefix + "buffer view " + std::to_string(view) + " lies in a meshopt fallback buffer but is not compressed");
  const tinygltf::BufferView& bv = model.bufferViews[view];
  if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
    return invalidInput(prefix + "buffer view " + std::to_string(view) + " refers to a missing buffer");
  const std::vector<unsigned char>& data = model.buffers[bv.buffer].data;
  if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset)
    return invalidInput(prefix + "buffer view " + std::to_string(view) + " lies outside buffer " + std::to_string(bv.buffer));
  return &bv;
}

// Reads `count` elements of `components` components from buffer view `view` at `offset`.
Status readElements(const Gltf& g, int view, size_t offset, size_t count, int component_type,
                    bool normalized, uint32_t components, bool strided, double* out,
                    const std::string& where) {
  MORPHPACK_ASSIGN_OR_RETURN(const tinygltf::BufferView* bvp, checkedView(g, view, where + ": "));
  const tinygltf::BufferView& bv = *bvp;
  const std::vector<unsigned char>& data = g.model.buffers[bv.buffer].data;
  size_t csize = componentSize(component_type);
  size_t elem = csize * components;
  size_t stride = strided && bv.byteStride != 0 ? bv.byteStride : elem;
  if (stride < elem) return invalidInput(where + ": byteStride " + std::to_string(stride) + " is smaller than an element (" + std::to_string(elem) + " bytes)");
  if (count == 0) return Status::ok();
  if (offset > bv.byteLength || (count - 1) > (bv.byteLength - offset) / stride ||
      (count - 1) * stride + elem > bv.byteLength - offset)
    return invalidInput(where + ": " + std::to_string(count) + " elements do not fit buffer view " + std::to_string(view));
  const uint8_t* base = data.data() + bv.byteOffset + offset;
  for (size_t i = 0; i < count; ++i)
    for (uint32_t c = 0; c < components; ++c)
      out[i * components + c] = decodeComponent(base + i * stride + c * csize, component_type, normalized);
  return Status::ok();
}

// Accessor `index`, checked to exist with a known type and componentType; sets `where` (how
// messages name it) and out->components / component_type.
Result<const tinygltf::Accessor*> checkedAccessor(const Gltf& g, int index, const std::string& what,
                                                  std::string* where, AccessorData* out) {
  const auto& model = g.model;
  if (index < 0 || size_t(index) >= model.accessors.size())
    return invalidInput(what + ": accessor " + std::to_string(index) + " does not exist");
  const tinygltf::Accessor& acc = model.accessors[index];
  *where = "accessor " + std::to_string(index) + " (" + what + ")";
  out->components = componentsOf(acc.type);
  out->component_type = acc.componentType;
  if (out->components == 0) return invalidInput(*where + ": unknown type");
  if (componentSize(acc.componentType) == 0)
    return invalidInput(*where + ": unknown componentType " + std::to_string(acc.componentType));
  return &acc;
}

Result<AccessorData> readAccessor(const Gltf& g, int index, const std::string& what) {
  std::string where;
  AccessorData out;
  MORPHPACK_ASSIGN_OR_RETURN(const tinygltf::Accessor* accp, checkedAccessor(g, index, what, &where, &out));
  const tinygltf::Accessor& acc = *accp;
  if (acc.count > kMaxElements / out.components) return invalidInput(where + ": count " + std::to_string(acc.count) + " is too large");
  out.count = static_cast<uint32_t>(acc.count);
  out.values.assign(acc.count * out.components, 0.0);
  if (acc.bufferView >= 0)
    MORPHPACK_RETURN_IF_ERROR(readElements(g, acc.bufferView, acc.byteOffset, acc.count, acc.componentType,
                                           acc.normalized, out.components, true, out.values.data(), where));
  if (acc.sparse.isSparse) {
    const auto& sp = acc.sparse;
    if (sp.count < 1 || size_t(sp.count) > acc.count)
      return invalidInput(where + ": sparse count " + std::to_string(sp.count) + " not in 1.." + std::to_string(acc.count));
    int ict = sp.indices.componentType;
    if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      return invalidInput(where + ": sparse indices componentType " + std::to_string(ict) + " is not an unsigned integer type");
    if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0) return invalidInput(where + ": negative sparse byteOffset");
    std::vector<double> idx(sp.count), vals(size_t(sp.count) * out.components);
    MORPHPACK_RETURN_IF_ERROR(readElements(g, sp.indices.bufferView, sp.indices.byteOffset, sp.count, ict,
                                           false, 1, false, idx.data(), where + " sparse indices"));
    MORPHPACK_RETURN_IF_ERROR(readElements(g, sp.values.bufferView, sp.values.byteOffset, sp.count,
                                           acc.componentType, acc.normalized, out.components, false,
                                           vals.data(), where + " sparse values"));
    for (int i = 0; i < sp.count; ++i) {
      if (idx[i] >= acc.count)
        return invalidInput(where + ": sparse index " + std::to_string(uint64_t(idx[i])) + " out of range (count " + std::to_string(acc.count) + ")");
      if (i > 0 && idx[i] <= idx[i - 1])
        return invalidInput(where + ": sparse indices not strictly increasing at entry " + std::to_string(i));
      size_t e = static_cast<size_t>(idx[i]);
      for (uint32_t c = 0; c < out.components; ++c) out.values[e * out.components + c] = vals[size_t(i) * out.components + c];
    }
  }
  if (acc.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT)
    for (size_t i = 0; i < out.values.size(); ++i)
      if (!std::isfinite(out.values[i]))
        return invalidInput(where + ": element " + std::to_string(i / out.components) + " is not finite");
  return out;
}

std::vector<float> toFloats(const AccessorData& a, uint32_t components) {
  std::vector<float> f(size_t(a.count) * components);
  for (size_t i = 0; i < a.count; ++i)
    for (uint32_t c = 0; c < components; ++c)
      f[i * components + c] = static_cast<float>(a.values[i * a.components + c]);
  return f;
}

// ---- KHR_draco_mesh_compression -----------------------------------------------------------
//
// The extension's bufferView holds a Draco mesh; its `attributes` map glTF attribute names to
// Draco unique attribute ids. Those attributes and the indices come from the decoded geometry
// (the accessors' bufferView and byteOffset are ignored, their count and type must match it);
// any other attribute, and every morph target (the extension does not compress targets), is
// read from its accessor as usual, in the decoded vertex order.

struct DracoPrimitive {
  std::unique_ptr<draco::Mesh> mesh;      // null: the primitive is not Draco-compressed
  std::map<std::string, uint32_t> ids;    // glTF attribute name -> Draco unique id
};

// The JSON of mesh m primitive p, or nullptr.
const Value* primitiveJson(const Gltf& g, size_t m, size_t p) {
  const Value* meshes = g.doc.find("meshes");
  if (!meshes || !meshes->isArray() || m >= meshes->array.size()) return nullptr;
  const Value* prims = meshes->array[m].find("primitives");
  if (!prims || !prims->isArray() || p >= prims->array.size()) return nullptr;
  return &prims->array[p];
}

const Value* dracoExtension(const Gltf& g, size_t m, size_t p) {
  const Value* prim = primitiveJson(g, m, p);
  const Value* ext = prim ? prim->find("extensions") : nullptr;
  return ext ? ext->find("KHR_draco_mesh_compression") : nullptr;
}

Result<DracoPrimitive> decodeDracoPrimitive(const Gltf& g, const Value& ext, const std::string& label) {
  const std::string where = label + ": KHR_draco_mesh_compression: ";
  bool ok = true;
  size_t view = numberOr(&ext, "bufferView", SIZE_MAX, &ok);
  const Value* attributes = ext.find("attributes");
  if (!ext.isObject() || !ok || view == SIZE_MAX || !attributes || !attributes->isObject())
    return invalidInput(where + "bufferView or attributes missing or malformed");
  DracoPrimitive out;
  for (const auto& kv : attributes->object) {
    const Value& id = kv.second;
    if (!id.isNumber() || id.number < 0 || id.number != std::floor(id.number) || id.number > 4294967295.0)
      return invalidInput(where + "the attribute id of " + kv.first + " is not a non-negative integer");
    out.ids[kv.first] = static_cast<uint32_t>(id.number);
  }
  if (view > size_t(INT32_MAX)) return invalidInput(where + "buffer view " + std::to_string(view) + " does not exist");
  MORPHPACK_ASSIGN_OR_RETURN(const tinygltf::BufferView* bv, checkedView(g, static_cast<int>(view), where));
  const std::vector<unsigned char>& data = g.model.buffers[bv->buffer].data;
  auto mesh = decodeDracoMesh(data.data() + bv->byteOffset, bv->byteLength);
  if (!mesh) return invalidInput(where + mesh.status().message());
  out.mesh = std::move(mesh).value();
  return out;
}

// Little-endian bytes of integer `v` as glTF component type `ct`; false when it does not fit.
bool encodeInteger(int64_t v, int ct, uint8_t* out) {
  int64_t lo = 0, hi = 0;
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: lo = INT8_MIN, hi = INT8_MAX; break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: hi = UINT8_MAX; break;
    case TINYGLTF_COMPONENT_TYPE_SHORT: lo = INT16_MIN, hi = INT16_MAX; break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: hi = UINT16_MAX; break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: hi = UINT32_MAX; break;
    default: return false;
  }
  if (v < lo || v > hi) return false;
  uint64_t u = static_cast<uint64_t>(v);
  for (size_t i = 0; i < componentSize(ct); ++i) out[i] = static_cast<uint8_t>(u >> (8 * i));
  return true;
}

// Reads accessor `index` from Draco attribute `id` of `mesh`: the accessor gives the count (which
// must be the decoded point count), the type and the dequantization of integer data.
Result<AccessorData> readDracoAttribute(const Gltf& g, const draco::Mesh& mesh, uint32_t id, int index,
                                        const std::string& what) {
  std::string where;
  AccessorData out;
  MORPHPACK_ASSIGN_OR_RETURN(const tinygltf::Accessor* accp, checkedAccessor(g, index, what, &where, &out));
  const tinygltf::Accessor& acc = *accp;
  if (out.components > 4) return invalidInput(where + ": type is not SCALAR or VEC2..4");
  const draco::PointAttribute* att = mesh.GetAttributeByUniqueId(id);
  if (!att) return invalidInput(where + ": the Draco geometry has no attribute with id " + std::to_string(id));
  const uint32_t points = mesh.num_points();
  if (acc.count != points)
    return invalidInput(where + ": count " + std::to_string(acc.count) + " does not match the " +
                        std::to_string(points) + " vertices of the Draco geometry");
  if (uint32_t(att->num_components()) != out.components)
    return invalidInput(where + ": has " + std::to_string(out.components) + " components, Draco attribute " +
                        std::to_string(id) + " has " + std::to_string(int(att->num_components())));
  const bool draco_float = att->data_type() == draco::DT_FLOAT32 || att->data_type() == draco::DT_FLOAT64;
  const bool accessor_float = acc.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
  if (draco_float != accessor_float)
    return invalidInput(where + ": componentType " + std::to_string(acc.componentType) + " does not match the " +
                        (draco_float ? "floating-point" : "integer") + " data of Draco attribute " + std::to_string(id));
  out.count = points;
  out.values.assign(size_t(points) * out.components, 0.0);
  const int8_t n = static_cast<int8_t>(out.components);
  for (uint32_t p = 0; p < points; ++p) {
    draco::AttributeValueIndex avi = att->mapped_index(draco::PointIndex(p));
    double* dst = &out.values[size_t(p) * out.components];
    bool converted = avi.value() < att->size();
    if (converted && draco_float) {
      float v[4] = {0, 0, 0, 0};
      converted = att->ConvertValue<float>(avi, n, v);
      for (uint32_t c = 0; converted && c < out.components; ++c) {
        if (!std::isfinite(v[c])) return invalidInput(where + ": element " + std::to_string(p) + " is not finite");
        dst[c] = v[c];
      }
    } else if (converted) {
      int64_t v[4] = {0, 0, 0, 0};
      converted = att->ConvertValue<int64_t>(avi, n, v);
      for (uint32_t c = 0; converted && c < out.components; ++c) {
        uint8_t bytes[4];
        if (!encodeInteger(v[c], acc.componentType, bytes))
          return invalidInput(where + ": element " + std::to_string(p) + " value " + std::to_string(v[c]) +
                              " does not fit componentType " + std::to_string(acc.componentType));
        dst[c] = decodeComponent(bytes, acc.componentType, acc.normalized);
      }
    }
    if (!converted) return invalidInput(where + ": cannot read element " + std::to_string(p) + " of Draco attribute " + std::to_string(id));
  }
  return out;
}

// ---- attributes ---------------------------------------------------------------------------

// "TEXCOORD_3" with prefix "TEXCOORD_" -> 3.
bool parseSet(const std::string& name, const char* prefix, uint32_t* set) {
  size_t n = std::strlen(prefix);
  if (name.compare(0, n, prefix) != 0 || name.size() == n || name.size() > n + 9) return false;
  uint32_t v = 0;
  for (size_t i = n; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return false;
    v = v * 10 + uint32_t(name[i] - '0');
  }
  *set = v;
  return true;
}

struct AttributeKind {
  Semantic semantic = Semantic::kCustom;
  uint32_t set = 0;
  std::string name;  // custom only
  uint32_t min_components = 1, max_components = 4;
  uint32_t take = 0;  // components kept (0 = as in the accessor)
};

// Classifies a glTF attribute name; false for names morphpack does not read (JOINTS_n, ...).
bool classifyAttribute(const std::string& name, bool in_target, AttributeKind* k) {
  uint32_t set = 0;
  if (name == "NORMAL") {
    *k = {Semantic::kNormal, 0, "", 3, 3, 3};
  } else if (name == "TANGENT") {
    *k = in_target ? AttributeKind{Semantic::kTangent, 0, "", 3, 3, 3}
                   : AttributeKind{Semantic::kTangent, 0, "", 3, 4, 3};
  } else if (parseSet(name, "TEXCOORD_", &set)) {
    *k = {Semantic::kTexCoord, set, "", 2, 2, 0};
  } else if (parseSet(name, "COLOR_", &set)) {
    *k = {Semantic::kColor, set, "", 3, 4, 0};
  } else if (name.size() > 1 && name[0] == '_') {
    *k = {Semantic::kCustom, 0, name, 1, 4, 0};
  } else {
    return false;
  }
  return true;
}

// ---- primitives ---------------------------------------------------------------------------

const char* modeName(int mode) {
  switch (mode) {
    case 0: return "points";
    case 1: return "lines";
    case 2: return "line loop";
    case 3: return "line strip";
    case 5: return "triangle strip";
    case 6: return "triangle fan";
    default: return "unknown";
  }
}

std::string primitiveLabel(size_t m, size_t p) {
  return "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
}

Result<Mesh> readPrimitive(const Gltf& g, size_t m, size_t p, bool attributes) {
  const tinygltf::Primitive& prim = g.model.meshes[m].primitives[p];
  const std::string label = primitiveLabel(m, p);
  int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  if (mode != TINYGLTF_MODE_TRIANGLES)
    return unsupported(label + ": primitive mode " + std::to_string(mode) + " (" + modeName(mode) + ") is not supported, only triangles (4)");
  DracoPrimitive draco;
  if (const Value* ext = dracoExtension(g, m, p)) {
    MORPHPACK_ASSIGN_OR_RETURN(draco, decodeDracoPrimitive(g, *ext, label));
  }
  auto readAttribute = [&](const std::string& name, int accessor) -> Result<AccessorData> {
    if (draco.mesh) {
      auto it = draco.ids.find(name);
      if (it != draco.ids.end()) return readDracoAttribute(g, *draco.mesh, it->second, accessor, label + " " + name);
    }
    return readAccessor(g, accessor, label + " " + name);
  };
  auto pos_it = prim.attributes.find("POSITION");
  if (pos_it == prim.attributes.end()) return invalidInput(label + ": has no POSITION attribute");
  MORPHPACK_ASSIGN_OR_RETURN(AccessorData pos, readAttribute("POSITION", pos_it->second));
  if (pos.components != 3 || (pos.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
    return invalidInput(label + ": POSITION must be VEC3 of float or (u)int8/16");
  Mesh mesh;
  mesh.mesh_index = uint32_t(m);
  mesh.primitive_index = uint32_t(p);
  mesh.positions = toFloats(pos, 3);
  const uint32_t vc = pos.count;
  if (draco.mesh) {
    const draco::Mesh& dm = *draco.mesh;
    const size_t corners = size_t(dm.num_faces()) * 3;
    bool ok = true;
    size_t indices = numberOr(primitiveJson(g, m, p), "indices", SIZE_MAX, &ok);  // not in g.model (see loadGltf)
    if (!ok) return invalidInput(label + ": indices is not an accessor index");
    if (indices != SIZE_MAX) {
      if (indices >= g.model.accessors.size())
        return invalidInput(label + " indices: accessor " + std::to_string(indices) + " does not exist");
      size_t count = g.model.accessors[indices].count;
      if (count != corners)
        return invalidInput(label + ": indices accessor " + std::to_string(indices) + " has count " + std::to_string(count) +
                            ", the Draco geometry has " + std::to_string(dm.num_faces()) + " triangles (" + std::to_string(corners) + " indices)");
    }
    mesh.face_indices.reserve(corners);
    for (uint32_t f = 0; f < dm.num_faces(); ++f) {
      const draco::Mesh::Face& face = dm.face(draco::FaceIndex(f));
      for (int k = 0; k < 3; ++k) {
        uint32_t v = face[k].value();
        if (v >= vc)
          return invalidInput(label + ": Draco triangle " + std::to_string(f) + " refers to vertex " + std::to_string(v) + " (" + std::to_string(vc) + " vertices)");
        mesh.face_indices.push_back(v);
      }
    }
  } else if (prim.indices >= 0) {
    MORPHPACK_ASSIGN_OR_RETURN(AccessorData idx, readAccessor(g, prim.indices, label + " indices"));
    const tinygltf::Accessor& acc = g.model.accessors[prim.indices];
    if (idx.components != 1 || acc.normalized ||
        (acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
         acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
         acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
      return invalidInput(label + ": indices must be SCALAR unsigned integers");
    if (idx.count % 3 != 0) return invalidInput(label + ": index count " + std::to_string(idx.count) + " is not a multiple of 3");
    mesh.face_indices.resize(idx.count);
    for (size_t i = 0; i < idx.count; ++i) {
      if (idx.values[i] >= vc)
        return invalidInput(label + ": index " + std::to_string(uint64_t(idx.values[i])) + " at position " + std::to_string(i) + " out of range (" + std::to_string(vc) + " vertices)");
      mesh.face_indices[i] = static_cast<uint32_t>(idx.values[i]);
    }
  } else {
    if (vc % 3 != 0) return invalidInput(label + ": non-indexed vertex count " + std::to_string(vc) + " is not a multiple of 3");
    mesh.face_indices.resize(vc);
    for (uint32_t i = 0; i < vc; ++i) mesh.face_indices[i] = i;
  }
  mesh.face_sizes.assign(mesh.face_indices.size() / 3, 3);
  if (!attributes) return mesh;
  for (const auto& kv : prim.attributes) {  // std::map: sorted by name, deterministic
    AttributeKind kind;
    if (kv.first == "POSITION" || !classifyAttribute(kv.first, false, &kind)) continue;
    MORPHPACK_ASSIGN_OR_RETURN(AccessorData a, readAttribute(kv.first, kv.second));
    if (a.components < kind.min_components || a.components > kind.max_components)
      return invalidInput(label + ": attribute " + kv.first + " has " + std::to_string(a.components) + " components");
    if (a.count != vc)
      return invalidInput(label + ": attribute " + kv.first + " has " + std::to_string(a.count) + " elements, POSITION has " + std::to_string(vc));
    VertexAttribute va;
    va.semantic = kind.semantic;
    va.set = kind.set;
    va.name = kind.name;
    va.components = kind.take ? kind.take : a.components;
    va.values = toFloats(a, va.components);
    mesh.attributes.push_back(std::move(va));
  }
  return mesh;
}

bool hasTargets(const tinygltf::Mesh& mesh) {
  for (const auto& p : mesh.primitives)
    if (!p.targets.empty()) return true;
  return false;
}

Status checkSelection(const tinygltf::Model& model, const MeshReadOptions& options) {
  if (model.meshes.empty()) return invalidInput("the file has no meshes");
  if (options.mesh_index >= 0 && size_t(options.mesh_index) >= model.meshes.size())
    return usageError("mesh index " + std::to_string(options.mesh_index) + " out of range (the file has " + std::to_string(model.meshes.size()) + " meshes)");
  if (options.primitive_index >= 0) {
    size_t m = options.mesh_index >= 0 ? size_t(options.mesh_index) : 0;
    if (options.mesh_index >= 0 && size_t(options.primitive_index) >= model.meshes[m].primitives.size())
      return usageError("primitive index " + std::to_string(options.primitive_index) + " out of range (mesh " + std::to_string(m) + " has " + std::to_string(model.meshes[m].primitives.size()) + " primitives)");
  }
  return Status::ok();
}

std::vector<std::string> targetNames(const Gltf& g, size_t m) {
  std::vector<std::string> names;
  const Value* meshes = g.doc.find("meshes");
  if (!meshes || !meshes->isArray() || m >= meshes->array.size()) return names;
  const Value* extras = meshes->array[m].find("extras");
  const Value* list = extras ? extras->find("targetNames") : nullptr;
  if (!list || !list->isArray()) return names;
  for (const Value& v : list->array) names.push_back(v.isString() ? v.string : std::string());
  return names;
}

/// The names readGltfTargets gives the `count` targets of a primitive: `names` (the mesh's
/// targetNames), "target_<i>" where it names none, and "_2", "_3", ... after a name that repeats.
std::vector<std::string> uniqueTargetNames(const std::vector<std::string>& names, size_t count) {
  std::vector<std::string> out;
  std::set<std::string> used;
  for (size_t t = 0; t < count; ++t) {
    std::string name = t < names.size() && !names[t].empty() ? names[t] : "target_" + std::to_string(t);
    std::string unique = name;
    for (int k = 2; used.count(unique); ++k) unique = name + "_" + std::to_string(k);
    used.insert(unique);
    out.push_back(std::move(unique));
  }
  return out;
}

/// The nodes from a root of the scene down to the first node (depth first, children in order)
/// that instances mesh `m`: the default scene's roots (scene 0 when none is named), then the
/// nodes that are no node's child. Empty when no node instances it or that node is skinned.
/// Guards against the cycles an invalid file may hold (a node is visited once).
std::vector<SceneNode> scenePath(const tinygltf::Model& model, size_t m) {
  const auto& nodes = model.nodes;
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    size_t sc = model.defaultScene >= 0 && size_t(model.defaultScene) < model.scenes.size() ? size_t(model.defaultScene) : 0;
    roots = model.scenes[sc].nodes;
  }
  std::vector<bool> is_child(nodes.size(), false);
  for (const auto& n : nodes)
    for (int c : n.children)
      if (c >= 0 && size_t(c) < nodes.size()) is_child[size_t(c)] = true;
  for (size_t i = 0; i < nodes.size(); ++i)
    if (!is_child[i]) roots.push_back(int(i));
  std::vector<bool> seen(nodes.size(), false);
  // Iterative depth-first search: each frame is (node, index of its next child).
  std::vector<std::pair<int, size_t>> stack;
  for (int root : roots) {
    if (root < 0 || size_t(root) >= nodes.size() || seen[size_t(root)]) continue;
    stack.assign(1, {root, 0});
    seen[size_t(root)] = true;
    while (!stack.empty()) {
      auto& [node, next] = stack.back();
      const tinygltf::Node& n = nodes[size_t(node)];
      if (next == 0 && n.mesh >= 0 && size_t(n.mesh) == m) {
        if (n.skin >= 0) return {};
        std::vector<SceneNode> out;
        for (const auto& frame : stack) {
          const tinygltf::Node& x = nodes[size_t(frame.first)];
          SceneNode sn;
          sn.name = x.name;
          if (x.matrix.size() == 16) sn.matrix = x.matrix;
          if (x.translation.size() == 3) sn.translation = x.translation;
          if (x.rotation.size() == 4) sn.rotation = x.rotation;
          if (x.scale.size() == 3) sn.scale = x.scale;
          out.push_back(std::move(sn));
        }
        return out;
      }
      if (next < n.children.size()) {
        int c = n.children[next++];
        if (c >= 0 && size_t(c) < nodes.size() && !seen[size_t(c)]) {
          seen[size_t(c)] = true;
          stack.push_back({c, 0});
        }
      } else {
        stack.pop_back();
      }
    }
  }
  return {};
}

}  // namespace

namespace {
// readGltfMesh's choice of a primitive of the loaded file, and its reading.
Result<Mesh> readSelectedPrimitive(const Gltf& g, const MeshReadOptions& options) {
  const auto& meshes = g.model.meshes;
  MORPHPACK_RETURN_IF_ERROR(checkSelection(g.model, options));
  size_t m = 0, p = 0;
  if (options.mesh_index >= 0) {
    m = size_t(options.mesh_index);
  } else {
    for (size_t i = 0; i < meshes.size(); ++i)
      if (hasTargets(meshes[i])) {
        m = i;
        break;
      }
  }
  if (meshes[m].primitives.empty()) return invalidInput("mesh " + std::to_string(m) + " has no primitives");
  if (options.primitive_index >= 0) {
    p = size_t(options.primitive_index);
    if (p >= meshes[m].primitives.size())
      return usageError("primitive index " + std::to_string(p) + " out of range (mesh " + std::to_string(m) + " has " + std::to_string(meshes[m].primitives.size()) + " primitives)");
  } else {
    for (size_t j = 0; j < meshes[m].primitives.size(); ++j)
      if (!meshes[m].primitives[j].targets.empty()) {
        p = j;
        break;
      }
  }
  MORPHPACK_ASSIGN_OR_RETURN(Mesh mesh, readPrimitive(g, m, p, true));
  if (options.primitives) {
    options.primitives->clear();
    for (size_t i = 0; i < meshes.size(); ++i)
      for (size_t j = 0; j < meshes[i].primitives.size(); ++j) {
        const bool read = i == m && j == p;
        Result<Mesh> other = read ? Result<Mesh>(Mesh()) : readPrimitive(g, i, j, false);
        if (!other) continue;
        PrimitivePositions o;
        o.mesh_index = uint32_t(i);
        o.primitive_index = uint32_t(j);
        o.read = read;
        o.positions = std::move(other->positions);
        options.primitives->push_back(std::move(o));
      }
  }
  mesh.name = meshes[m].name;
  mesh.nodes = scenePath(g.model, m);
  // The weights the mesh shows at rest, by the names readGltfTargets gives its targets.
  const size_t targets = meshes[m].primitives[p].targets.size();
  if (targets && meshes[m].weights.size() == targets) {
    std::vector<std::string> names = uniqueTargetNames(targetNames(g, m), targets);
    for (size_t t = 0; t < targets; ++t) mesh.target_weights.emplace_back(names[t], meshes[m].weights[t]);
  }
  return mesh;
}
}  // namespace

Result<Mesh> readGltfMesh(const std::string& path, const std::vector<uint8_t>& bytes,
                          const MeshReadOptions& options) {
  MORPHPACK_ASSIGN_OR_RETURN(Gltf g, loadGltf(path, bytes, options));
  return readSelectedPrimitive(g, options);
}

std::vector<Result<Mesh>> readGltfMeshes(const std::string& path, const std::vector<uint8_t>& bytes,
                                         const std::vector<std::pair<uint32_t, uint32_t>>& primitives,
                                         const MeshReadOptions& options) {
  std::vector<Result<Mesh>> out;
  out.reserve(primitives.size());
  Result<Gltf> g = loadGltf(path, bytes, options);
  for (const auto& [mesh, primitive] : primitives) {
    if (!g) {
      out.push_back(g.status());
      continue;
    }
    MeshReadOptions o = options;
    o.mesh_index = int(std::min<uint32_t>(mesh, INT32_MAX));
    o.primitive_index = int(std::min<uint32_t>(primitive, INT32_MAX));
    out.push_back(readSelectedPrimitive(*g, o));
  }
  return out;
}

Result<TargetSet> readGltfTargets(const std::string& path, const std::vector<uint8_t>& bytes,
                                  const MeshReadOptions& options) {
  MORPHPACK_ASSIGN_OR_RETURN(Gltf g, loadGltf(path, bytes, options));
  MORPHPACK_RETURN_IF_ERROR(checkSelection(g.model, options));
  const auto& meshes = g.model.meshes;
  const std::vector<std::string>& wanted = options.target_channels;
  std::set<std::string> found;  // the wanted labels some target carries
  TargetSet set;
  for (size_t m = 0; m < meshes.size(); ++m) {
    if (options.mesh_index >= 0 && size_t(options.mesh_index) != m) continue;
    std::vector<std::string> names = targetNames(g, m);
    for (size_t p = 0; p < meshes[m].primitives.size(); ++p) {
      if (options.primitive_index >= 0 && size_t(options.primitive_index) != p) continue;
      const tinygltf::Primitive& prim = meshes[m].primitives[p];
      if (prim.targets.empty()) continue;
      const std::string label = primitiveLabel(m, p);
      MORPHPACK_ASSIGN_OR_RETURN(Mesh base, readPrimitive(g, m, p, false));
      BaseFingerprint fp = fingerprintMesh(base);
      fp.name = (meshes[m].name.empty() ? "mesh" + std::to_string(m) : meshes[m].name) + "/" + std::to_string(p);
      fp.mesh_index = static_cast<uint32_t>(m);
      fp.primitive_index = static_cast<uint32_t>(p);
      const uint32_t vc = base.vertexCount();
      const uint32_t base_index = static_cast<uint32_t>(set.bases.size());
      set.bases.push_back(fp);
      const std::vector<std::string> unique = uniqueTargetNames(names, prim.targets.size());
      for (size_t t = 0; t < prim.targets.size(); ++t) {
        Target target;
        target.base = base_index;
        std::string name = t < names.size() && !names[t].empty() ? names[t] : "target_" + std::to_string(t);
        // A file that names its targets but not this one (a short list, an empty or non-string
        // name): say which name it gets. A file without targetNames is the common case.
        if (!names.empty() && (t >= names.size() || names[t].empty()) && options.warnings)
          options.warnings->push_back(label + ": target " + std::to_string(t) + " has no name in extras.targetNames; named " +
                                      quotedName(name));
        target.name = unique[t];
        if (target.name != name && options.warnings)
          options.warnings->push_back(label + ": target " + std::to_string(t) + " " + quotedName(name) + " repeats a name; renamed to " + quotedName(target.name));
        const std::string tlabel = label + " target " + std::to_string(t);
        for (const auto& kv : prim.targets[t]) {
          AttributeKind kind;
          bool known = true;
          if (kv.first == "POSITION") {
            kind = {Semantic::kPosition, 0, "", 3, 3, 3};
          } else {
            known = classifyAttribute(kv.first, true, &kind);
          }
          if (!wanted.empty()) {  // a channel list: skip what it does not name, unread
            if (!known) continue;
            std::string channel_label = channelLabel(kind.semantic, kind.set, kind.name);
            if (std::find(wanted.begin(), wanted.end(), channel_label) == wanted.end()) continue;
            found.insert(channel_label);
          } else if (!known) {
            return unsupported(tlabel + ": target attribute " + quotedName(kv.first) + " is not supported");
          }
          MORPHPACK_ASSIGN_OR_RETURN(AccessorData a, readAccessor(g, kv.second, tlabel + " " + kv.first));
          if (a.components < kind.min_components || a.components > kind.max_components)
            return invalidInput(tlabel + ": attribute " + kv.first + " has " + std::to_string(a.components) + " components");
          if (a.count != vc)
            return invalidInput(tlabel + ": attribute " + kv.first + " has " + std::to_string(a.count) + " elements, the base POSITION has " + std::to_string(vc));
          Channel ch;
          ch.semantic = kind.semantic;
          ch.set = kind.set;
          ch.name = kind.name;
          ch.components = kind.take ? kind.take : a.components;
          ch.storage = Storage::kSparseFloat;
          for (uint32_t v = 0; v < vc; ++v) {
            bool nonzero = false;
            for (uint32_t c = 0; c < ch.components; ++c) nonzero |= a.values[size_t(v) * a.components + c] != 0.0;
            if (!nonzero) continue;
            ch.indices.push_back(v);
            for (uint32_t c = 0; c < ch.components; ++c)
              ch.values.push_back(static_cast<float>(a.values[size_t(v) * a.components + c]));
          }
          target.channels.push_back(std::move(ch));
        }
        std::sort(target.channels.begin(), target.channels.end(), [](const Channel& a, const Channel& b) {
          return std::tie(a.semantic, a.set, a.name) < std::tie(b.semantic, b.set, b.name);
        });
        set.targets.push_back(std::move(target));
      }
    }
  }
  if (set.bases.empty())
    return invalidInput(options.mesh_index >= 0 || options.primitive_index >= 0
                            ? "the selected mesh primitives have no morph targets"
                            : "no mesh primitive has morph targets");
  for (const std::string& w : wanted)
    if (!found.count(w)) return invalidInput("no morph target has a " + w + " channel (asked for by the channel list)");
  MORPHPACK_RETURN_IF_ERROR(validateTargetSet(set));
  return set;
}

}  // namespace morphpack
