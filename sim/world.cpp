#include "sim/world.hpp"

#include "sim/mujoco_guard.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>


namespace otsimu::sim {
namespace {

using detail::clear_mujoco_warning;
using detail::first_mujoco_warning;
using detail::last_mujoco_error;

template <typename F>
bool guarded(F& f) noexcept {
  return detail::mujoco_guarded(f);
}

const char* warning_name(int i) {
  switch (i) {
    case mjWARN_INERTIA: return "mjWARN_INERTIA";
    case mjWARN_CONTACTFULL: return "mjWARN_CONTACTFULL";
    case mjWARN_CNSTRFULL: return "mjWARN_CNSTRFULL";
    case mjWARN_VGEOMFULL: return "mjWARN_VGEOMFULL";
    case mjWARN_BADQPOS: return "mjWARN_BADQPOS";
    case mjWARN_BADQVEL: return "mjWARN_BADQVEL";
    case mjWARN_BADQACC: return "mjWARN_BADQACC";
    case mjWARN_BADCTRL: return "mjWARN_BADCTRL";
    default: return "unknown warning";
  }
}

std::string format_time(TimeNs t_ns) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "t = %.6f s", ns_to_s(t_ns));
  return buf;
}

std::string in_quotes(std::string_view s) {
  std::string r;
  r.reserve(s.size() + 2);
  r.push_back('\'');
  r.append(s);
  r.push_back('\'');
  return r;
}

// The model's timestep in whole nanoseconds; the truth is keyed by int64 ns.
TimeNs checked_timestep_ns(const mjModel* m, const std::string& name) {
  const double dt = m->opt.timestep;
  const double dt_ns = dt * 1e9;
  if (!(dt > 0) || !std::isfinite(dt) || std::abs(dt_ns - std::round(dt_ns)) > 1e-3) {
    std::ostringstream msg;
    msg.precision(17);
    msg << "model " << in_quotes(name) << ": timestep " << dt
        << " s is not a positive whole number of nanoseconds";
    throw std::invalid_argument(msg.str());
  }
  return static_cast<TimeNs>(std::llround(dt_ns));
}

struct LoadResult {
  mjModel* model = nullptr;
  bool engine_error = false;
  char message[2048] = {};
};

// mj_loadXML reports parse and compile errors through `message` (its compiler catches engine
// errors itself); only an allocation failure in the parser would reach our handler, and would
// leave 2.2.2's loader mutex locked, so later loads would block: a process-fatal case anyway.
void load_guarded(LoadResult& r, const char* filename, const mjVFS* vfs) {
  auto call = [&r, filename, vfs] {
    r.model = mj_loadXML(filename, vfs, r.message, static_cast<int>(sizeof r.message));
  };
  if (!guarded(call)) {
    r.model = nullptr;
    r.engine_error = true;
  }
}

[[noreturn]] void throw_load_error(const std::string& name, const LoadResult& r) {
  const char* what = r.engine_error ? last_mujoco_error() : r.message;
  throw std::invalid_argument("MuJoCo could not load model " + in_quotes(name) + ": " +
                              (what[0] ? std::string(what) : std::string("(no message)")));
}

// Index of the first value MuJoCo's mju_isBad would flag (NaN, inf or |x| > mjMAXVAL), or -1.
int first_bad(const double* x, int n) {
  for (int i = 0; i < n; ++i) {
    if (!(std::abs(x[i]) <= mjMAXVAL)) return i;
  }
  return -1;
}

}  // namespace

void World::ModelDeleter::operator()(mjModel* m) const noexcept {
  auto call = [m] { mj_deleteModel(m); };
  guarded(call);
}

void World::DataDeleter::operator()(mjData* d) const noexcept {
  auto call = [d] { mj_deleteData(d); };
  guarded(call);
}

Model World::adopt(mjModel* m) { return Model(m, ModelDeleter{}); }

