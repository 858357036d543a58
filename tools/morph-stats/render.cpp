// morph-stats renderers. Deterministic: fixed row order (file order unless --sort), integers
// printed exactly, floats with %.9g (JSON, CSV) or %.6g (text), ratios with %.2f.
#include "render.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>

#include "tool.h"

namespace morphpack {

namespace {

std::string g6(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
std::string ratio(uint64_t baseline, uint64_t size) {
  if (size == 0) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.2f", double(baseline) / double(size));
  return b;
}
std::string u64(uint64_t v) { return std::to_string(v); }

// One target x channel row of the tables.
struct Row {
  size_t order = 0;
  size_t target = 0;
  std::string target_name;
  uint32_t base = 0;
  std::string label;
  const ChannelSize* size = nullptr;   // null: the channel is only in the reference
  const ChannelError* error = nullptr; // null: no --reference
  std::optional<double> recorded_bound;
};

std::vector<Row> buildRows(const StatsView& v) {
  std::vector<Row> rows;
  for (size_t ti = 0; ti < v.set->targets.size(); ++ti) {
    const Target& t = v.set->targets[ti];
    const TargetSize& ts = v.sizes->targets[ti];
    for (size_t ci = 0; ci < t.channels.size(); ++ci) {
      Row r;
      r.target = ti;
      r.target_name = t.name;
      r.base = t.base;
      r.label = ts.channels[ci].label;
      r.size = &ts.channels[ci];
      r.recorded_bound = t.channels[ci].error_bound;
      if (v.errors) r.error = &v.errors->targets[ti].channels[ci];
      rows.push_back(r);
    }
    if (v.errors)
      for (size_t ci = t.channels.size(); ci < v.errors->targets[ti].channels.size(); ++ci) {
        Row r;
        r.target = ti;
        r.target_name = t.name;
        r.base = t.base;
        r.error = &v.errors->targets[ti].channels[ci];
        r.label = r.error->label;
        rows.push_back(r);
      }
  }
  for (size_t i = 0; i < rows.size(); ++i) rows[i].order = i;
  auto errorKey = [](const Row& r) {
    if (r.error) return r.error->max_error;
    return r.recorded_bound ? *r.recorded_bound : 0.0;
  };
  switch (v.sort) {
    case SortOrder::kFile: break;
    case SortOrder::kName:
      std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
        return a.target_name < b.target_name;
      });
      break;
    case SortOrder::kError:
      std::stable_sort(rows.begin(), rows.end(), [&](const Row& a, const Row& b) {
        return errorKey(a) > errorKey(b);
      });
      break;
    case SortOrder::kSize:
      std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
        return (a.size ? a.size->payload_bytes : 0) > (b.size ? b.size->payload_bytes : 0);
      });
      break;
  }
  return rows;
}

std::string storageText(const Row& r) { return r.size ? storageName(r.size->storage) : "(reference only)"; }

std::string checkText(const ChannelError& e) {
  if (!e.recorded_bound) return "no-bound";
  return e.bound_exceeded ? "OVER-BOUND" : "ok";
}

std::string gateSource(const StatsView& v) {
  return v.errors ? "measured errors" : "recorded error bounds (no --reference)";
}

// ---- JSON ----
std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          out += b;
        } else {
          out += char(c);
        }
    }
  }
  return out + "\"";
}
std::string jnum(double v) { return formatFloat(v); }
std::string jopt(const std::optional<double>& v) { return v ? jnum(*v) : "null"; }
std::string jbool(bool b) { return b ? "true" : "false"; }
double ratioValue(uint64_t baseline, uint64_t size) { return size ? double(baseline) / double(size) : 0.0; }

// A small pretty-printing JSON writer: objects and arrays, two-space indentation.
class Json {
 public:
  void open(const std::string& key, char bracket) {
    item(key);
    out_ += bracket;
    stack_.push_back(bracket == '{' ? '}' : ']');
    first_ = true;
  }
  void close() {
    char c = stack_.back();
    stack_.pop_back();
    if (!first_) newline();
    out_ += c;
    first_ = false;
  }
  void value(const std::string& key, const std::string& raw) {
    item(key);
    out_ += raw;
  }
  std::string str() const { return out_ + "\n"; }

 private:
  void newline() {
    out_ += '\n';
    out_.append(stack_.size() * 2, ' ');
  }
  void item(const std::string& key) {
    if (!stack_.empty()) {
      if (!first_) out_ += ',';
      newline();
    }
    first_ = false;
    if (!key.empty()) out_ += jsonString(key) + ": ";
  }
  std::string out_;
  std::vector<char> stack_;
  bool first_ = true;
};

