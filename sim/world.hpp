#pragma once
// RAII owner of one MuJoCo (2.2.2) model and its run data, with every MuJoCo error and warning
// turned into a C++ exception.
//
// Error scheme (MuJoCo 2.2.2 semantics, checked in its engine_util_errmem.c / engine_support.c):
// - mju_error() calls a thread-local handler if one is set, else the global mju_user_error, else
//   prints and exit(1)s. A handler that returns leaves the engine in an undefined state, and a C++
//   exception thrown from it would unwind through C frames (undefined behaviour). So around every
//   call into MuJoCo the World installs thread-local handlers (the ones MuJoCo's own compiler and
//   its Python bindings use) for the duration of the call only: the error handler copies the
//   message and longjmp()s back to a setjmp() in a small guard frame that holds no C++ object with
//   a destructor; the guard then returns normally and the World throws from ordinary C++ code.
//   Other code's handlers (global or thread-local) are saved and restored, never replaced.
// - mju_warning() calls the thread-local warning handler, which only records the text (so library
//   code never prints or writes MUJOCO_LOG.TXT). After every step the World checks
//   mjData::warning[*].number; any warning fails the step with a MujocoError stating the simulated
//   time and the warning.
// - Auto-reset: 2.2.2 has no mjDSBL_AUTORESET flag (it arrived in 3.2.1 as mjDSBL_AUTORESETNAN);
//   its mj_checkPos/Vel/Acc warn and then mj_resetData() silently. So the World never lets MuJoCo
//   see a bad state: before every step it checks qpos, qvel and ctrl with MuJoCo's own criterion
//   (NaN, inf or |x| > mjMAXVAL) and after every step qpos and qvel, failing at the step that
//   produced the value, with the state left as it was. Only a bad qacc, which mj_step checks
//   (and answers with a reset) between its own stages, cannot be pre-empted: the reset clears the
//   warning counters but 2.2.2 re-increments the one that fired, so the counter check reports it.
// - After a failure the World refuses to step until reset().
//
// Model apart from data (as mjModel / mjData, or Drake's System / Context): a World holds a shared,
// read-only model (`Model`, the compiled MJCF) and its own run data. Many Worlds may run one model,
// on any threads (MuJoCo only reads mjModel while stepping); clone() shares the model and copies the
// data. A World that changes its physics options (mutable_model()) first gets a private copy of the
// model, so no other World sees the change. One exception to the threads: MuJoCo 2.2.2 formats a
// warning's text (mju_warningText) into one process-wide buffer, so two Worlds that warn at the
// same instant may garble each other's message; a warning already fails the step (above), so
// this only touches the text of a failure.
//
// One World per thread: MuJoCo is deterministic for a given model, data and sequence of inputs,
// so equal inputs give bit-identical results.
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include <mujoco/mujoco.h>

#include "fusion/types.hpp"

namespace otsimu::sim {

// MuJoCo failed during a run: mju_error, a warning, or a non-finite state. The message names the
// model, the simulated time and what MuJoCo said.
class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A compiled model, shared read-only by the Worlds that run it.
using Model = std::shared_ptr<const mjModel>;

class World {
 public:
  // Parses and compiles an MJCF file. Throws std::invalid_argument naming the file when it is
  // missing or unreadable, when MuJoCo rejects it (its message included), when the compiler
  // warns, or when the timestep is not a whole number of nanoseconds.
  static World load(const std::string& path);
  // Same from an in-memory MJCF document; `name` stands for the file in messages.
  static World from_xml(std::string_view xml, std::string_view name = "inline.xml");
  // A World with fresh data on an existing model (no parsing, no compiling); `name` names the
  // model in messages (its file).
  World(Model model, std::string name);

  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  ~World();

  // The same model (shared) and a copy of the current data (no XML parsing).
  World clone() const;

  const mjModel* model() const noexcept { return model_.get(); }
  // The model to share with other Worlds.
  const Model& shared_model() const noexcept { return model_; }
  const mjData* data() const noexcept { return data_.get(); }
  // For physics options (e.g. disable flags) only; array sizes and the timestep (cached at load)
  // must not change. A shared model is copied first (copy on write), so pointers from model()
  // taken before may refer to the shared one: take them after.
  mjModel* mutable_model();
  // Inputs (ctrl, mocap_pos/quat, qpos/qvel when setting a state, then forward()).
  mjData* mutable_data() noexcept { return data_.get(); }

  // One physics step (mj_step), then the warning and finiteness checks. Throws MujocoError.
  void step();
  void step(std::int64_t n);
  // mj_forward with the same checks (after setting a state or mocap poses by hand).
  void forward();
  // mj_resetData + mj_forward: back to the model's initial state, time 0, failure cleared.
  void reset();

  bool failed() const noexcept { return !failure_.empty(); }
  // Steps taken since the last reset, and the simulated time they make (exact, int64 ns).
  std::int64_t step_count() const noexcept { return steps_; }
  TimeNs time_ns() const noexcept { return steps_ * dt_ns_; }
  TimeNs timestep_ns() const noexcept { return dt_ns_; }
  const std::string& name() const noexcept { return name_; }

  // Id of a named element (mjOBJ_BODY, mjOBJ_SITE, ...). Throws std::invalid_argument naming
  // the element and the model when it does not exist.
  int id(mjtObj type, std::string_view element_name) const;

 private:
  struct ModelDeleter {
    void operator()(mjModel* m) const noexcept;
  };
  struct DataDeleter {
    void operator()(mjData* d) const noexcept;
  };

  [[noreturn]] void fail(const std::string& what, TimeNs t_ns);
  void check_after_step(TimeNs t_before_ns);
  void check_inputs(TimeNs t_ns);
  void check_usable() const;

  // Takes ownership of a freshly compiled model.
  static Model adopt(mjModel* m);

  Model model_;
  bool model_private_ = false;  // model_ was copied for this World alone (mutable_model())
  std::unique_ptr<mjData, DataDeleter> data_;
  std::string name_;
  TimeNs dt_ns_ = 0;
  std::int64_t steps_ = 0;
  std::string failure_;  // non-empty after a failed step
};

}  // namespace otsimu::sim
