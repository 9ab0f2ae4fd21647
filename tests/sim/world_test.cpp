// The MuJoCo wrapper: loading, error and warning handling, reset, clone, determinism.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "sim/testbed.hpp"
#include "sim/world.hpp"

extern "C" {
// MuJoCo 2.2.2's thread-local handler slots (see sim/world.cpp): the guard must leave them as found.
void (*_mjPRIVATE__get_tls_error_fn())(const char*);
void (*_mjPRIVATE__get_tls_warning_fn())(const char*);
}

using namespace otsimu;
using namespace otsimu::sim;
using Catch::Matchers::Contains;

namespace {

// A pendulum with no collisions: small enough to reason about, steps without warnings.
constexpr const char* kPendulum = R"(
<mujoco>
  <option timestep="0.001"/>
  <worldbody>
    <body name="arm" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator><motor name="m" joint="hinge"/></actuator>
</mujoco>)";

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p;
}

}  // namespace

TEST_CASE("World loads the testbed and counts time in whole nanoseconds", "[sim][world]") {
  World w = World::load(default_testbed_model_path());
  CHECK(w.timestep_ns() == 1'000'000);  // testbed.xml: timestep 0.001 s
  CHECK(w.model()->opt.gravity[2] == -9.80665);
  w.step(250);
  CHECK(w.step_count() == 250);
  CHECK(w.time_ns() == 250'000'000);
  w.reset();
  CHECK(w.time_ns() == 0);
  CHECK(w.data()->time == 0.0);
}

TEST_CASE("A missing model file is a clear error naming the file", "[sim][world]") {
  const std::string path = "/nonexistent/dir/testbed_missing.xml";
  CHECK_THROWS_AS(World::load(path), std::invalid_argument);
  const std::string msg = message_of([&] { World::load(path); });
  CHECK_THAT(msg, Contains(path) && Contains("does not exist"));
}

TEST_CASE("A malformed model is a clear error with MuJoCo's message and the file name", "[sim][world]") {
  SECTION("broken XML in a file") {
    const auto p = temp_file("otsimu_world_test_broken.xml", "<mujoco><worldbody><body name='a'></worldbody>");
    CHECK_THROWS_AS(World::load(p.string()), std::invalid_argument);
    const std::string msg = message_of([&] { World::load(p.string()); });
    CHECK_THAT(msg, Contains(p.string()) && Contains("MuJoCo could not load"));
    std::filesystem::remove(p);
  }
  SECTION("an unknown attribute, from memory") {
    const std::string msg =
        message_of([] { World::from_xml("<mujoco><worldbody><geom type='sphere' sizee='1'/></worldbody></mujoco>", "bad.xml"); });
    // MuJoCo names the offending attribute; we add the model's name.
    CHECK_THAT(msg, Contains("bad.xml") && Contains("sizee"));
  }
  SECTION("a timestep that is not a whole number of nanoseconds") {
    const std::string msg = message_of([] {
      World::from_xml("<mujoco><option timestep='0.0010000004'/><worldbody/></mujoco>", "dt.xml");
    });
    CHECK_THAT(msg, Contains("dt.xml") && Contains("timestep"));
  }
}

TEST_CASE("A MuJoCo warning during a run fails the step with the simulated time", "[sim][world]") {
  World w = World::from_xml(kPendulum, "pendulum.xml");
  w.step(7);
  SECTION("a NaN control is refused before MuJoCo would zero all controls") {
    w.mutable_data()->ctrl[0] = std::numeric_limits<double>::quiet_NaN();
    const std::string msg = message_of([&] { w.step(); });
    // The failing step starts at step 7, t = 0.007 s; the state is kept as it was.
    CHECK_THAT(msg, Contains("ctrl[0]") && Contains("mjWARN_BADCTRL") && Contains("t = 0.007000 s") &&
                        Contains("pendulum.xml"));
    CHECK(w.data()->time == Approx(0.007));
  }
  SECTION("a NaN state is refused before MuJoCo 2.2.2 would silently reset it") {
    w.mutable_data()->qpos[0] = std::numeric_limits<double>::quiet_NaN();
    const std::string msg = message_of([&] { w.step(); });
    CHECK_THAT(msg, Contains("qpos[0]") && Contains("mjWARN_BADQPOS") && Contains("t = 0.007000 s"));
    CHECK(std::isnan(w.data()->qpos[0]));  // not reset
  }
  SECTION("a velocity that overflows the position in this step is reported at this step") {
    w.mutable_data()->qvel[0] = 9e9;  // below mjMAXVAL = 1e10: accepted, then qpos = 9e6 is fine...
    CHECK_NOTHROW(w.step());
    w.mutable_data()->qvel[0] = 1e13 / 1e3 * 1e3;  // ...but 1e13 is out of MuJoCo's range
    const std::string msg = message_of([&] { w.step(); });
    CHECK_THAT(msg, Contains("qvel[0]") && Contains("t = 0.008000 s"));
  }
  SECTION("a bad acceleration inside the step (mjWARN_BADQACC, auto-reset by MuJoCo)") {
    // An enormous motor command: qacc beyond mjMAXVAL, which mj_step checks between its stages.
    w.mutable_data()->ctrl[0] = 1e9;
    const std::string msg = message_of([&] { w.step(); });
    CHECK_THAT(msg, Contains("mjWARN_BADQACC") && Contains("t = 0.007000 s") && Contains("reset the state"));
  }
  // A failed World refuses to go on until reset, then works again.
  CHECK(w.failed());
  CHECK_THAT(message_of([&] { w.step(); }), Contains("reset()"));
  w.reset();
  CHECK_FALSE(w.failed());
  CHECK_NOTHROW(w.step(10));
  CHECK(w.time_ns() == 10'000'000);
}

