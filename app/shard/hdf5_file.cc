#include "app/shard/hdf5_file.h"

#include <fmt/format.h>

#include <algorithm>

#include "lib/errors.h"

namespace boundcheck::shard {

namespace {

// Rows per chunk of a 2-D dataset (a chunk is one column of this many trials,
// 128 KiB of doubles).
constexpr std::int64_t kChunkRows = 16384;

// HDF5 prints its error stack to stderr by default; we throw instead.
void Quiet() {
  static const bool once = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
}

hid_t Check(hid_t id, const std::string& what) {
  if (id < 0) throw InputError(what);
  return id;
}

void CheckStatus(herr_t status, const std::string& what) {
  if (status < 0) throw InputError(what);
}

H5Id StringType() {
  H5Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

H5Id OpenAttribute(const H5Group& g, const std::string& name) {
  return H5Id(Check(H5Aopen(g.id(), name.c_str(), H5P_DEFAULT),
                    fmt::format("no attribute '{}' on {}", name, g.where())));
}

template <typename T>
void SetScalar(const H5Group& g, const std::string& name, hid_t type, T value) {
  if (H5Aexists(g.id(), name.c_str()) > 0) H5Adelete(g.id(), name.c_str());
  H5Id space(H5Screate(H5S_SCALAR));
  H5Id attr(Check(H5Acreate2(g.id(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                  fmt::format("cannot write attribute '{}' of {}", name, g.where())));
  CheckStatus(H5Awrite(attr.get(), type, &value),
              fmt::format("cannot write attribute '{}' of {}", name, g.where()));
}

template <typename T>
T GetScalar(const H5Group& g, const std::string& name, hid_t type) {
  H5Id attr = OpenAttribute(g, name);
  H5Id space(H5Aget_space(attr.get()));
  if (H5Sget_simple_extent_npoints(space.get()) != 1) {
    throw InputError(fmt::format("attribute '{}' of {} is not a scalar", name, g.where()));
  }
  T value{};
  CheckStatus(H5Aread(attr.get(), type, &value),
              fmt::format("attribute '{}' of {} is not a number", name, g.where()));
  return value;
}

template <typename T>
void Write1d(const H5Group& g, const std::string& name, hid_t type, std::span<const T> values) {
  const hsize_t dims[1] = {values.size()};
  H5Id space(H5Screate_simple(1, dims, nullptr));
  H5Id set(Check(
      H5Dcreate2(g.id(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      fmt::format("cannot create dataset '{}' in {}", name, g.where())));
  if (!values.empty()) {
    CheckStatus(H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
                fmt::format("cannot write dataset '{}' in {}", name, g.where()));
  }
}

template <typename T>
std::vector<T> Read1d(const H5Group& g, const std::string& name, hid_t type) {
  H5Id set(Check(H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT),
                 fmt::format("no dataset '{}' in {}", name, g.where())));
  H5Id space(H5Dget_space(set.get()));
  if (H5Sget_simple_extent_ndims(space.get()) != 1) {
    throw InputError(fmt::format("dataset '{}' in {} is not 1-D", name, g.where()));
  }
  std::vector<T> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
  if (!out.empty()) {
    CheckStatus(H5Dread(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
                fmt::format("cannot read dataset '{}' in {}", name, g.where()));
  }
  return out;
}

}  // namespace

H5Id& H5Id::operator=(H5Id&& other) noexcept {
  if (this != &other) {
    Reset();
    id_ = other.id_;
    other.id_ = -1;
  }
  return *this;
}

void H5Id::Reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE:
      H5Fclose(id_);
      break;
    case H5I_GROUP:
      H5Gclose(id_);
      break;
    case H5I_DATASET:
      H5Dclose(id_);
      break;
    case H5I_DATASPACE:
      H5Sclose(id_);
      break;
    case H5I_ATTR:
      H5Aclose(id_);
      break;
    case H5I_DATATYPE:
      H5Tclose(id_);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id_);
      break;
    default:
      break;
  }
  id_ = -1;
}

// ---- H5Group ----

H5Group H5Group::CreateGroup(const std::string& name) const {
  const std::string where = where_ + (where_.ends_with('/') ? "" : "/") + name;
  return H5Group(H5Id(Check(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                            "cannot create group " + where)),
                 where);
}

H5Group H5Group::OpenGroup(const std::string& name) const {
  const std::string where = where_ + (where_.ends_with('/') ? "" : "/") + name;
  return H5Group(H5Id(Check(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), "no group " + where)),
                 where);
}

bool H5Group::Has(const std::string& name) const {
  return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0;
}

void H5Group::SetString(const std::string& name, const std::string& value) const {
  H5Id type = StringType();
  SetScalar(*this, name, type.get(), value.c_str());
}
void H5Group::SetInt(const std::string& name, std::int64_t value) const {
  SetScalar(*this, name, H5T_NATIVE_INT64, value);
}
void H5Group::SetUint(const std::string& name, std::uint64_t value) const {
  SetScalar(*this, name, H5T_NATIVE_UINT64, value);
}
void H5Group::SetDouble(const std::string& name, double value) const {
  SetScalar(*this, name, H5T_NATIVE_DOUBLE, value);
}

void H5Group::SetInts(const std::string& name, std::span<const std::int64_t> values) const {
  if (H5Aexists(id(), name.c_str()) > 0) H5Adelete(id(), name.c_str());
  const hsize_t dims[1] = {values.size()};
  H5Id space(values.empty() ? H5Screate(H5S_NULL) : H5Screate_simple(1, dims, nullptr));
  H5Id attr(
      Check(H5Acreate2(id(), name.c_str(), H5T_NATIVE_INT64, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            fmt::format("cannot write attribute '{}' of {}", name, where_)));
  if (!values.empty()) {
    CheckStatus(H5Awrite(attr.get(), H5T_NATIVE_INT64, values.data()),
                fmt::format("cannot write attribute '{}' of {}", name, where_));
  }
}

bool H5Group::HasAttribute(const std::string& name) const {
  return H5Aexists(id(), name.c_str()) > 0;
}

std::string H5Group::GetString(const std::string& name) const {
  H5Id attr = OpenAttribute(*this, name);
  H5Id file_type(H5Aget_type(attr.get()));
  if (H5Tget_class(file_type.get()) != H5T_STRING || H5Tis_variable_str(file_type.get()) <= 0) {
    throw InputError(fmt::format("attribute '{}' of {} is not a string", name, where_));
  }
  H5Id type = StringType();
  char* buffer = nullptr;
  CheckStatus(H5Aread(attr.get(), type.get(), &buffer),
              fmt::format("cannot read attribute '{}' of {}", name, where_));
  std::string value = buffer != nullptr ? buffer : "";
  H5free_memory(buffer);
  return value;
}

std::int64_t H5Group::GetInt(const std::string& name) const {
  return GetScalar<std::int64_t>(*this, name, H5T_NATIVE_INT64);
}
std::uint64_t H5Group::GetUint(const std::string& name) const {
  return GetScalar<std::uint64_t>(*this, name, H5T_NATIVE_UINT64);
}
double H5Group::GetDouble(const std::string& name) const {
  return GetScalar<double>(*this, name, H5T_NATIVE_DOUBLE);
}

std::vector<std::int64_t> H5Group::GetInts(const std::string& name) const {
  H5Id attr = OpenAttribute(*this, name);
  H5Id space(H5Aget_space(attr.get()));
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  std::vector<std::int64_t> out(static_cast<std::size_t>(std::max<hssize_t>(0, count)));
  if (!out.empty()) {
    CheckStatus(H5Aread(attr.get(), H5T_NATIVE_INT64, out.data()),
                fmt::format("cannot read attribute '{}' of {}", name, where_));
  }
  return out;
}

void H5Group::WriteDoubles(const std::string& name, std::span<const double> values) const {
  Write1d(*this, name, H5T_NATIVE_DOUBLE, values);
}
void H5Group::WriteInts(const std::string& name, std::span<const std::int64_t> values) const {
  Write1d(*this, name, H5T_NATIVE_INT64, values);
}
std::vector<double> H5Group::ReadDoubles(const std::string& name) const {
  return Read1d<double>(*this, name, H5T_NATIVE_DOUBLE);
}
std::vector<std::int64_t> H5Group::ReadInts(const std::string& name) const {
  return Read1d<std::int64_t>(*this, name, H5T_NATIVE_INT64);
}

// ---- H5Matrix ----

H5Matrix H5Matrix::Create(const H5Group& group, const std::string& name, std::int64_t rows,
                          std::int64_t cols, Type type, bool one_d) {
  const std::string where = fmt::format("dataset '{}' in {}", name, group.where());
  if (one_d) cols = 1;
  const int rank = one_d ? 1 : 2;
  const hsize_t dims[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  H5Id space(H5Screate_simple(rank, dims, nullptr));
  H5Id props(H5Pcreate(H5P_DATASET_CREATE));
  if (rows > 0 && cols > 0) {
    const hsize_t chunk[2] = {static_cast<hsize_t>(std::min(rows, kChunkRows)), 1};
    H5Pset_chunk(props.get(), rank, chunk);
  }
  H5Pset_fill_time(props.get(), H5D_FILL_TIME_NEVER);
  const hid_t file_type = type == Type::kDouble ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
  H5Id set(Check(H5Dcreate2(group.id(), name.c_str(), file_type, space.get(), H5P_DEFAULT,
                            props.get(), H5P_DEFAULT),
                 "cannot create " + where));
  return H5Matrix(std::move(set), where, rows, cols, one_d);
}

H5Matrix H5Matrix::Open(const H5Group& group, const std::string& name) {
  const std::string where = fmt::format("dataset '{}' in {}", name, group.where());
  H5Id set(Check(H5Dopen2(group.id(), name.c_str(), H5P_DEFAULT), "no " + where));
  H5Id space(H5Dget_space(set.get()));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1 && rank != 2) throw InputError(where + " is not 1-D or 2-D");
  hsize_t dims[2] = {0, 1};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  return H5Matrix(std::move(set), where, static_cast<std::int64_t>(dims[0]),
                  static_cast<std::int64_t>(dims[1]), rank == 1);
}

void H5Matrix::Transfer(bool write, hid_t mem_type, std::int64_t col, std::int64_t row,
                        std::int64_t count, void* data) const {
  if (col < 0 || col >= cols_ || row < 0 || count < 0 || row + count > rows_) {
    throw InputError(fmt::format("{}: column {} rows [{}, {}) outside {} x {}", where_, col, row,
                                 row + count, rows_, cols_));
  }
  if (count == 0) return;
  const int rank = one_d_ ? 1 : 2;
  H5Id file_space(H5Dget_space(id_.get()));
  const hsize_t start[2] = {static_cast<hsize_t>(row), static_cast<hsize_t>(col)};
  const hsize_t size[2] = {static_cast<hsize_t>(count), 1};
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, size, nullptr);
  H5Id mem_space(H5Screate_simple(rank, size, nullptr));
  const herr_t status =
      write ? H5Dwrite(id_.get(), mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data)
            : H5Dread(id_.get(), mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data);
  CheckStatus(status, (write ? "cannot write " : "cannot read ") + where_);
}

void H5Matrix::WriteColumn(std::int64_t col, std::int64_t row,
                           std::span<const double> values) const {
  Transfer(true, H5T_NATIVE_DOUBLE, col, row, static_cast<std::int64_t>(values.size()),
           const_cast<double*>(values.data()));
}
void H5Matrix::WriteColumn(std::int64_t col, std::int64_t row,
                           std::span<const std::int64_t> values) const {
  Transfer(true, H5T_NATIVE_INT64, col, row, static_cast<std::int64_t>(values.size()),
           const_cast<std::int64_t*>(values.data()));
}
std::vector<double> H5Matrix::ReadColumn(std::int64_t col, std::int64_t row,
                                         std::int64_t count) const {
  std::vector<double> out(static_cast<std::size_t>(std::max<std::int64_t>(0, count)));
  Transfer(false, H5T_NATIVE_DOUBLE, col, row, count, out.data());
  return out;
}
std::vector<std::int64_t> H5Matrix::ReadIntColumn(std::int64_t col, std::int64_t row,
                                                  std::int64_t count) const {
  std::vector<std::int64_t> out(static_cast<std::size_t>(std::max<std::int64_t>(0, count)));
  Transfer(false, H5T_NATIVE_INT64, col, row, count, out.data());
  return out;
}

// ---- H5File ----

H5File H5File::Create(const std::string& path) {
  Quiet();
  return H5File(H5Id(Check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                           "cannot create HDF5 file " + path)),
                path);
}

H5File H5File::OpenReadOnly(const std::string& path) {
  Quiet();
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    throw InputError(path + " is not a readable HDF5 file");
  }
  return H5File(H5Id(Check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT),
                           "cannot open HDF5 file " + path)),
                path);
}