void jsonChannelErrors(Json& j, const ChannelError& e) {
  j.open("errors", '{');
  j.value("in_file", jbool(e.in_file));
  j.value("in_reference", jbool(e.in_reference));
  j.value("max", jnum(e.max_error));
  j.value("rms", jnum(e.rms_error));
  j.value("mean", jnum(e.mean_error));
  j.value("worst_vertex", u64(e.worst_vertex));
  j.value("recorded_bound", jopt(e.recorded_bound));
  j.value("bound_exceeded", jbool(e.bound_exceeded));
  j.value("max_angle", jopt(e.max_angle));
  j.value("mean_angle", jopt(e.mean_angle));
  j.value("worst_angle_vertex", e.max_angle ? u64(e.worst_angle_vertex) : "null");
  j.close();
}

}  // namespace

ReportTables buildTables(const StatsView& v) {
  const SizeReport& s = *v.sizes;
  const TargetSet& set = *v.set;
  ReportTables t;
  t.parts = Table({"part", "bytes", "share"}, "-nn");
  auto share = [&](uint64_t b) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f%%", s.file_size ? 100.0 * double(b) / double(s.file_size) : 0.0);
    return std::string(buf);
  };
  t.parts.add({"header+table", u64(s.header_table_bytes), share(s.header_table_bytes)});
  t.parts.add({"BASE section", u64(s.base_section_bytes), share(s.base_section_bytes)});
  t.parts.add({"TGTS section", u64(s.targets_section_bytes), share(s.targets_section_bytes)});
  t.parts.add({"channel payloads", u64(s.payload_bytes), share(s.payload_bytes)});
  t.parts.add({"other sections", u64(s.other_section_bytes), share(s.other_section_bytes)});
  t.parts.add({"padding", u64(s.padding_bytes), share(s.padding_bytes)});
  t.parts.add({"total", u64(s.file_size), share(s.file_size)});

  t.baselines = Table({"baseline", "bytes", "ratio"}, "-nn");
  t.baselines.add({"dense float32", u64(s.dense_float_bytes), ratio(s.dense_float_bytes, s.file_size)});
  t.baselines.add({std::string("sparse float32 (") + (s.sparse_from_reference ? "reference" : "file") + " entries)",
                   u64(s.sparse_float_bytes), ratio(s.sparse_float_bytes, s.file_size)});
  if (!v.reference_path.empty())
    t.baselines.add({"reference '" + v.reference_path + "'", u64(v.reference_size), ratio(v.reference_size, s.file_size)});
  uint64_t in_total = 0;
  for (const auto& [p, n] : v.inputs) {
    t.baselines.add({"input '" + p + "'", u64(n), ratio(n, s.file_size)});
    in_total += n;
  }
  if (v.inputs.size() > 1) t.baselines.add({"inputs total", u64(in_total), ratio(in_total, s.file_size)});

  std::vector<Row> rows = buildRows(v);
  // With several bases, a "base" column tells same-named targets apart.
  const bool multi = set.bases.size() > 1;
  auto withBase = [&](std::vector<std::string> cells, const Row* r) {
    if (multi) cells.insert(cells.begin() + 1, r ? std::to_string(r->base) : std::string("base"));
    return cells;
  };
  auto kinds = [&](std::string k) { return multi ? k.substr(0, 1) + "n" + k.substr(1) : k; };
  t.sizes = Table(withBase({"target", "channel", "storage", "entries", "bytes", "index", "values", "dense-f32",
                            "sparse-f32", "bound"}, nullptr),
                  kinds("---nnnnnnn"));
  for (const Row& r : rows) {
    if (!r.size) continue;
    const ChannelSize& c = *r.size;
    t.sizes.add(withBase({r.target_name, r.label, storageText(r), u64(c.entries), u64(c.payload_bytes),
                          c.index_bytes ? u64(*c.index_bytes) : "-", c.value_bytes ? u64(*c.value_bytes) : "-",
                          u64(c.dense_float_bytes), u64(c.sparse_float_bytes),
                          r.recorded_bound ? g6(*r.recorded_bound) : "-"}, &r));
  }

  if (v.errors) {
    t.errors = Table(withBase({"target", "channel", "bound", "max", "rms", "mean", "worst-vertex", "max-angle",
                               "mean-angle", "check"}, nullptr),
                     kinds("--nnnnnnn-"));
    for (const Row& r : rows) {
      const ChannelError& c = *r.error;
      std::string check = checkText(c);
      if (!c.in_file) check = "only-in-reference";
      t.errors->add(withBase({r.target_name, r.label, c.recorded_bound ? g6(*c.recorded_bound) : "-",
                              g6(c.max_error), g6(c.rms_error), g6(c.mean_error), u64(c.worst_vertex),
                              c.max_angle ? g6(*c.max_angle) : "-", c.mean_angle ? g6(*c.mean_angle) : "-", check},
                             &r));
    }
    if (!v.errors->blends.empty()) {
      t.blends = Table({"blend", "targets", "weight-sum", "channel", "max", "bound", "worst-base", "worst-vertex",
                        "check"}, "-nn-nnnn-");
      for (const BlendSample& b : v.errors->blends)
        for (const BlendChannelError& c : b.channels)
          t.blends->add({b.name, std::to_string(b.targets.size()), g6(c.weight_sum), c.label, g6(c.max_error),
                         c.bound ? g6(*c.bound) : "-", std::to_string(c.worst_base), std::to_string(c.worst_vertex),
                         !c.bound ? "no-bound" : c.bound_exceeded ? "OVER-BOUND" : "ok"});
    }
  }
  return t;
}

