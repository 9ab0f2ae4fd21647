// The HDF5 recording reader (bench/io/hdf5_recording.hpp: read_hdf5_recording) behind its layout
// spec (Hdf5Layout::parse). The input does not reach libhdf5's own file parser (a library this
// project does not fuzz): it describes a file -- which of the BROAD datasets exist, their type
// class, rank, shape and values (NaN, infinities, huge and denormal numbers among them), the rate
// attribute -- that the harness writes with the HDF5 C API and then reads. Documented errors:
// std::invalid_argument (layout, rate_hz) and recording::RecordingError (the file).
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/io/hdf5_recording.hpp"
#include "fuzz/recording_checks.hpp"

namespace {

double value(FuzzedDataProvider& in) {
  constexpr double kSpecial[] = {0.0, -0.0, 1.0, -1.0, 0.5, 9.81, std::numeric_limits<double>::quiet_NaN(),
                                 std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                                 1e300, -1e300, std::numeric_limits<double>::denorm_min(), 1e-9, 285.714};
  if (in.ConsumeBool()) return kSpecial[in.ConsumeIntegralInRange<std::size_t>(0, std::size(kSpecial) - 1)];
  return in.ConsumeFloatingPoint<double>();
}

hid_t file_type(int kind) {
  switch (kind) {
    case 0: return H5Tcopy(H5T_IEEE_F64LE);
    case 1: return H5Tcopy(H5T_IEEE_F32BE);
    case 2: return H5Tcopy(H5T_STD_I32LE);
    case 3: return H5Tcopy(H5T_STD_U8LE);
    case 4: return H5Tcopy(H5T_STD_I64BE);
    case 5: {
      const hid_t e = H5Tenum_create(H5T_NATIVE_UCHAR);
      unsigned char v0 = 0, v1 = 1;
      H5Tenum_insert(e, "FALSE", &v0);
      H5Tenum_insert(e, "TRUE", &v1);
      return e;
    }
    default: {
      const hid_t s = H5Tcopy(H5T_C_S1);
      H5Tset_size(s, 8);
      return s;
    }
  }
}

// One dataset (or attribute when `attr_of` >= 0) named `name`, shaped and typed by the input.
void write_object(FuzzedDataProvider& in, hid_t where, const char* name, bool attribute) {
  const int kind = in.ConsumeIntegralInRange<int>(0, 6);
  const int rank = in.ConsumeIntegralInRange<int>(0, 3);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  hsize_t n = 1;
  for (hsize_t& d : dims) {
    d = in.ConsumeIntegralInRange<hsize_t>(0, 200);
    n *= d;
  }
  if (n > 2000) return;
  const hid_t space = rank == 0 ? H5Screate(in.ConsumeBool() ? H5S_SCALAR : H5S_NULL)
                                : H5Screate_simple(rank, dims.data(), nullptr);
  const hid_t type = file_type(kind);
  hid_t obj = -1;
  if (attribute) {
    obj = H5Acreate2(where, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  } else {
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (rank > 0 && n > 0 && in.ConsumeBool()) {  // chunked and compressed
      std::vector<hsize_t> chunk(dims);
      for (hsize_t& c : chunk) c = std::max<hsize_t>(1, c / 2);
      H5Pset_chunk(dcpl, rank, chunk.data());
      H5Pset_deflate(dcpl, 1);
    }
    obj = H5Dcreate2(where, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
  }
  if (obj >= 0 && kind != 6 && H5Sget_simple_extent_type(space) != H5S_NULL) {
    const hsize_t count = rank == 0 ? 1 : n;
    std::vector<double> v(count);
    for (double& x : v) x = value(in);
    if (kind == 5) {
      std::vector<unsigned char> b(count);
      for (std::size_t i = 0; i < count; ++i) b[i] = v[i] != 0.0;
      if (attribute) H5Awrite(obj, type, b.data());
      else H5Dwrite(obj, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, b.data());
    } else {
      // Values that do not fit an integer type are clipped by the conversion (H5T default).
      if (attribute) H5Awrite(obj, H5T_NATIVE_DOUBLE, v.data());
      else H5Dwrite(obj, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    }
  }
  if (obj >= 0) (attribute ? H5Aclose(obj) : H5Dclose(obj));
  H5Tclose(type);
  H5Sclose(space);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  // No HDF5 error stack printing; and roomier HDF5 free lists: by default a regular block above
  // 64 KiB (each open file's metadata cache, ~1 MB, zeroed) goes back to the system on close, and
  // under ASan every such allocation is a fresh mapping, page-faulted in and zeroed: 60 % of the
  // harness's time. Kept (4 MiB per list, 16 MiB in all; the other lists at HDF5's defaults), they
  // leave the time to the reader, and memory stays bounded across executions.
  static const bool setup = [] {
    if (H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) < 0) fuzz::finding("harness: cannot silence HDF5's errors");
    if (H5set_free_list_limits(16 << 20, 4 << 20, 4 << 20, 256 << 10, 16 << 20, 1 << 20) < 0)
      fuzz::finding("harness: cannot set HDF5's free-list limits");
    return true;
  }();
  (void)setup;
  static const std::filesystem::path file = fuzz::scratch_dir("hdf5_recording") / "trial.h5";
  FuzzedDataProvider in(data, size);

  recording::Hdf5Layout layout;
  const bool own_layout = in.ConsumeBool();
  if (own_layout) {
    try {
      layout = recording::Hdf5Layout::parse(in.ConsumeRandomLengthString(200));
    } catch (const std::invalid_argument&) {
      return 0;
    }
  }
  const hid_t f = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) fuzz::finding("harness: cannot create the HDF5 file");
  const char* names[] = {"imu_gyr", "imu_acc", "opt_quat", "opt_pos", "movement"};
  for (const char* name : names)
    if (in.ConsumeBool()) write_object(in, f, name, false);
  if (in.ConsumeBool()) write_object(in, f, "sampling_rate", true);
  if (in.ConsumeBool() && H5Lexists(f, "imu_gyr", H5P_DEFAULT) > 0) {
    const hid_t g = H5Dopen2(f, "imu_gyr", H5P_DEFAULT);
    if (g >= 0) {
      write_object(in, g, "sampling_rate", true);
      H5Dclose(g);
    }
  }
  H5Fclose(f);

  try {
    const recording::Hdf5Recording r = recording::read_hdf5_recording(file, layout);
    fuzz::check_imu(r.imu);
    fuzz::check_ots(r.ots);
    if (!(r.rate_hz > 0) || !std::isfinite(r.rate_hz)) fuzz::finding("a rate that is not a positive number");
    if (r.movement.size() != r.movement_t_ns.size()) fuzz::finding("movement flags and times of different lengths");
    for (std::uint8_t m : r.movement)
      if (m > 1) fuzz::finding("a movement flag other than 0 or 1");
  } catch (const std::invalid_argument&) {
  } catch (const recording::RecordingError&) {
  }
  return 0;
}