H5File H5File::CreateInMemory(const std::string& name) {
  Quiet();
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fapl_core(fapl.get(), 1 << 20, 0);
  return H5File(H5Id(Check(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()),
                           "cannot create in-memory HDF5 file " + name)),
                name);
}

H5File H5File::OpenImage(std::span<const char> image, const std::string& name) {
  Quiet();
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fapl_core(fapl.get(), 1 << 20, 0);
  CheckStatus(H5Pset_file_image(fapl.get(), const_cast<char*>(image.data()), image.size()),
              "cannot use the file image " + name);
  return H5File(H5Id(Check(H5Fopen(name.c_str(), H5F_ACC_RDONLY, fapl.get()),
                           "not an HDF5 file image: " + name)),
                name);
}

H5Group H5File::Root() const {
  return H5Group(H5Id(Check(H5Gopen2(id_.get(), "/", H5P_DEFAULT), "no root group in " + name_)),
                 name_ + ":/");
}

std::vector<char> H5File::Image() const {
  H5Fflush(id_.get(), H5F_SCOPE_GLOBAL);
  const ssize_t size = H5Fget_file_image(id_.get(), nullptr, 0);
  if (size < 0) throw InputError("cannot take the image of " + name_);
  std::vector<char> out(static_cast<std::size_t>(size));
  if (H5Fget_file_image(id_.get(), out.data(), out.size()) != size) {
    throw InputError("cannot take the image of " + name_);
  }
  return out;
}

}  // namespace boundcheck::shard
