#include "bench/scenario/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <system_error>

#include "bench/scenario/archive.hpp"
#include "bench/scenario/recorded_source.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "sim/recorded_truth.hpp"

namespace otsimu::bench {
namespace {

// A scenario name becomes file names (plots/figure4_<name>.png) and JSON strings: letters,
// digits, '_', '-', '.' and '+', not starting with '.', at most 64 bytes.
bool valid_name(const std::string& n) {
  if (n.empty() || n.size() > 64 || n.front() == '.' || n.front() == '-') return false;
  for (const char c : n) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.' || c == '+';
    if (!ok) return false;
  }
  return true;
}

using Archive = YamlReadArchive;

std::filesystem::path existing_file(Archive* a, std::string_view key, const std::string& name);

void read_imu(Archive* a, sensors::ImuParams& p) {
  // `kalibr: imu.yaml` (relative to the file that says it): the noise densities and rate of a
  // Kalibr IMU file become the defaults of the keys below, so explicit keys beside it win.
  if (a->Has("kalibr")) {
    std::string name;
    a->Visit(MakeNameValue("kalibr", &name));
    // Without throwing: a name the file system refuses (too long, a loop) is this key's error.
    apply_kalibr_imu(load_kalibr_imu(existing_file(a, "kalibr", name)), p);
  }
  p.Serialize(a);
  // A rate from the Kalibr file is a default the range of `rate_hz` does not see.
  if (p.rate_hz > kMaxImuRateHz)
    a->Fail("kalibr", "update_rate = " + std::to_string(p.rate_hz) + " is above the simulator's " +
                          std::to_string(static_cast<int>(kMaxImuRateHz)) + " Hz");
}

// A key's file path, relative to the file that says it; a name the file system refuses, or no
// regular file there, is that key's error.
std::filesystem::path existing_file(Archive* a, std::string_view key, const std::string& name) {
  std::filesystem::path path(name);
  if (path.is_relative()) path = std::filesystem::path(a->reader().location_of(key).file).parent_path() / path;
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
    a->Fail(key, "cannot read " + path.string() + ": " + ec.message());
  if (!std::filesystem::is_regular_file(st)) a->Fail(key, "no such file: " + path.string());
  return path;
}

// motion.type recorded: the file read and fitted now (recorded_source.hpp), its errors this
// key's; a tracking run whose start-up rest lies within the span.
void read_recorded_motion(Archive* m, Scenario& s) {
  const char* key = s.motion.hdf5.empty() ? "file" : "hdf5";
  if (s.experiment != Experiment::kTracking) m->Fail("type", "a recorded motion is for tracking experiments only");
  const std::filesystem::path path = existing_file(m, key, s.motion.hdf5.empty() ? s.motion.file : s.motion.hdf5);
  try {
    load_recorded_motion(s.motion, path);
  } catch (const std::exception& e) {
    m->Fail(key, e.what());
  }
  if (s.rest_s >= s.motion.recorded_span_s)
    m->Fail("rest_s", "is " + std::to_string(s.rest_s) + " s, not within the recorded motion's span of " +
                          std::to_string(s.motion.recorded_span_s) + " s");
}

// A recorded motion's truth step must divide both IMU periods (sim/recorded_truth.hpp); IMUs of
// unrelated rates leave only a step too fine to record.
void check_recorded_rates(Archive* r, const Scenario& s) {
  const TimeNs p1 = s_to_ns(1.0 / s.imu1.rate_hz), p2 = s_to_ns(1.0 / s.imu2.rate_hz);
  const TimeNs dt = sim::recorded_truth_step_ns({p1, p2});
  if (dt < 100'000)
    r->Fail(r->Has("imu1") ? "imu1" : "imu", "the IMU periods " + std::to_string(p1) + " and " + std::to_string(p2) +
                                 " ns have no common truth step of at least 0.1 ms (a recorded motion's truth is "
                                 "sampled at one step dividing both): give imu1 and imu2 the same rate_hz");
}

bool known_filter(const std::string& name) { return name == "paper" || name == "eskf" || name == "gyro"; }

// `filters:` a sequence of names (the defaults of FilterSpec) or mappings (FilterSpec::Serialize);
// absent: all three with their defaults. Echoed as given: {name} for a name, every key for a
// mapping, the names alone when absent.
void read_filters(Archive* root, Scenario& s) {
  Json arr = Json::array();
  const ConfigNode* node = root->reader().raw("filters");
  if (!node || node->is_null()) {
    for (const char* n : {"paper", "eskf", "gyro"}) {
      FilterSpec f;
      f.name = n;
      s.filters.push_back(f);
      arr.push_back(f.name);
    }
  } else if (!node->is_sequence()) {
    root->Fail("filters", "expected a sequence of filter names or mappings, got " + node->describe());
  } else if (node->items().empty()) {
    // No filter: no figure at all (an empty runs.csv).
    root->Fail("filters", "is empty: name at least one filter (paper, eskf, gyro), or leave the key out for all three");
  }
  for (std::size_t i = 0; node && node->is_sequence() && i < node->items().size(); ++i) {
    const ConfigNode& item = node->items()[i];
    const std::string path = root->reader().path_of("filters") + "[" + std::to_string(i) + "]";
    const auto fail = [&](const std::string& message) {
      throw ConfigError(item.location().file, item.location().line, item.location().column, path, message);
    };
    FilterSpec f;
    Json slot = Json::object();
    if (item.is_scalar()) {
      f.name = item.scalar();
      slot["name"] = f.name;
    } else if (item.is_map()) {
      const YamlReader fr(item, path);
      Archive fa(fr, &slot);
      f.Serialize(&fa);
      fr.finish();
    } else {
      fail("expected a filter name or a mapping, got " + item.describe());
    }
    if (!known_filter(f.name)) fail("unknown filter '" + f.name + "'; known: paper, eskf, gyro");
    for (const auto& g : s.filters)
      if (g.name == f.name) fail("filter '" + f.name + "' is listed twice");
    s.filters.push_back(f);
    arr.push_back(slot);
  }
  if (root->echo()) (*root->echo())["filters"] = arr;
}

// `tuning: {<filter name>: {<NoiseTuning key>: value}}` at the top level (the fragment `otsimu
// tune` writes): the keys given replace the same keys of the listed filter of that name, so an
// `include: tuned.yaml` works whatever the file's `filters:` list is. A filter name that is valid
// but not listed is checked and then has nothing to apply to. Echoed as given.
void read_top_level_tuning(Archive* root, Scenario& s) {
  if (!root->Has("tuning")) return;
  const auto tr = root->reader().maybe_child("tuning");
  Json echo = Json::object();
  Archive t(tr ? *tr : YamlReader(ConfigNode(), "tuning"), &echo, /*echo_defaults=*/false);
  for (const std::string& name : t.reader().keys()) {
    if (!known_filter(name)) t.Fail(name, "unknown filter '" + name + "'; known: paper, eskf, gyro");
    NoiseTuning unused;  // a filter that is not listed
    NoiseTuning* target = &unused;
    for (FilterSpec& spec : s.filters)
      if (spec.name == name) target = &spec.tuning;
    t.VisitMap(name, [&](Archive* f) { target->Serialize(f); });
  }
  if (root->echo()) (*root->echo())["tuning"] = echo;
}

void read_occlusion(Archive* o, Scenario& s) {
  const bool recorded = s.motion.type == MotionSpec::Type::kRecorded;
  s.occlusion.Serialize(o, s.rest_s, recorded ? s.motion.recorded_span_s : 0.0);
  const double samples = (s.settle_s + s.duration_s()) * std::max(s.imu1.rate_hz, s.imu2.rate_hz);
  if (samples > kMaxImuSamples)
    o->Fail("window_s", "the run of " + std::to_string(s.settle_s + s.duration_s()) + " s at the IMU rate gives " +
                            std::to_string(static_cast<long long>(samples)) + " samples per IMU, above the limit of " +
                            std::to_string(static_cast<long long>(kMaxImuSamples)));
}

void read_calibration(Archive* c, Scenario& s) {
  CalibrationSpec& cal = s.calibration;
  cal.Serialize(c);
  // The static pose sequence is simulated at the IMU rate like the tracking run: the same limit.
  const double sequence_s = cal.poses * (cal.settle_s + cal.record_s);
  const bool simulated = s.experiment == Experiment::kCalibration || cal.source == CalibrationSpec::Source::kEstimated;
  if (s.motion.type == MotionSpec::Type::kRecorded && cal.source == CalibrationSpec::Source::kEstimated)
    c->Fail("source", "a recorded motion has no calibration sequence (the hand-held rig has no stage): set "
                      "calibration.source: truth");
  if (simulated && sequence_s > kMaxRunS)
    c->Fail("poses", "the pose sequence (poses x (settle_s + record_s) = " + std::to_string(sequence_s) +
                         " s) is longer than the " + std::to_string(static_cast<int>(kMaxRunS)) + " s limit");
}

// Reads one variant's fully merged tree into a Scenario: the scenario's own keys, in the order
// of the echo (s.effective).
Scenario read_scenario(const ConfigNode& tree, const std::filesystem::path& file) {
  Scenario s;
  s.file = file;
  const YamlReader top(tree);
  Archive root(top, &s.effective);
  Archive* r = &root;
  r->Visit(MakeNameValue("name", &s.name).required());
  if (!valid_name(s.name))
    r->Fail("name", "must be 1 to 64 letters, digits, '_', '-', '.' or '+', not starting with '.' or '-' "
                    "(it names output files)");
  r->Visit(MakeNameValue("description", &s.description));
  r->Visit(MakeNameValue("experiment", &s.experiment).names(kExperimentNames));
  r->Visit(MakeNameValue("seed", &s.seed));
  r->Visit(MakeNameValue("runs", &s.runs).in(Range::between(1, 1e7)));
  r->VisitMap("physics", [&](Archive* p) { p->Visit(MakeNameValue("settle_s", &s.settle_s).in(run_time())); });
  r->VisitMap("motion", [&](Archive* m) {
    m->Visit(MakeNameValue("rest_s", &s.rest_s).in(run_time()));
    s.motion.Serialize(m);
    if (s.motion.type == MotionSpec::Type::kRecorded) read_recorded_motion(m, s);
  });
  r->Visit(MakeNameValue("ots", &s.ots));
  sensors::ImuParams base;
  r->VisitMap("imu", [&](Archive* i) { read_imu(i, base); });
  // Per-IMU keys override the shared ones: they start from the values of `imu`.
  s.imu1 = base;
  s.imu2 = base;
  if (r->Has("imu1")) r->VisitMap("imu1", [&](Archive* i) { read_imu(i, s.imu1); });
  if (r->Has("imu2")) r->VisitMap("imu2", [&](Archive* i) { read_imu(i, s.imu2); });
  try {
    s.imu1.validate();
    s.imu2.validate();
  } catch (const std::invalid_argument& e) {
    r->Fail("imu", e.what());
  }
  if (s.motion.type == MotionSpec::Type::kRecorded) check_recorded_rates(r, s);
  if (s.experiment == Experiment::kTracking) r->VisitMap("occlusion", [&](Archive* o) { read_occlusion(o, s); });
  if (r->Has("hand")) r->Visit(MakeNameValue("hand", &s.hand));
  r->VisitMap("calibration", [&](Archive* c) { read_calibration(c, s); });
  if (s.experiment == Experiment::kTracking) read_filters(r, s);
  read_top_level_tuning(r, s);
  r->VisitMap("metrics", [&](Archive* m) {
    m->Visit(MakeNameValue("instrument_length_mm", &s.instrument_length_mm).in(Range::positive()));
  });
  r->Visit(MakeNameValue("paper", &s.paper));
  top.finish();
  return s;
}

// The swept values of a variant: every leaf of its overlay as "dotted.path": value.
void collect_leaves(const ConfigNode& n, const std::string& prefix, Json& out) {
  if (n.is_map()) {
    for (const auto& m : n.members()) collect_leaves(m.value, prefix.empty() ? m.key : prefix + "." + m.key, out);
    return;
  }
  if (n.is_scalar()) {
    char* end = nullptr;
    const double v = std::strtod(n.scalar().c_str(), &end);
    if (!n.quoted() && !n.scalar().empty() && end == n.scalar().c_str() + n.scalar().size() && std::isfinite(v))
      out[prefix] = v;
    else
      out[prefix] = n.scalar();
    return;
  }
  out[prefix] = n.describe();
}

Json leaf_values(const ConfigNode& overlay) {
  Json j = Json::object();
  collect_leaves(overlay, "", j);
  return j;
}

}  // namespace

namespace {

// The fields of NoiseTuning::Serialize in its order.
struct TuningFields {
  std::vector<std::pair<std::string, double*>> fields;
  template <class T>
  void Visit(const NameValue<T>& nv) {
    fields.emplace_back(std::string(nv.name), nv.value);
  }
};

std::vector<std::pair<std::string, double*>> tuning_fields(NoiseTuning& t) {
  TuningFields a;
  t.Serialize(&a);
  return a.fields;
}

}  // namespace

std::span<const NoiseTuningKey> noise_tuning_keys() {
  static const std::vector<NoiseTuningKey> kKeys = [] {
    NoiseTuning t;
    std::vector<NoiseTuningKey> keys;
    for (const auto& [name, field] : tuning_fields(t)) keys.push_back({name, keys.size()});
    return keys;
  }();
  return kKeys;
}

double& NoiseTuningKey::of(NoiseTuning& t) const { return *tuning_fields(t).at(index).second; }
double NoiseTuningKey::of(const NoiseTuning& t) const {
  NoiseTuning copy = t;
  return of(copy);
}

KalibrImu load_kalibr_imu(const std::filesystem::path& file) {
  const YamlReader r = YamlReader::from_file(file);
  KalibrImu k;
  Archive a(r, nullptr);
  k.Serialize(&a);
  r.finish();
  return k;
}

std::string kalibr_imu_yaml(const KalibrImu& kalibr, int precision) {
  KalibrImu k = kalibr;
  YamlWriteArchive a(precision);
  k.Serialize(&a);
  return a.str();
}

void apply_kalibr_imu(const KalibrImu& k, sensors::ImuParams& p) {
  if (k.accelerometer_noise_density) p.accelerometer_noise_density = *k.accelerometer_noise_density;
  if (k.accelerometer_random_walk) p.accelerometer_random_walk = *k.accelerometer_random_walk;
  if (k.gyroscope_noise_density) p.gyroscope_noise_density = *k.gyroscope_noise_density;
  if (k.gyroscope_random_walk) p.gyroscope_random_walk = *k.gyroscope_random_walk;
  if (k.update_rate) p.rate_hz = *k.update_rate;
}

std::optional<double> Scenario::paper_value() const {
  if (!paper || variant_index >= paper->values.size()) return std::nullopt;
  return paper->values[variant_index];
}

GridArg parse_grid_arg(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 >= text.size())
    throw std::invalid_argument("--grid expects KEY=V1,V2,... (e.g. occlusion.accumulate_s=5,10,20), got '" + text + "'");
  GridArg g;
  g.key = text.substr(0, eq);
  std::size_t start = eq + 1;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string v = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (v.empty()) throw std::invalid_argument("--grid " + g.key + ": empty value in '" + text + "'");
    g.values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return g;
}

