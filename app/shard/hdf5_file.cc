#include "app/shard/hdf5_file.h"

#include <H5PLpublic.h>
#include <fmt/format.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <type_traits>

#include "lib/errors.h"
#include "lib/plant_file.h"  // PrintableText

namespace boundcheck::shard {

namespace {

// Rows per chunk of a 2-D dataset (a chunk is one column of this many trials,
// 128 KiB of doubles).
constexpr std::int64_t kChunkRows = 16384;

// HDF5 prints its error stack to stderr by default; we throw instead. No
// filter plugin is ever loaded (a file names its filters; we write none).
void Quiet() {
  static const bool once = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    H5PLset_loading_state(0);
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

// "a string", "an integer", ... of an HDF5 type (for messages).
std::string ClassText(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "floating-point number";
    case H5T_STRING:
      return H5Tis_variable_str(type) > 0 ? "variable-length string" : "fixed-length string";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ARRAY:
      return "array type";
    case H5T_VLEN:
      return "variable-length sequence";
    case H5T_ENUM:
      return "enum";
    case H5T_REFERENCE:
      return "reference";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_BITFIELD:
      return "bitfield";
    default:
      return "unknown type";
  }
}

// "a scalar", "a 1-D array of 3", "a 2-D array of 10 x 2", "empty" (for messages).
std::string ShapeText(hid_t space) {
  const H5S_class_t c = H5Sget_simple_extent_type(space);
  if (c == H5S_SCALAR) return "a scalar";
  if (c == H5S_NULL) return "empty";
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0 || rank > H5S_MAX_RANK) return "of unknown shape";
  hsize_t dims[H5S_MAX_RANK] = {};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  std::string s = fmt::format("a {}-D array of ", rank);
  for (int i = 0; i < rank; ++i) s += (i ? " x " : "") + std::to_string(dims[i]);
  return s;
}

std::string Describe(hid_t type, hid_t space) {
  return fmt::format("{} of {}", ShapeText(space), ClassText(type));
}

// The number of elements of a simple or scalar space (0 for a null space), or
// -1 when it does not fit in int64.
std::int64_t ElementCount(hid_t space) {
  const H5S_class_t c = H5Sget_simple_extent_type(space);
  if (c == H5S_SCALAR) return 1;
  if (c == H5S_NULL) return 0;
  if (c != H5S_SIMPLE) return -1;
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0 || rank > H5S_MAX_RANK) return -1;
  hsize_t dims[H5S_MAX_RANK] = {};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  std::int64_t n = 1;
  for (int i = 0; i < rank; ++i) {
    if (dims[i] > static_cast<hsize_t>(std::numeric_limits<std::int64_t>::max()) ||
        __builtin_mul_overflow(n, static_cast<std::int64_t>(dims[i]), &n)) {
      return -1;
    }
  }
  return n;
}

// A scalar space, or a simple one of exactly one element.
bool IsOneValue(hid_t space) {
  const H5S_class_t c = H5Sget_simple_extent_type(space);
  if (c == H5S_SCALAR) return true;
  return c == H5S_SIMPLE && H5Sget_simple_extent_ndims(space) <= 1 && ElementCount(space) == 1;
}

[[noreturn]] void Refuse(const std::string& what, const std::string& found,
                         const std::string& rule) {
  throw InputError(fmt::format("{} is {}, but must be {}", what, found, rule));
}

// Link names are only followed when they are hard links in this group.
void RequireHardLink(const H5Group& g, const std::string& name, const std::string& what) {
  if (name.empty() || name.find('/') != std::string::npos || name == ".") {
    throw InputError(fmt::format("{}: '{}' is not a link name", g.where(), name));
  }
  if (H5Lexists(g.id(), name.c_str(), H5P_DEFAULT) <= 0) {
    throw InputError(fmt::format("no {} '{}' in {}", what, name, g.where()));
  }
  H5L_info_t info{};
  CheckStatus(H5Lget_info(g.id(), name.c_str(), &info, H5P_DEFAULT),
              fmt::format("cannot read the link '{}' in {}", name, g.where()));
  if (info.type != H5L_TYPE_HARD) {
    Refuse(fmt::format("{}: link '{}'", g.where(), name),
           info.type == H5L_TYPE_SOFT       ? "a soft link"
           : info.type == H5L_TYPE_EXTERNAL ? "an external link (to another file)"
                                            : "a user-defined link",
           fmt::format("the {} itself (links are never followed)", what));
  }
}

