#include "bench/report/regression_check.hpp"

#include <cmath>
#include <stdexcept>

namespace otsimu::bench {

// Every figure of `current` that the baseline also has and that got worse than allowed, or that
// is not a number (NaN, written as null) where the baseline has one: a NaN never passes.
// Lower is better for all figures checked. `compared` counts the figures compared.
std::vector<CheckFailure> check_against(const Json& current, const Json& baseline, double tolerance,
                                        std::size_t& compared) {
  std::vector<CheckFailure> fails;
  compared = 0;
  const Json* cs = json_find(current, "scenarios");
  const Json* bs = json_find(baseline, "scenarios");
  if (!cs || !bs || !bs->is_array()) throw std::invalid_argument("--check: the baseline has no \"scenarios\" (not a summary.json?)");
  for (const Json& sc : *cs) {
    const Json* sb = nullptr;
    for (const Json& b : *bs)
      if (b.is_object() && json_find(b, "name") && b.at("name") == sc.at("name")) sb = &b;
    if (!sb) continue;
    const Json& cv = sc.at("variants");
    const Json* bvp = json_find(*sb, "variants");
    if (!bvp || !bvp->is_array()) continue;
    const Json& bv = *bvp;
    for (std::size_t i = 0; i < cv.size() && i < bv.size(); ++i) {
      const std::string where = sc.at("name").get<std::string>() + " / " + cv[i].at("label").get<std::string>();
      auto compare = [&](const std::string& what, const Json* a, const Json* b) {
        if (!b || !b->is_number() || !std::isfinite(b->get<double>())) return;
        ++compared;
        const double allowed = b->get<double>() * (1.0 + tolerance) + 1e-12;
        const double value = a && a->is_number() ? a->get<double>() : std::nan("");
        if (!(value <= allowed)) fails.push_back({where, what, value, b->get<double>(), allowed});
      };
      if (!bv[i].is_object()) continue;
      if (const Json* cf = json_find(cv[i], "filters")) {
        const Json* bf = json_find(bv[i], "filters");
        if (!bf || !bf->is_object()) continue;
        for (const auto& [name, f] : cf->items()) {
          const Json* g = json_find(*bf, name);
          if (!g || !g->is_object()) continue;
          const auto field = [](const Json& j, const char* block, const char* m) -> const Json* {
            const Json* b = json_find(j, block);
            return b && b->is_object() ? json_find(*b, m) : nullptr;
          };
          for (const char* m : {"mean", "p95"})
            compare(name + ".divergence_rate_deg_s." + m, field(f, "divergence_rate_deg_s", m),
                    field(*g, "divergence_rate_deg_s", m));
          compare(name + ".tip_error_mm.mean", field(f, "tip_error_mm", "mean"), field(*g, "tip_error_mm", "mean"));
        }
      }
      if (const Json* t2 = json_find(cv[i], "table2")) {
        const Json* b2 = json_find(bv[i], "table2");
        if (!b2 || !b2->is_object()) continue;
        for (const char* imu : {"imu1", "imu2"}) {
          const Json* ci = json_find(*t2, imu);
          const Json* bi = json_find(*b2, imu);
          if (bi && bi->is_object())
            compare(std::string("table2.") + imu + ".rms_after_g0", ci ? json_find(*ci, "rms_after_g0") : nullptr,
                    json_find(*bi, "rms_after_g0"));
        }
      }
    }
  }
  return fails;
}

// The baseline checked before anything runs: a summary.json with scenarios, at least one of
// them among the scenarios of this run (else the check would compare nothing and pass).
void check_baseline_usable(const Json& baseline, const std::string& file,
                           const std::vector<std::string>& scenario_names) {
  const Json* bs = json_find(baseline, "scenarios");
  if (!baseline.is_object() || !bs || !bs->is_array())
    throw std::invalid_argument(file + ": --check: the baseline has no \"scenarios\" (not a summary.json?)");
  std::string names;
  for (const std::string& name : scenario_names) {
    for (const Json& b : *bs) {
      const Json* n = b.is_object() ? json_find(b, "name") : nullptr;
      if (n && n->is_string() && n->get<std::string>() == name) return;
    }
    names += (names.empty() ? "" : ", ") + name;
  }
  throw std::invalid_argument(file + ": --check: the baseline has none of this run's scenarios (" + names +
                              "): nothing to compare");
}

std::vector<std::string> nan_figures(const Json& summary) {
  std::vector<std::string> out;
  const Json* scenarios = json_find(summary, "scenarios");
  if (!scenarios || !scenarios->is_array()) return out;
  for (const Json& sc : *scenarios) {
    const Json* variants = json_find(sc, "variants");
    if (!variants || !variants->is_array()) continue;
    for (const Json& v : *variants) {
      const Json* filters = json_find(v, "filters");
      if (!filters || !filters->is_object()) continue;
      const Json* label = json_find(v, "label");
      const std::string where = sc.at("name").get<std::string>() + " / " + (label && label->is_string() ? label->get<std::string>() : "");
      for (const auto& [name, f] : filters->items()) {
        for (const auto& [block, m] : {std::pair{"divergence_rate_deg_s", "mean"}, std::pair{"divergence_rate_deg_s", "p95"},
                                       std::pair{"tip_error_mm", "mean"}}) {
          const Json* b = json_find(f, block);
          const Json* x = b && b->is_object() ? json_find(*b, m) : nullptr;
          if (!x || !x->is_number() || !std::isfinite(x->get<double>()))
            out.push_back(where + ": " + name + "." + block + "." + m);
        }
      }
    }
  }
  return out;
}

}  // namespace otsimu::bench