namespace {

struct GridAxis {
  std::string key;
  SourceLocation key_location;
  std::vector<ConfigNode> values;
};

// The file's `grid:` axes, then the command line's (replacing a file axis of the same key).
std::vector<GridAxis> grid_axes(const ConfigNode* grid_node, const std::vector<GridArg>& args) {
  std::vector<GridAxis> axes;
  if (grid_node) {
    if (!grid_node->is_map() || grid_node->members().empty())
      throw ConfigError(grid_node->location().file, grid_node->location().line, grid_node->location().column, "grid",
                        "expected a mapping of dotted keys to sequences of values, got " + grid_node->describe());
    for (const auto& m : grid_node->members()) {
      if (!m.value.is_sequence() || m.value.items().empty())
        throw ConfigError(m.value.location().file, m.value.location().line, m.value.location().column, "grid." + m.key,
                          "expected a non-empty sequence of values, got " + m.value.describe());
      const std::vector<ConfigNode>& items = m.value.items();
      for (std::size_t i = 0; i < items.size(); ++i)
        if (items[i].is_null())
          throw ConfigError(items[i].location().file, items[i].location().line, items[i].location().column,
                            "grid." + m.key + "[" + std::to_string(i) + "]",
                            "a value is missing (null; an empty entry between commas?)");
      axes.push_back({m.key, m.key_location, items});
    }
  }
  for (const GridArg& a : args) {
    GridAxis axis;
    axis.key = a.key;
    axis.key_location = {"--grid " + a.key, 1, 1};
    for (const std::string& v : a.values) {
      ConfigNode n = parse_yaml_string(v, "--grid " + a.key + "=" + v);
      if (!n.is_scalar())
        throw ConfigError("--grid " + a.key, 1, 1, a.key, "expected plain values, got " + n.describe());
      axis.values.push_back(std::move(n));
    }
    auto same = std::find_if(axes.begin(), axes.end(), [&](const GridAxis& x) { return x.key == a.key; });
    if (same != axes.end()) {
      *same = std::move(axis);
    } else {
      axes.push_back(std::move(axis));
    }
  }
  for (std::size_t i = 0; i < axes.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (axes[i].key == axes[j].key)
        throw ConfigError(axes[i].key_location.file, axes[i].key_location.line, axes[i].key_location.column, axes[i].key,
                          "given twice in the grid");
  return axes;
}

std::string value_text(const ConfigNode& n) { return n.is_scalar() ? n.scalar() : n.describe(); }

}  // namespace

std::vector<Scenario> load_scenario(const std::filesystem::path& file, const std::vector<GridArg>& grid,
                                    std::size_t max_variants) {
  const ConfigNode tree = load_yaml_file(file);
  if (!tree.is_map())
    throw ConfigError(file.string(), tree.location().line, tree.location().column, "",
                      "a scenario must be a mapping, got " + tree.describe());
  // Split off `variants:`; each variant is a mapping with a `label` whose other keys are merged
  // over the base (the variant's keys win), exactly as an include is merged.
  std::vector<ConfigNode> variant_nodes;
  const ConfigNode::Member* vm = tree.find("variants");
  const std::vector<GridAxis> axes = grid_axes(tree.find("grid") ? &tree.find("grid")->value : nullptr, grid);
  const ConfigNode base = tree.without("variants").without("grid");
  if (vm) {
    if (!vm->value.is_sequence() || vm->value.items().empty())
      throw ConfigError(vm->value.location().file, vm->value.location().line, vm->value.location().column,
                        "variants", "expected a non-empty sequence of mappings, got " + vm->value.describe());
    variant_nodes = vm->value.items();
  }
  std::vector<Scenario> out;
  if (!axes.empty()) {
    // Every file variant (or the file itself) crossed with every grid point.
    std::vector<std::pair<std::string, ConfigNode>> bases;  // (label, overlay)
    if (variant_nodes.empty()) bases.emplace_back("", ConfigNode());
    for (std::size_t i = 0; i < variant_nodes.size(); ++i) {
      const ConfigNode& v = variant_nodes[i];
      const ConfigNode::Member* label = v.is_map() ? v.find("label") : nullptr;
      if (!label || !label->value.is_scalar())
        throw ConfigError(v.location().file, v.location().line, v.location().column, "variants[" + std::to_string(i) + "]",
                          "every variant needs a `label:` string");
      bases.emplace_back(label->value.scalar(), v.without("label"));
    }
    // The count before anything is read (saturating: many axes overflow a product).
    std::size_t points = 1;
    std::string sizes;
    for (const GridAxis& a : axes) {
      points = points > max_variants ? points : points * a.values.size();
      sizes += (sizes.empty() ? "" : " x ") + std::to_string(a.values.size());
    }
    if (points > max_variants || bases.size() * points > max_variants) {
      const ConfigNode::Member* g = tree.find("grid");
      const SourceLocation at = g ? g->value.location() : axes.front().key_location;
      throw ConfigError(at.file, at.line, at.column, "grid",
                        "expands to more than " + std::to_string(max_variants) + " variants (" +
                            std::to_string(bases.size()) + " variant(s) x " + sizes +
                            " values); split the sweep into several files");
    }
    // Each value once on its own (the other axes at their first value): a bad value costs a pass
    // over the values, not over the product. One axis: the product is that pass.
    for (std::size_t k = 0; axes.size() > 1 && k < axes.size(); ++k)
      for (const ConfigNode& value : axes[k].values) {
        ConfigNode point;
        for (std::size_t j = 0; j < axes.size(); ++j) {
          ConfigNode nested = nest_config(axes[j].key, j == k ? value : axes[j].values.front(), axes[j].key_location);
          point = j == 0 ? std::move(nested) : merge_config(std::move(point), std::move(nested));
        }
        (void)read_scenario(merge_config(merge_config(point, bases.front().second), base), file);
      }
    for (const auto& [base_label, base_overlay] : bases) {
      for (std::size_t p = 0; p < points; ++p) {
        std::size_t rest = p;
        std::vector<std::size_t> pick(axes.size());
        for (std::size_t k = axes.size(); k-- > 0;) {
          pick[k] = rest % axes[k].values.size();
          rest /= axes[k].values.size();
        }
        ConfigNode point;  // the grid's keys in axis order; they win over the variant's
        std::string label = base_label;
        for (std::size_t k = 0; k < axes.size(); ++k) {
          const ConfigNode& value = axes[k].values[pick[k]];
          ConfigNode nested = nest_config(axes[k].key, value, axes[k].key_location);
          point = k == 0 ? std::move(nested) : merge_config(std::move(point), std::move(nested));
          label += (label.empty() ? "" : " ") + axes[k].key + "=" + value_text(value);
        }
        const ConfigNode overlay = merge_config(point, base_overlay);
        Scenario s = read_scenario(merge_config(overlay, base), file);
        s.variant_index = out.size();
        s.variant_count = bases.size() * points;
        s.label = label;
        s.swept = leaf_values(overlay);
        s.paper.reset();
        out.push_back(std::move(s));
      }
    }
    return out;
  }
  if (variant_nodes.empty()) {
    Scenario s = read_scenario(base, file);
    s.label = s.name;
    out.push_back(std::move(s));
    return out;
  }
  for (std::size_t i = 0; i < variant_nodes.size(); ++i) {
    const ConfigNode& v = variant_nodes[i];
    const std::string path = "variants[" + std::to_string(i) + "]";
    if (!v.is_map())
      throw ConfigError(v.location().file, v.location().line, v.location().column, path,
                        "expected a mapping with a label, got " + v.describe());
    const ConfigNode::Member* label = v.find("label");
    if (!label || !label->value.is_scalar())
      throw ConfigError(v.location().file, v.location().line, v.location().column, path,
                        "every variant needs a `label:` string");
    const ConfigNode overlay = v.without("label");
    Scenario s = read_scenario(merge_config(overlay, base), file);
    s.variant_index = i;
    s.variant_count = variant_nodes.size();
    s.label = label->value.scalar();
    s.swept = leaf_values(overlay);
    if (s.paper && s.paper->values.size() != variant_nodes.size())
      throw ConfigError(file.string(), 0, 0, "paper.values",
                        "has " + std::to_string(s.paper->values.size()) + " values for " +
                            std::to_string(variant_nodes.size()) + " variants");
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace otsimu::bench
