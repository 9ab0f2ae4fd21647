// Uses the installed simulator: the installed testbed model, one second of the stage at rest
// through the truth recorder. Exit 0 when the IMU on the OTS reads g0.
#include <cmath>
#include <cstdio>

#include "sim/testbed.hpp"
#include "sim/truth_recorder.hpp"

int main() {
  using namespace otsimu;
  sim::World world = sim::World::load(sim::default_testbed_model_path());
  sim::Testbed testbed(world);
  sim::TruthRecordOptions o;
  o.duration_ns = kNsPerS;
  const TruthTrajectory truth = sim::record_truth(testbed, sim::StageTrajectory(), o);
  const double g = truth.samples.back().f_I1_I1.norm();
  std::printf("model %s: %zu truth samples, |f_I1| = %.6f m/s^2\n", sim::default_testbed_model_path().c_str(),
              truth.samples.size(), g);
  return truth.samples.size() == 1001 && std::abs(g - kStandardGravity) < 1e-9 ? 0 : 1;
}
