#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include "bench/io/hdf5_recording.hpp"
#include "bench/io/recording_text.hpp"

namespace otsimu::recording {
namespace {

using detail::shortest;
using detail::trim;
using detail::valid_rate;

constexpr std::string_view kLayoutKeys = "gyro, accel, quat, pos, movement, rate, rate_hz";

[[noreturn]] void spec_error(std::string_view spec, const std::string& what) {
  throw std::invalid_argument("Hdf5Layout spec \"" + std::string(spec) + "\": " + what);
}

}  // namespace

// ---- Hdf5Layout -------------------------------------------------------------------------------

Hdf5Layout Hdf5Layout::broad() { return Hdf5Layout{}; }

Hdf5Layout Hdf5Layout::parse(std::string_view spec) {
  const std::string_view whole = trim(spec);
  if (whole == "broad") return broad();
  if (whole.empty()) spec_error(spec, "empty (give \"broad\" or key=value items; keys: " + std::string(kLayoutKeys) + ")");

  Hdf5Layout l;
  l.gyro.clear();
  l.accel.clear();
  l.quat.clear();
  l.pos.clear();
  l.movement.clear();
  l.rate.clear();
  std::vector<std::string> seen;
  std::size_t pos = 0;
  while (pos <= whole.size()) {
    const std::size_t comma = std::min(whole.find(',', pos), whole.size());
    const std::string_view item = trim(whole.substr(pos, comma - pos));
    pos = comma + 1;
    if (item.empty()) spec_error(spec, "empty item");
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      if (whole.find(',') == std::string_view::npos && whole.find(':') == std::string_view::npos) {
        spec_error(spec, "unknown preset \"" + std::string(item) + "\" (the preset is broad)");
      }
      spec_error(spec, "item \"" + std::string(item) + "\" is not key=value");
    }
    const std::string key(trim(item.substr(0, eq)));
    std::string_view rest = trim(item.substr(eq + 1));
    std::string_view option;
    bool has_option = false;
    if (const std::size_t colon = rest.find(':'); colon != std::string_view::npos) {
      has_option = true;
      option = trim(rest.substr(colon + 1));
      rest = trim(rest.substr(0, colon));
    }
    const std::string value(rest);
    if (key.empty()) spec_error(spec, "item \"" + std::string(item) + "\" has no key");
    static constexpr std::array<std::string_view, 7> kKeyList{"gyro", "accel", "quat", "pos", "movement", "rate",
                                                              "rate_hz"};
    if (std::find(kKeyList.begin(), kKeyList.end(), key) == kKeyList.end()) {
      spec_error(spec, "unknown key \"" + key + "\" (known: " + std::string(kLayoutKeys) + ")");
    }
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) spec_error(spec, "key \"" + key + "\" given twice");
    seen.push_back(key);
    if (value.empty()) spec_error(spec, "key \"" + key + "\" has an empty value");
    if (value.find('=') != std::string::npos) {
      spec_error(spec, "\"" + value + "\" (key " + key + "): names may not contain ',', '=' or ':'");
    }
    if (has_option && key != "quat") {
      spec_error(spec, "key \"" + key + "\" takes no ':' option, got \":" + std::string(option) + "\"");
    }
    if (key == "quat") {
      l.quat = value;
      if (!has_option || option == "wxyz") {
        l.quat_wxyz = true;
      } else if (option == "xyzw") {
        l.quat_wxyz = false;
      } else {
        spec_error(spec, "unknown option \":" + std::string(option) + "\" for quat (allowed: wxyz, xyzw)");
      }
    } else if (key == "gyro") {
      l.gyro = value;
    } else if (key == "accel") {
      l.accel = value;
    } else if (key == "pos") {
      l.pos = value;
    } else if (key == "movement") {
      l.movement = value;
    } else if (key == "rate") {
      l.rate = value;
    } else {  // rate_hz
      double hz = 0;
      const auto res = std::from_chars(value.data(), value.data() + value.size(), hz);
      if (res.ec != std::errc() || res.ptr != value.data() + value.size() || !valid_rate(hz)) {
        spec_error(spec, "rate_hz \"" + value + "\" is not a rate in (0, 1e9] Hz");
      }
      l.rate_hz = hz;
    }
    if (comma >= whole.size()) break;
  }
  for (const std::string_view required : {"gyro", "accel", "quat"}) {
    if (std::find(seen.begin(), seen.end(), required) == seen.end()) {
      spec_error(spec, "needs key \"" + std::string(required) + "\" (required: gyro, accel, quat)");
    }
  }
  return l;
}

std::string Hdf5Layout::to_spec() const {
  std::string s = "gyro=" + gyro + ",accel=" + accel + ",quat=" + quat + (quat_wxyz ? "" : ":xyzw");
  if (!pos.empty()) s += ",pos=" + pos;
  if (!movement.empty()) s += ",movement=" + movement;
  if (!rate.empty()) s += ",rate=" + rate;
  if (rate_hz != 0.0) s += ",rate_hz=" + shortest(rate_hz);
  return s;
}

}  // namespace otsimu::recording
