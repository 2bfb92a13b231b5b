#pragma once
// A small RAII layer over the HDF5 C API (Debian's libhdf5-dev), enough for the
// shard files and the per-trial dump of `boundcheck simulate`: files on disk or
// in memory (file images, exchanged by boundcheck-mpi), groups, scalar and
// string attributes, and chunked 2-D datasets written and read by row ranges or
// single columns (never a whole array at once unless asked for).
//
// Every failure throws InputError naming the file and the object ("cannot read
// attribute 'seed' of /parts/0 in a.h5"), so a bad shard file is bad input
// (exit 2).
//
// Reading is for files from elsewhere (a node that crashed mid-write, a copy, a
// forgery; ../shared/design/trust-boundaries.md, "Reading"): before anything is
// read into memory, every attribute and dataset is checked against what is
// expected -- its type class (a number, a string), its shape (a scalar, 1-D,
// 2-D), its element count against a limit the caller gives, and, for datasets,
// that the file really holds its data (no filters, no external or virtual
// storage, every chunk written: a dataset that declares 10^8 rows in a 26 KB
// file is refused before 10^8 rows are allocated). Only regular files are
// opened (a FIFO would block); links other than hard links (soft links,
// external links to other files) are refused, never followed; filter plugins
// are never loaded.

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace boundcheck::shard {

// The limits of what is read from a file (docs/cluster.md, "What merge checks").
// A string attribute (the plant file, the options, a check's result): 16 MiB.
inline constexpr std::size_t kMaxStringBytes = std::size_t{16} << 20;
// A 1-D attribute or dataset read whole (grids, curve starts): 2^20 values.
inline constexpr std::size_t kMaxShortText = 256;
inline constexpr std::int64_t kMaxListLength = std::int64_t{1} << 20;
// Links (parts) in one group: 2^20.
inline constexpr std::int64_t kMaxLinks = std::int64_t{1} << 20;

// Owns one HDF5 identifier and closes it with the right H5*close.
class H5Id {
 public:
  H5Id() = default;
  explicit H5Id(hid_t id) : id_(id) {}
  ~H5Id() { Reset(); }
  H5Id(H5Id&& other) noexcept : id_(other.id_) { other.id_ = -1; }
  H5Id& operator=(H5Id&& other) noexcept;
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Reset();

 private:
  hid_t id_ = -1;
};

// A group (or the file's root group) inside an open file. `where` is used in
// error messages only: "/parts/3 in FILE".
class H5Group {
 public:
  H5Group(H5Id id, std::string where) : id_(std::move(id)), where_(std::move(where)) {}
  hid_t id() const { return id_.get(); }
  const std::string& where() const { return where_; }

  H5Group CreateGroup(const std::string& name) const;
  // Opens a sub-group reached by a hard link (a soft or external link, or a
  // dataset of that name, is refused).
  H5Group OpenGroup(const std::string& name) const;
  bool Has(const std::string& name) const;  // a link (group or dataset) of that name
  // The names of the links in this group (at most kMaxLinks; every one a hard link).
  std::vector<std::string> LinkNames() const;

  void SetString(const std::string& name, const std::string& value) const;
  void SetInt(const std::string& name, std::int64_t value) const;
  void SetUint(const std::string& name, std::uint64_t value) const;
  void SetDouble(const std::string& name, double value) const;
  void SetInts(const std::string& name, std::span<const std::int64_t> values) const;
  bool HasAttribute(const std::string& name) const;
  // Scalar attributes. A string is one string (variable or fixed length, at
  // most max_bytes); an integer an integer type whose value fits; a double any
  // number. Anything else (an array, another type) is InputError.
  std::string GetString(const std::string& name, std::size_t max_bytes = kMaxStringBytes) const;
  // A short text (a name, a version, a kind: at most kMaxShortText bytes) of printable
  // ASCII, since it reaches messages, the terminal and reports as it is.
  std::string GetShortText(const std::string& name) const;
  std::int64_t GetInt(const std::string& name) const;
  std::uint64_t GetUint(const std::string& name) const;
  double GetDouble(const std::string& name) const;
  // A 1-D integer attribute (or an empty one) of at most max_count values.
  std::vector<std::int64_t> GetInts(const std::string& name,
                                    std::int64_t max_count = kMaxListLength) const;

  // 1-D datasets, written and read whole (grids, per-trial scalars of a part),
  // read only when of at most max_count values.
  void WriteDoubles(const std::string& name, std::span<const double> values) const;
  void WriteInts(const std::string& name, std::span<const std::int64_t> values) const;
  std::vector<double> ReadDoubles(const std::string& name,
                                  std::int64_t max_count = kMaxListLength) const;
  std::vector<std::int64_t> ReadInts(const std::string& name,
                                     std::int64_t max_count = kMaxListLength) const;

 private:
  H5Id id_;
  std::string where_;
};

// A chunked dataset of doubles or int64: 2-D rows x cols (rows = trials), or
// 1-D (cols = 1, `one_d`). Chunks are (up to 16384 rows) x 1 column, so one
// column (one grid time across trials) is read without touching the others,
// and rows are written a range at a time.
class H5Matrix {
 public:
  enum class Type { kDouble, kInt64 };
  static H5Matrix Create(const H5Group& group, const std::string& name, std::int64_t rows,
                         std::int64_t cols, Type type = Type::kDouble, bool one_d = false);
  // Opens an existing dataset of numbers of that type (kInt64: an integer
  // type; kDouble: any number), 1-D or 2-D, whose data the file holds in full
  // (see the top of this file). Its shape is checked by the caller
  // (rows(), cols()) before any column is read.
  static H5Matrix Open(const H5Group& group, const std::string& name, Type type = Type::kDouble);
  std::int64_t rows() const { return rows_; }
  std::int64_t cols() const { return cols_; }
  // Column `col`, rows [row, row + values.size()).
  void WriteColumn(std::int64_t col, std::int64_t row, std::span<const double> values) const;
  void WriteColumn(std::int64_t col, std::int64_t row, std::span<const std::int64_t> values) const;
  // Column `col`, rows [row, row + count).
  std::vector<double> ReadColumn(std::int64_t col, std::int64_t row, std::int64_t count) const;
  std::vector<std::int64_t> ReadIntColumn(std::int64_t col, std::int64_t row,
                                          std::int64_t count) const;

 private:
  H5Matrix(H5Id id, std::string where, std::int64_t rows, std::int64_t cols, bool one_d)
      : id_(std::move(id)), where_(std::move(where)), rows_(rows), cols_(cols), one_d_(one_d) {}
  void Transfer(bool write, hid_t mem_type, std::int64_t col, std::int64_t row, std::int64_t count,
                void* data) const;
  H5Id id_;
  std::string where_;
  std::int64_t rows_ = 0, cols_ = 0;
  bool one_d_ = false;
};

// An open HDF5 file.
class H5File {
 public:
  static H5File Create(const std::string& path);  // truncates
  // A regular file (or a symbolic link to one) only: a FIFO, a device or a
  // folder is refused before it is opened.
  static H5File OpenReadOnly(const std::string& path);
  // In memory (core driver, no backing store): for boundcheck-mpi's exchange.
  static H5File CreateInMemory(const std::string& name);
  static H5File OpenImage(std::span<const char> image, const std::string& name);

  H5Group Root() const;
  // The bytes of the whole file (flushes first): what OpenImage reads back.
  std::vector<char> Image() const;
  const std::string& name() const { return name_; }

 private:
  H5File(H5Id id, std::string name) : id_(std::move(id)), name_(std::move(name)) {}
  H5Id id_;
  std::string name_;
};

}  // namespace boundcheck::shard