World::World(Model model, std::string name) : model_(std::move(model)), name_(std::move(name)) {
  if (!model_) throw std::invalid_argument("World: no model given for " + in_quotes(name_));
  dt_ns_ = checked_timestep_ns(model_.get(), name_);
  mjData* d = nullptr;
  const mjModel* m = model_.get();
  auto make = [&d, m] { d = mj_makeData(m); };
  if (!guarded(make) || d == nullptr) {
    throw std::invalid_argument("MuJoCo could not allocate data for model " + in_quotes(name_) + ": " +
                                std::string(last_mujoco_error()));
  }
  data_.reset(d);
  reset();
}

World World::load(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw std::invalid_argument("model file " + in_quotes(path) + " does not exist or is not a regular file");
  }
  if (!std::ifstream(path).good()) {
    throw std::invalid_argument("model file " + in_quotes(path) + " cannot be read");
  }
  LoadResult r;
  load_guarded(r, path.c_str(), nullptr);
  if (r.model == nullptr) throw_load_error(path, r);
  if (r.message[0] != '\0') {
    ModelDeleter{}(r.model);
    throw std::invalid_argument("model " + in_quotes(path) + " compiled with a warning: " + r.message);
  }
  return World(adopt(r.model), path);
}

World World::from_xml(std::string_view xml, std::string_view name) {
  const std::string file(name.empty() ? "inline.xml" : name);
  if (file.size() >= mjMAXVFSNAME || file.find('/') != std::string::npos) {
    throw std::invalid_argument("World::from_xml: name " + in_quotes(file) +
                                " must be a plain file name shorter than " + std::to_string(mjMAXVFSNAME));
  }
  // mjVFS holds 2000 file names of 1000 chars: too big for the stack.
  auto vfs = std::make_unique<mjVFS>();
  LoadResult r;
  {
    mjVFS* v = vfs.get();
    int status = -1;
    auto add = [v, &status, &file, &xml] {
      mj_defaultVFS(v);
      status = mj_makeEmptyFileVFS(v, file.c_str(), static_cast<int>(xml.size()));
      if (status == 0) std::memcpy(v->filedata[v->nfile - 1], xml.data(), xml.size());
    };
    auto drop = [v] { mj_deleteVFS(v); };
    if (!guarded(add) || status != 0) {
      guarded(drop);
      throw std::invalid_argument("World::from_xml: could not place " + in_quotes(file) +
                                  " in MuJoCo's virtual file system (status " + std::to_string(status) + ")");
    }
    load_guarded(r, file.c_str(), v);
    guarded(drop);
  }
  if (r.model == nullptr) throw_load_error(file, r);
  if (r.message[0] != '\0') {
    ModelDeleter{}(r.model);
    throw std::invalid_argument("model " + in_quotes(file) + " compiled with a warning: " + r.message);
  }
  return World(adopt(r.model), file);
}

World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;
World::~World() = default;

mjModel* World::mutable_model() {
  if (!model_private_ || model_.use_count() > 1) {
    const mjModel* src_m = model_.get();
    mjModel* m = nullptr;
    auto copy_model = [&m, src_m] { m = mj_copyModel(nullptr, src_m); };
    if (!guarded(copy_model) || m == nullptr) {
      throw MujocoError("MuJoCo could not copy model " + in_quotes(name_) + ": " + std::string(last_mujoco_error()));
    }
    model_ = adopt(m);
    model_private_ = true;
  }
  // Ours alone (allocated non-const by adopt): writing through it is defined.
  return const_cast<mjModel*>(model_.get());
}

World World::clone() const {
  const mjData* src_d = data_.get();
  const mjModel* m = model_.get();
  World copy(model_, name_);
  mjData* dst_d = copy.data_.get();
  auto copy_data = [dst_d, m, src_d] { mj_copyData(dst_d, m, src_d); };
  if (!guarded(copy_data)) {
    throw MujocoError("MuJoCo could not copy data of model " + in_quotes(name_) + ": " + std::string(last_mujoco_error()));
  }
  copy.steps_ = steps_;
  copy.failure_ = failure_;
  return copy;
}

void World::check_usable() const {
  if (!failure_.empty()) {
    throw MujocoError("World " + in_quotes(name_) + " failed earlier (" + failure_ + "); call reset() first");
  }
}