TEST_CASE("An mju_error inside a step becomes an exception and the handlers are restored", "[sim][world]") {
  const auto error_before = _mjPRIVATE__get_tls_error_fn();
  const auto warning_before = _mjPRIVATE__get_tls_warning_fn();
  // An integrator id MuJoCo does not know: mj_step's dispatch calls mju_error("Invalid integrator").
  World w = World::from_xml(kPendulum, "pendulum.xml");
  w.step(4);
  w.mutable_model()->opt.integrator = 7;
  const std::string msg = message_of([&] { w.step(); });
  CHECK_THAT(msg, Contains("Invalid integrator") && Contains("pendulum.xml") && Contains("t = 0.004000 s"));
  CHECK(w.failed());
  CHECK(_mjPRIVATE__get_tls_error_fn() == error_before);
  CHECK(_mjPRIVATE__get_tls_warning_fn() == warning_before);
  // Other worlds are unaffected.
  World ok = World::from_xml(kPendulum, "pendulum.xml");
  CHECK_NOTHROW(ok.step(5));
}

TEST_CASE("World::id names the missing element and the model", "[sim][world]") {
  World w = World::from_xml(kPendulum, "pendulum.xml");
  CHECK(w.id(mjOBJ_JOINT, "hinge") >= 0);
  CHECK_THAT(message_of([&] { (void)w.id(mjOBJ_BODY, "nope"); }), Contains("nope") && Contains("pendulum.xml"));
}

TEST_CASE("Stepping is deterministic: reset, clone and a fresh load give bit-identical states", "[sim][world]") {
  World a = World::load(default_testbed_model_path());
  auto run = [](World& w) {
    // A sine command on the stage servo, 500 steps.
    for (int i = 0; i < 500; ++i) {
      w.mutable_data()->ctrl[0] = 0.2 * std::sin(2e-3 * i);
      w.step();
    }
    std::vector<double> s(w.data()->qpos, w.data()->qpos + w.model()->nq);
    s.insert(s.end(), w.data()->qvel, w.data()->qvel + w.model()->nv);
    return s;
  };
  const auto first = run(a);
  a.reset();
  const auto again = run(a);
  World b = World::load(default_testbed_model_path());
  const auto fresh = run(b);
  b.reset();
  World c = b.clone();
  const auto cloned = run(c);
  CHECK(first == again);
  CHECK(first == fresh);
  CHECK(first == cloned);
  CHECK(first[0] != 0.0);  // the stage did move
}

TEST_CASE("Moving a World keeps it usable", "[sim][world]") {
  World a = World::from_xml(kPendulum, "pendulum.xml");
  a.step(2);
  World b = std::move(a);
  CHECK(b.time_ns() == 2'000'000);
  CHECK_NOTHROW(b.step());
}

TEST_CASE("Worlds share one read-only model and keep their own data", "[sim][world]") {
  World a = World::from_xml(kPendulum, "pendulum.xml");
  a.step(3);
  World b = a.clone();
  World c(a.shared_model(), "pendulum.xml");
  // One model, three data.
  CHECK(b.model() == a.model());
  CHECK(c.model() == a.model());
  CHECK(b.data() != a.data());
  CHECK(b.time_ns() == a.time_ns());  // the clone copies the state
  CHECK(c.time_ns() == 0);            // a World on a model starts fresh
  b.step(2);
  CHECK(a.time_ns() == 3'000'000);    // stepping one leaves the others
  // Changing options copies the model first: the others keep the shared one, unchanged.
  const int flags_before = a.model()->opt.disableflags;
  c.mutable_model()->opt.disableflags |= mjDSBL_GRAVITY;
  CHECK(c.model() != a.model());
  CHECK(a.model()->opt.disableflags == flags_before);
  CHECK(b.model() == a.model());
  // A model that is this World's alone is written in place.
  const mjModel* own = c.model();
  CHECK(c.mutable_model() == own);
  CHECK_THROWS_AS(World(Model{}, "none.xml"), std::invalid_argument);
}