std::string fileSummary(const StatsView& v) {
  size_t channels = 0;
  for (const Target& t : v.set->targets) channels += t.channels.size();
  return "file '" + v.path + "': " + u64(v.sizes->file_size) + " bytes, format " + std::to_string(v.version_major) +
         "." + std::to_string(v.version_minor) + ", " + (v.sizes->packed ? "packed" : "plain") + ", " +
         std::to_string(v.set->bases.size()) + " base(s), " + std::to_string(v.set->targets.size()) +
         " target(s), " + std::to_string(channels) + " channel(s)";
}

std::string errorsTitle(const StatsView& v) {
  return "errors against reference '" + v.reference_path + "' (Euclidean, over every vertex of the base)";
}

std::string blendsTitle(const StatsView& v) {
  return "blends (" + std::to_string(v.samples) + " random samples, seed " + u64(v.seed) +
         "; bound = sum |w_i| * bound_i)";
}

std::vector<std::string> gateLines(const StatsView& v) {
  std::vector<std::string> out;
  if (!v.gate_requested) return out;
  std::string head = "gate (" + gateSource(v) + "):";
  if (v.gate.max_error)
    head += " --max-error " + formatFloat(*v.gate.max_error) + (v.gate.relative ? " --relative" : "");
  if (v.gate.blend_max_error) head += " --blend-max-error " + formatFloat(*v.gate.blend_max_error);
  if (v.gate.max_angle) head += " --max-angle " + formatFloat(*v.gate.max_angle);
  if (v.gate.check_bounds) head += " --check-bounds";
  head += v.failures.empty() ? ": pass" : ": FAIL (" + std::to_string(v.failures.size()) + " check(s))";
  out.push_back(head);
  for (const GateFailure& f : v.failures) out.push_back(f.message);
  return out;
}

std::string renderText(const StatsView& v) {
  const SizeReport& s = *v.sizes;
  ReportTables t = buildTables(v);
  std::string out = fileSummary(v) + "\n\n";
  out += t.parts.str("");
  out += "\n";
  out += t.baselines.str("");
  out += "(ratio = baseline bytes / file bytes)\n";
  out += "\nsizes per target and channel\n";
  out += t.sizes.str("  ");
  if (s.packed) out += "  (packed payloads: the codec does not separate index and value bytes)\n";

  if (v.errors) {
    const ErrorReport& e = *v.errors;
    out += "\n" + errorsTitle(v) + "\n";
    out += t.errors->str("  ");
    out += e.angles_measured ? "  (angles in degrees, blended normals at weight 1)\n"
                             : "  (angle errors not measured: " + e.angles_note + ")\n";
    if (!e.reference_only.empty()) {
      out += "  reference targets not in the file:";
      for (const std::string& n : e.reference_only) out += " '" + n + "'";
      out += "\n";
    }
    if (t.blends) {
      out += "\n" + blendsTitle(v) + "\n";
      out += t.blends->str("  ");
    }
  }

  std::vector<std::string> gate = gateLines(v);
  for (size_t i = 0; i < gate.size(); ++i) out += (i ? "  " : "\n") + gate[i] + "\n";
  return out;
}