struct OpenedAttribute {
  H5Id attr, type, space;
  std::string what;  // "attribute 'seed' of FILE:/parts/0"
};

OpenedAttribute OpenAttribute(const H5Group& g, const std::string& name) {
  OpenedAttribute a;
  a.what = fmt::format("attribute '{}' of {}", name, g.where());
  if (H5Aexists(g.id(), name.c_str()) <= 0) throw InputError("no " + a.what);
  a.attr = H5Id(Check(H5Aopen(g.id(), name.c_str(), H5P_DEFAULT), "cannot open " + a.what));
  a.type = H5Id(Check(H5Aget_type(a.attr.get()), "cannot read the type of " + a.what));
  a.space = H5Id(Check(H5Aget_space(a.attr.get()), "cannot read the shape of " + a.what));
  return a;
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

// One integer of an attribute of integer type, as int64 (signed types and
// unsigned ones up to 2^63 - 1) or as uint64 (unsigned types and signed ones
// >= 0): no silent clipping of a value that does not fit.
template <typename T>
T GetInteger(const H5Group& g, const std::string& name) {
  const OpenedAttribute a = OpenAttribute(g, name);
  const char* rule = std::is_signed_v<T> ? "a scalar integer" : "a scalar integer >= 0";
  if (H5Tget_class(a.type.get()) != H5T_INTEGER || H5Tget_size(a.type.get()) > 8 ||
      !IsOneValue(a.space.get())) {
    Refuse(a.what, Describe(a.type.get(), a.space.get()), rule);
  }
  const bool file_signed = H5Tget_sign(a.type.get()) != H5T_SGN_NONE;
  if (file_signed) {
    std::int64_t v = 0;
    CheckStatus(H5Aread(a.attr.get(), H5T_NATIVE_INT64, &v), "cannot read " + a.what);
    if constexpr (!std::is_signed_v<T>) {
      if (v < 0) Refuse(a.what, std::to_string(v), rule);
    }
    return static_cast<T>(v);
  }
  std::uint64_t v = 0;
  CheckStatus(H5Aread(a.attr.get(), H5T_NATIVE_UINT64, &v), "cannot read " + a.what);
  if constexpr (std::is_signed_v<T>) {
    if (v > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      Refuse(a.what, std::to_string(v), "an integer below 2^63");
    }
  }
  return static_cast<T>(v);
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

// An open dataset checked for reading: hard link, numbers of the class asked
// for, rank 1 or 2 (or 1 only), and every byte of it held by the file.
struct OpenedDataset {
  H5Id set;
  std::int64_t rows = 0, cols = 1;
  int rank = 1;
};

// That the file holds all of the dataset's data: contiguous storage of its
// full size, or every chunk written; no filter, no external or virtual storage.
void RequireStored(hid_t set, hid_t space, hid_t type, const std::string& what) {
  H5Id dcpl(Check(H5Dget_create_plist(set), "cannot read the layout of " + what));
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  const std::int64_t count = ElementCount(space);
  const std::size_t size = H5Tget_size(type);
  std::int64_t bytes = 0;
  if (count < 0 || size == 0 ||
      __builtin_mul_overflow(count, static_cast<std::int64_t>(size), &bytes)) {
    Refuse(what, ShapeText(space), "of a size that fits in memory");
  }
  if (H5Pget_external_count(dcpl.get()) != 0) {
    Refuse(what, "stored in external files", "stored in the file itself");
  }
  switch (layout) {
    case H5D_COMPACT:
      return;
    case H5D_CONTIGUOUS: {
      const hsize_t stored = H5Dget_storage_size(set);
      if (static_cast<std::int64_t>(std::min<hsize_t>(stored, INT64_MAX)) < bytes) {
        Refuse(what, fmt::format("{} bytes of data declared as {}", stored, ShapeText(space)),
               "stored in full (a shard written to the end)");
      }
      return;
    }
    case H5D_CHUNKED: {
      if (H5Pget_nfilters(dcpl.get()) != 0) {
        Refuse(what, "filtered (compressed)", "stored without filters, as boundcheck writes it");
      }
      const int rank = H5Sget_simple_extent_ndims(space);
      hsize_t dims[H5S_MAX_RANK] = {}, chunk[H5S_MAX_RANK] = {};
      H5Sget_simple_extent_dims(space, dims, nullptr);
      if (rank < 1 || H5Pget_chunk(dcpl.get(), rank, chunk) != rank) {
        throw InputError("cannot read the chunks of " + what);
      }
      std::int64_t expected = 1;
      for (int i = 0; i < rank; ++i) {
        if (chunk[i] == 0) throw InputError("cannot read the chunks of " + what);
        const hsize_t n = (dims[i] + chunk[i] - 1) / chunk[i];
        if (__builtin_mul_overflow(expected, static_cast<std::int64_t>(n), &expected)) {
          Refuse(what, ShapeText(space), "of a size that fits in memory");
        }
      }
      hsize_t stored = 0;
      CheckStatus(H5Dget_num_chunks(set, space, &stored), "cannot count the chunks of " + what);
      if (static_cast<std::int64_t>(std::min<hsize_t>(stored, INT64_MAX)) != expected) {
        Refuse(what,
               fmt::format("{} with {} of its {} chunks written", ShapeText(space), stored,
                           expected),
               "stored in full (a shard written to the end)");
      }
      return;
    }
    default:
      Refuse(what, "a virtual dataset (data from other files)", "stored in the file itself");
  }
}

OpenedDataset OpenDataset(const H5Group& g, const std::string& name, H5T_class_t cls,
                          int max_rank) {
  const std::string what = fmt::format("dataset '{}' in {}", name, g.where());
  RequireHardLink(g, name, "dataset");
  OpenedDataset d;
  d.set = H5Id(Check(H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT), "cannot open " + what));
  const H5Id type(Check(H5Dget_type(d.set.get()), "cannot read the type of " + what));
  const H5Id space(Check(H5Dget_space(d.set.get()), "cannot read the shape of " + what));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  const char* rule = cls == H5T_INTEGER
                         ? (max_rank == 1 ? "a 1-D array of integers" : "a 1-D or 2-D array of integers")
                         : (max_rank == 1 ? "a 1-D array of numbers" : "a 1-D or 2-D array of numbers");
  if (H5Tget_class(type.get()) != cls || H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE ||
      rank < 1 || rank > max_rank) {
    Refuse(what, Describe(type.get(), space.get()), rule);
  }
  hsize_t dims[2] = {0, 1};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  for (int i = 0; i < rank; ++i) {
    if (dims[i] > static_cast<hsize_t>(std::numeric_limits<std::int64_t>::max() / 16)) {
      Refuse(what, ShapeText(space.get()), "of a size that fits in memory");
    }
  }
  RequireStored(d.set.get(), space.get(), type.get(), what);
  d.rank = rank;
  d.rows = static_cast<std::int64_t>(dims[0]);
  d.cols = rank == 2 ? static_cast<std::int64_t>(dims[1]) : 1;
  return d;
}

template <typename T>
std::vector<T> Read1d(const H5Group& g, const std::string& name, hid_t mem_type,
                      std::int64_t max_count) {
  const OpenedDataset d =
      OpenDataset(g, name, std::is_integral_v<T> ? H5T_INTEGER : H5T_FLOAT, 1);
  if (d.rows > max_count) {
    Refuse(fmt::format("dataset '{}' in {}", name, g.where()),
           fmt::format("a 1-D array of {}", d.rows), fmt::format("at most {} long", max_count));
  }
  std::vector<T> out(static_cast<std::size_t>(d.rows));
  if (!out.empty()) {
    CheckStatus(H5Dread(d.set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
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
  RequireHardLink(*this, name, "group");
  H5O_info_t info{};
  CheckStatus(H5Oget_info_by_name(id(), name.c_str(), &info, H5P_DEFAULT),
              "cannot read the object " + where);
  if (info.type != H5O_TYPE_GROUP) Refuse(where, "not a group", "a group");
  return H5Group(H5Id(Check(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), "no group " + where)),
                 where);
}

bool H5Group::Has(const std::string& name) const {
  if (name.empty() || name.find('/') != std::string::npos) return false;
  return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<std::string> H5Group::LinkNames() const {
  H5G_info_t info{};
  CheckStatus(H5Gget_info(id(), &info), "cannot list the group " + where_);
  if (info.nlinks > static_cast<hsize_t>(kMaxLinks)) {
    Refuse(where_, fmt::format("a group of {} links", info.nlinks),
           fmt::format("a group of at most {}", kMaxLinks));
  }
  struct Names {
    std::vector<std::string> names;
    bool other_link = false;
  } found;
  const auto collect = [](hid_t, const char* name, const H5L_info_t* link, void* data) -> herr_t {
    auto* f = static_cast<Names*>(data);
    if (link->type != H5L_TYPE_HARD) f->other_link = true;
    f->names.emplace_back(name, strnlen(name, 1024));
    return 0;
  };
  hsize_t index = 0;
  CheckStatus(H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, &index, collect, &found),
              "cannot list the group " + where_);
  if (found.other_link) {
    Refuse(where_, "a group with a soft or external link",
           "a group of hard links only (links are never followed)");
  }
  return found.names;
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

std::string H5Group::GetShortText(const std::string& name) const {
  std::string value = GetString(name, kMaxShortText);
  for (const char c : value) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) {
      throw InputError(fmt::format("{}: attribute '{}' is \"{}\", but must be printable ASCII",
                                   where(), name, PrintableText(value, 80)));
    }
  }
  return value;
}

std::string H5Group::GetString(const std::string& name, std::size_t max_bytes) const {
  const OpenedAttribute a = OpenAttribute(*this, name);
  const hid_t file_type = a.type.get();
  if (H5Tget_class(file_type) != H5T_STRING || !IsOneValue(a.space.get())) {
    Refuse(a.what, Describe(file_type, a.space.get()), "one string");
  }
  const H5T_cset_t cset = H5Tget_cset(file_type);
  std::string value;
  if (H5Tis_variable_str(file_type) > 0) {
    H5Id type = StringType();
    H5Tset_cset(type.get(), cset == H5T_CSET_ASCII ? H5T_CSET_ASCII : H5T_CSET_UTF8);
    char* buffer = nullptr;
    CheckStatus(H5Aread(a.attr.get(), type.get(), &buffer), "cannot read " + a.what);
    if (buffer != nullptr) {
      const std::size_t length = strnlen(buffer, max_bytes + 1);
      if (length <= max_bytes) value.assign(buffer, length);
      H5free_memory(buffer);
      if (length > max_bytes) {
        Refuse(a.what, "a string of more than " + std::to_string(max_bytes) + " bytes",
               "at most that long");
      }
    }
  } else {
    const std::size_t size = H5Tget_size(file_type);
    if (size == 0 || size > max_bytes) {
      Refuse(a.what, fmt::format("a string of {} bytes", size),
             fmt::format("at most {} bytes", max_bytes));
    }
    H5Id type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type.get(), size);
    H5Tset_cset(type.get(), cset == H5T_CSET_ASCII ? H5T_CSET_ASCII : H5T_CSET_UTF8);
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
    std::string buffer(size, '\0');
    CheckStatus(H5Aread(a.attr.get(), type.get(), buffer.data()), "cannot read " + a.what);
    value.assign(buffer.c_str(), strnlen(buffer.c_str(), size));
  }
  return value;
}

std::int64_t H5Group::GetInt(const std::string& name) const {
  return GetInteger<std::int64_t>(*this, name);
}
std::uint64_t H5Group::GetUint(const std::string& name) const {
  return GetInteger<std::uint64_t>(*this, name);
}
double H5Group::GetDouble(const std::string& name) const {
  const OpenedAttribute a = OpenAttribute(*this, name);
  const H5T_class_t c = H5Tget_class(a.type.get());
  if ((c != H5T_FLOAT && c != H5T_INTEGER) || !IsOneValue(a.space.get())) {
    Refuse(a.what, Describe(a.type.get(), a.space.get()), "a scalar number");
  }
  double v = 0.0;
  CheckStatus(H5Aread(a.attr.get(), H5T_NATIVE_DOUBLE, &v), "cannot read " + a.what);
  return v;
}

std::vector<std::int64_t> H5Group::GetInts(const std::string& name, std::int64_t max_count) const {
  const OpenedAttribute a = OpenAttribute(*this, name);
  const H5S_class_t shape = H5Sget_simple_extent_type(a.space.get());
  if (shape == H5S_NULL && H5Tget_class(a.type.get()) == H5T_INTEGER) return {};
  const std::int64_t count = ElementCount(a.space.get());
  if (H5Tget_class(a.type.get()) != H5T_INTEGER || H5Tget_size(a.type.get()) > 8 ||
      shape != H5S_SIMPLE || H5Sget_simple_extent_ndims(a.space.get()) != 1 || count < 0 ||
      count > max_count) {
    Refuse(a.what, Describe(a.type.get(), a.space.get()),
           fmt::format("a 1-D array of at most {} integers", max_count));
  }
  std::vector<std::int64_t> out(static_cast<std::size_t>(count));
  if (out.empty()) return out;
  if (H5Tget_sign(a.type.get()) == H5T_SGN_NONE) {
    std::vector<std::uint64_t> u(out.size());
    CheckStatus(H5Aread(a.attr.get(), H5T_NATIVE_UINT64, u.data()), "cannot read " + a.what);
    for (std::size_t i = 0; i < u.size(); ++i) {
      if (u[i] > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
        Refuse(fmt::format("{}[{}]", a.what, i), std::to_string(u[i]), "an integer below 2^63");
      }
      out[i] = static_cast<std::int64_t>(u[i]);
    }
  } else {
    CheckStatus(H5Aread(a.attr.get(), H5T_NATIVE_INT64, out.data()), "cannot read " + a.what);
  }
  return out;
}

void H5Group::WriteDoubles(const std::string& name, std::span<const double> values) const {
  Write1d(*this, name, H5T_NATIVE_DOUBLE, values);
}
void H5Group::WriteInts(const std::string& name, std::span<const std::int64_t> values) const {
  Write1d(*this, name, H5T_NATIVE_INT64, values);
}
std::vector<double> H5Group::ReadDoubles(const std::string& name, std::int64_t max_count) const {
  return Read1d<double>(*this, name, H5T_NATIVE_DOUBLE, max_count);
}
std::vector<std::int64_t> H5Group::ReadInts(const std::string& name,
                                           std::int64_t max_count) const {
  return Read1d<std::int64_t>(*this, name, H5T_NATIVE_INT64, max_count);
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

H5Matrix H5Matrix::Open(const H5Group& group, const std::string& name, Type type) {
  const std::string where = fmt::format("dataset '{}' in {}", name, group.where());
  OpenedDataset d =
      OpenDataset(group, name, type == Type::kInt64 ? H5T_INTEGER : H5T_FLOAT, 2);
  return H5Matrix(std::move(d.set), where, d.rows, d.cols, d.rank == 1);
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
  // A FIFO would block the open, a device or a folder is no shard: stat first.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw InputError(fmt::format("{}: cannot read the file: {}", path, std::strerror(errno)));
  }
  if (!S_ISREG(st.st_mode)) {
    Refuse(path,
           S_ISDIR(st.st_mode)    ? "a folder"
           : S_ISFIFO(st.st_mode) ? "a FIFO"
           : S_ISSOCK(st.st_mode) ? "a socket"
                                  : "a device",
           "a regular file (an HDF5 shard file)");
  }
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