void World::fail(const std::string& what, TimeNs t_ns) {
  failure_ = what + " at " + format_time(t_ns) + " (step " + std::to_string(t_ns / dt_ns_) + ")";
  throw MujocoError("MuJoCo " + failure_ + " in model " + in_quotes(name_));
}

void World::check_after_step(TimeNs t_before_ns) {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  for (int i = 0; i < mjNWARNING; ++i) {
    if (d->warning[i].number != 0) {
      std::string what = std::string("warning ") + warning_name(i) + " (info " +
                         std::to_string(d->warning[i].lastinfo) + ")";
      if (*first_mujoco_warning() != '\0') what += ": " + std::string(first_mujoco_warning());
      // An auto-reset has already happened for the bad-state warnings: say so.
      if (i == mjWARN_BADQPOS || i == mjWARN_BADQVEL || i == mjWARN_BADQACC) {
        what += " [MuJoCo 2.2.2 reset the state]";
      }
      fail(what, t_before_ns);
    }
  }
  // A state the next step would reset: report it at the step that produced it.
  for (const auto& [name, x, n] : {std::tuple{"qpos", d->qpos, m->nq}, std::tuple{"qvel", d->qvel, m->nv}}) {
    const int i = first_bad(x, n);
    if (i >= 0) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "diverged: %s[%d] = %g after the step", name, i, x[i]);
      fail(buf, t_before_ns);
    }
  }
}

// MuJoCo 2.2.2 answers a bad qpos/qvel with a warning and a silent mj_resetData, and a bad ctrl
// by zeroing every control. Refusing to step keeps the state as it was for inspection.
void World::check_inputs(TimeNs t) {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  struct Field {
    const char* name;
    const double* x;
    int n;
    const char* mujoco_would;
  };
  const Field fields[] = {
      {"qpos", d->qpos, m->nq, "warn (mjWARN_BADQPOS) and reset the state"},
      {"qvel", d->qvel, m->nv, "warn (mjWARN_BADQVEL) and reset the state"},
      {"ctrl", d->ctrl, m->nu, "warn (mjWARN_BADCTRL) and zero every control"},
  };
  for (const Field& f : fields) {
    const int i = first_bad(f.x, f.n);
    if (i >= 0) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "bad input %s[%d] = %g before the step (MuJoCo would %s)", f.name, i, f.x[i],
                    f.mujoco_would);
      fail(buf, t);
    }
  }
}

void World::step() {
  check_usable();
  const TimeNs t = time_ns();
  check_inputs(t);
  clear_mujoco_warning();
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  auto call = [m, d] { mj_step(m, d); };
  if (!guarded(call)) fail("error in mj_step: " + std::string(last_mujoco_error()), t);
  ++steps_;
  check_after_step(t);
}

void World::step(std::int64_t n) {
  if (n < 0) throw std::invalid_argument("World::step: step count must be >= 0; got " + std::to_string(n));
  for (std::int64_t i = 0; i < n; ++i) step();
}

void World::forward() {
  check_usable();
  const TimeNs t = time_ns();
  clear_mujoco_warning();
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  auto call = [m, d] { mj_forward(m, d); };
  if (!guarded(call)) fail("error in mj_forward: " + std::string(last_mujoco_error()), t);
  check_after_step(t);
}

void World::reset() {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  auto call = [m, d] { mj_resetData(m, d); };
  if (!guarded(call)) throw MujocoError("error in mj_resetData for model " + in_quotes(name_) + ": " + last_mujoco_error());
  steps_ = 0;
  failure_.clear();
  forward();
}

int World::id(mjtObj type, std::string_view element_name) const {
  const std::string key(element_name);
  const int i = mj_name2id(model_.get(), type, key.c_str());
  if (i < 0) {
    const char* type_name = mju_type2Str(type);
    throw std::invalid_argument("model " + in_quotes(name_) + " has no " + (type_name ? type_name : "element") +
                                " named " + in_quotes(key));
  }
  return i;
}

}  // namespace otsimu::sim