std::string renderJson(const StatsView& v) {
  const SizeReport& s = *v.sizes;
  const TargetSet& set = *v.set;
  Json j;
  j.open("", '{');
  j.value("schema", jsonString("morphpack-stats/1"));
  j.open("file", '{');
  j.value("path", jsonString(v.path));
  j.value("size", u64(s.file_size));
  j.value("format_version", jsonString(std::to_string(v.version_major) + "." + std::to_string(v.version_minor)));
  j.value("packed", jbool(s.packed));
  j.value("bases", u64(set.bases.size()));
  j.value("targets", u64(set.targets.size()));
  j.close();

  j.open("sizes", '{');
  j.value("total", u64(s.file_size));
  j.value("header_table", u64(s.header_table_bytes));
  j.value("base_section", u64(s.base_section_bytes));
  j.value("targets_section", u64(s.targets_section_bytes));
  j.value("payloads", u64(s.payload_bytes));
  j.value("other_sections", u64(s.other_section_bytes));
  j.value("padding", u64(s.padding_bytes));
  j.open("sections", '[');
  for (size_t i = 0; i < s.sections.size(); ++i) {
    j.open("", '{');
    j.value("index", u64(i));
    j.value("type", jsonString(s.sections[i].type));
    j.value("role", jsonString(s.section_roles[i]));
    j.value("offset", u64(s.sections[i].offset));
    j.value("size", u64(s.sections[i].size));
    j.close();
  }
  j.close();
  j.open("baselines", '{');
  j.open("dense_float32", '{');
  j.value("bytes", u64(s.dense_float_bytes));
  j.value("ratio", jnum(ratioValue(s.dense_float_bytes, s.file_size)));
  j.close();
  j.open("sparse_float32", '{');
  j.value("bytes", u64(s.sparse_float_bytes));
  j.value("ratio", jnum(ratioValue(s.sparse_float_bytes, s.file_size)));
  j.value("entries_from", jsonString(s.sparse_from_reference ? "reference" : "file"));
  j.close();
  if (v.reference_path.empty()) {
    j.value("reference", "null");
  } else {
    j.open("reference", '{');
    j.value("path", jsonString(v.reference_path));
    j.value("bytes", u64(v.reference_size));
    j.value("ratio", jnum(ratioValue(v.reference_size, s.file_size)));
    j.close();
  }
  j.open("inputs", '[');
  for (const auto& [p, n] : v.inputs) {
    j.open("", '{');
    j.value("path", jsonString(p));
    j.value("bytes", u64(n));
    j.value("ratio", jnum(ratioValue(n, s.file_size)));
    j.close();
  }
  j.close();
  j.close();  // baselines
  j.close();  // sizes

  j.open("targets", '[');
  for (size_t ti = 0; ti < set.targets.size(); ++ti) {
    const Target& t = set.targets[ti];
    const TargetSize& ts = s.targets[ti];
    j.open("", '{');
    j.value("name", jsonString(t.name));
    j.value("base", u64(t.base));
    j.value("payload_bytes", u64(ts.payload_bytes));
    j.value("dense_float32_bytes", u64(ts.dense_float_bytes));
    j.value("sparse_float32_bytes", u64(ts.sparse_float_bytes));
    j.open("channels", '[');
    for (size_t ci = 0; ci < t.channels.size(); ++ci) {
      const ChannelSize& c = ts.channels[ci];
      j.open("", '{');
      j.value("channel", jsonString(c.label));
      j.value("storage", jsonString(storageName(c.storage)));
      j.value("components", u64(c.components));
      j.value("entries", u64(c.entries));
      j.value("section", u64(c.section));
      j.value("payload_bytes", u64(c.payload_bytes));
      j.value("index_bytes", c.index_bytes ? u64(*c.index_bytes) : "null");
      j.value("value_bytes", c.value_bytes ? u64(*c.value_bytes) : "null");
      j.value("dense_float32_bytes", u64(c.dense_float_bytes));
      j.value("sparse_float32_bytes", u64(c.sparse_float_bytes));
      j.value("sparse_entries", u64(c.sparse_entries));
      j.value("recorded_bound", jnum(t.channels[ci].error_bound));
      if (v.errors) jsonChannelErrors(j, v.errors->targets[ti].channels[ci]);
      else j.value("errors", "null");
      j.close();
    }
    j.close();
    j.open("reference_only_channels", '[');
    if (v.errors)
      for (size_t ci = t.channels.size(); ci < v.errors->targets[ti].channels.size(); ++ci) {
        const ChannelError& e = v.errors->targets[ti].channels[ci];
        j.open("", '{');
        j.value("channel", jsonString(e.label));
        jsonChannelErrors(j, e);
        j.close();
      }
    j.close();
    j.close();
  }
  j.close();

  if (!v.errors) {
    j.value("reference", "null");
    j.value("blends", "null");
  } else {
    const ErrorReport& e = *v.errors;
    j.open("reference", '{');
    j.value("path", jsonString(v.reference_path));
    j.value("bytes", u64(v.reference_size));
    j.open("reference_only_targets", '[');
    for (const std::string& n : e.reference_only) j.value("", jsonString(n));
    j.close();
    j.open("angles", '{');
    j.value("measured", jbool(e.angles_measured));
    j.value("note", e.angles_measured ? "null" : jsonString(e.angles_note));
    j.close();
    j.close();
    j.open("blends", '{');
    j.value("samples", u64(v.samples));
    j.value("seed", u64(v.seed));
    j.open("results", '[');
    for (const BlendSample& b : e.blends) {
      j.open("", '{');
      j.value("name", jsonString(b.name));
      j.open("targets", '[');
      for (uint32_t ti : b.targets) j.value("", jsonString(set.targets[ti].name));
      j.close();
      j.open("weights", '[');
      for (double w : b.weights) j.value("", jnum(w));
      j.close();
      j.open("channels", '[');
      for (const BlendChannelError& c : b.channels) {
        j.open("", '{');
        j.value("channel", jsonString(c.label));
        j.value("max", jnum(c.max_error));
        j.value("worst_base", u64(c.worst_base));
        j.value("worst_vertex", u64(c.worst_vertex));
        j.value("weight_sum", jnum(c.weight_sum));
        j.value("bound", jopt(c.bound));
        j.value("bound_exceeded", jbool(c.bound_exceeded));
        j.close();
      }
      j.close();
      j.close();
    }
    j.close();
    j.close();
  }

  if (!v.gate_requested) {
    j.value("gate", "null");
  } else {
    j.open("gate", '{');
    j.value("source", jsonString(v.errors ? "measured" : "recorded-bounds"));
    j.value("max_error", jopt(v.gate.max_error));
    j.value("relative", jbool(v.gate.relative));
    j.value("blend_max_error", jopt(v.gate.blend_max_error));
    j.value("max_angle", jopt(v.gate.max_angle));
    j.value("check_bounds", jbool(v.gate.check_bounds));
    j.value("passed", jbool(v.failures.empty()));
    j.open("failures", '[');
    for (const GateFailure& f : v.failures) j.value("", jsonString(f.message));
    j.close();
    j.close();
  }
  j.close();
  return j.str();
}

std::string renderCsv(const StatsView& v) {
  auto field = [](const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
  };
  std::string out =
      "target,base,channel,storage,components,entries,payload_bytes,index_bytes,value_bytes,"
      "dense_float32_bytes,sparse_float32_bytes,recorded_bound,max_error,rms_error,mean_error,"
      "worst_vertex,max_angle,mean_angle,bound_exceeded\n";
  for (const Row& r : buildRows(v)) {
    std::vector<std::string> f;
    f.push_back(field(r.target_name));
    f.push_back(u64(r.base));
    f.push_back(field(r.label));
    if (r.size) {
      const ChannelSize& c = *r.size;
      f.insert(f.end(), {storageName(c.storage), u64(c.components), u64(c.entries), u64(c.payload_bytes),
                         c.index_bytes ? u64(*c.index_bytes) : "", c.value_bytes ? u64(*c.value_bytes) : "",
                         u64(c.dense_float_bytes), u64(c.sparse_float_bytes)});
    } else {
      f.insert(f.end(), 8, "");
    }
    f.push_back(r.recorded_bound ? formatFloat(*r.recorded_bound) : "");
    if (r.error) {
      const ChannelError& e = *r.error;
      f.insert(f.end(), {formatFloat(e.max_error), formatFloat(e.rms_error), formatFloat(e.mean_error),
                         u64(e.worst_vertex), e.max_angle ? formatFloat(*e.max_angle) : "",
                         e.mean_angle ? formatFloat(*e.mean_angle) : "", e.bound_exceeded ? "true" : "false"});
    } else {
      f.insert(f.end(), 7, "");
    }
    std::string line;
    for (size_t i = 0; i < f.size(); ++i) line += (i ? "," : "") + f[i];
    out += line + "\n";
  }
  return out;
}

}  // namespace morphpack
