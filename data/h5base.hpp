// settle/data: the checked HDF5 layer under every settle file (run files, tuning files).
//
// Plain HDF5 C API. Every call is checked; a failure becomes a one-line exception naming the
// file, the HDF5 call and the innermost HDF5 error message. WriterBase builds a file under a
// temporary name (create_file) and write_published() renames it onto the target only when it
// is complete and closed; ReaderBase opens a file, checks its `format` / `format_version`
// signature and reads attributes, datasets and strings back. Internal to data/ and tuning/.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "data/scenario.hpp"

namespace settle::data::h5 {

constexpr int kDeflateLevel = 4;
constexpr hsize_t kMaxChunkRows = 4096;
constexpr hsize_t kMaxChunkValues = 131072;  // 1 MiB of doubles: fits HDF5's chunk cache
// Links and attributes an object keeps in its header before HDF5 moves them to dense storage
// (an attribute over 64 KiB goes dense regardless).
constexpr unsigned kMaxCompact = 4096;

// Switch HDF5's own error printing off (nothing but settle's messages reaches stderr).
void silence_hdf5();
// "CALL failed (DETAIL)" with DETAIL from the HDF5 error stack when there is one.
std::string call_failed(const std::string& call);
std::string iso8601_utc_now();


// Owns one HDF5 identifier; closes it (ignoring the result) when destroyed. Normal paths
// close explicitly through a checked close so that errors surfacing at close time (chunk
// flushes, H5Fclose) are not lost.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      closer_ = o.closer_;
    }
    return *this;
  }
  ~Handle() { reset(); }

  hid_t get() const { return id_; }
  // Close now; returns the HDF5 result (>= 0 on success).
  herr_t close() {
    if (id_ < 0 || !closer_) return 0;
    return closer_(std::exchange(id_, H5I_INVALID_HID));
  }

 private:
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Base of Writer and Reader: checked HDF5 calls that throw E with "PATH: PREFIX...".
template <class E>
class Checked {
 protected:
  explicit Checked(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const {
    if (wrap_.empty()) throw E(fmt::format("{}{}: {}", prefix_, path_, what));
    throw E(fmt::format("{}{}: {} ({})", prefix_, path_, wrap_, what));
  }
  [[noreturn]] void fail_call(const std::string& call) const { fail(call_failed(call)); }

  hid_t check_id(hid_t id, const std::string& call) const {
    if (id < 0) fail_call(call);
    return id;
  }
  void check(herr_t r, const std::string& call) const {
    if (r < 0) fail_call(call);
  }
  Handle open(hid_t id, Handle::Closer closer, const std::string& call) const {
    return Handle(check_id(id, call), closer);
  }
  void close(Handle& h, const std::string& call) const { check(h.close(), call); }

  std::string path_;
  std::string prefix_;  // before the path, e.g. "write_hdf5: "
  std::string wrap_;    // when set, the message reads "PATH: WRAP (WHAT)"
};

// ---- type helpers -------------------------------------------------------------------------

template <class T> struct H5Types;
template <> struct H5Types<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
};
template <> struct H5Types<std::int8_t> {
  static hid_t mem() { return H5T_NATIVE_INT8; }
  static hid_t file() { return H5T_STD_I8LE; }
};
template <> struct H5Types<std::int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
};
template <> struct H5Types<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
};

// ---- writing ------------------------------------------------------------------------------

class WriterBase : public Checked<std::runtime_error> {
 protected:
  WriterBase(std::string final_path, std::string prefix) : Checked(std::move(final_path)) {
    prefix_ = std::move(prefix);
  }

  // Create `tmp` exclusively (a stale temporary of a killed run, or a planted link, is
  // removed first, never written through), with file locking where the file system has it.
  Handle create_file(const std::string& tmp);
  // Flush and close the file (checked: errors at close time are not lost).
  void finish_file(Handle& file);

  // -- attributes --
  // A fixed-length, null-terminated UTF-8 string type of `size` bytes (size >= 1). settle
  // never writes variable-length strings: reading those makes HDF5 parse the global heap,
  // which libhdf5 1.10.8 does unsafely on a damaged file (docs/hdf5_layout.md).
  Handle string_type(std::size_t size, const std::string& call) {
    Handle type = open(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy " + call);
    check(H5Tset_size(type.get(), size), "H5Tset_size " + call);
    check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), "H5Tset_strpad " + call);
    check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "H5Tset_cset " + call);
    return type;
  }

  void attr_string(hid_t loc, const char* name, const std::string& value,
                   const std::string& where) {
    const std::string call = fmt::format("{} attribute {}", where, name);
    Handle type = string_type(value.size() + 1, call);
    Handle space = open(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate " + call);
    Handle attr = open(H5Acreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                       H5Aclose, "H5Acreate2 " + call);
    check(H5Awrite(attr.get(), type.get(), value.c_str()), "H5Awrite " + call);
    close(attr, "H5Aclose " + call);
  }

  template <class T>
  void attr_scalar(hid_t loc, const char* name, T value, const std::string& where) {
    const std::string call = fmt::format("{} attribute {}", where, name);
    Handle space = open(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate " + call);
    Handle attr = open(H5Acreate2(loc, name, H5Types<T>::file(), space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT),
                       H5Aclose, "H5Acreate2 " + call);
    check(H5Awrite(attr.get(), H5Types<T>::mem(), &value), "H5Awrite " + call);
    close(attr, "H5Aclose " + call);
  }

  // Create and write a dataset of shape dims (rank >= 1) from `data` (row-major). With
  // `chunked`, a non-empty dataset is chunked along its first dimension and compressed
  // (shuffle + deflate). An empty one (dims[0] == 0) is contiguous with a zero-size dataspace:
  // HDF5 needs chunk dimensions > 0, and h5py reads it as a zero-length array.
  template <class T>
  Handle write_dataset(hid_t loc, const char* name, const std::vector<hsize_t>& dims,
                       const T* data, hid_t file_type, hid_t mem_type, bool chunked,
                       const std::string& where) {
    const int rank = static_cast<int>(dims.size());
    Handle space = open(H5Screate_simple(rank, dims.data(), nullptr), H5Sclose,
                        "H5Screate_simple " + where);
    Handle dcpl = open(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate " + where);
    hsize_t total = 1;
    for (hsize_t d : dims) total *= d;
    if (chunked && total > 0) {
      std::vector<hsize_t> chunk(dims);
      const hsize_t per_row = total / dims[0];
      const hsize_t rows_fit = std::max<hsize_t>(1, kMaxChunkValues / per_row);
      chunk[0] = std::min({dims[0], kMaxChunkRows, rows_fit});
      check(H5Pset_chunk(dcpl.get(), rank, chunk.data()), "H5Pset_chunk " + where);
      check(H5Pset_shuffle(dcpl.get()), "H5Pset_shuffle " + where);
      check(H5Pset_deflate(dcpl.get(), kDeflateLevel), "H5Pset_deflate " + where);
    }
    Handle dset = open(H5Dcreate2(loc, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(),
                                  H5P_DEFAULT),
                       H5Dclose, "H5Dcreate2 " + where);
    if (total > 0)
      check(H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
            "H5Dwrite " + where);
    return dset;  // still open, for attributes; the caller closes it (checked)
  }

  // An extendible dataset of rows, shape (0, row_dims...) growing along its first dimension
  // (append_rows), chunked and compressed as write_dataset's chunked datasets are.
  Handle create_rows(hid_t loc, const char* name, const std::vector<hsize_t>& row_dims,
                     hid_t file_type, const std::string& where) {
    std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk;
    hsize_t per_row = 1;
    for (hsize_t d : row_dims) {
      dims.push_back(d);
      maxdims.push_back(d);
      per_row *= d;
    }
    chunk = dims;
    chunk[0] = std::min(kMaxChunkRows, std::max<hsize_t>(1, kMaxChunkValues / per_row));
    const int rank = static_cast<int>(dims.size());
    Handle space = open(H5Screate_simple(rank, dims.data(), maxdims.data()), H5Sclose,
                        "H5Screate_simple " + where);
    Handle dcpl = open(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate " + where);
    check(H5Pset_chunk(dcpl.get(), rank, chunk.data()), "H5Pset_chunk " + where);
    check(H5Pset_shuffle(dcpl.get()), "H5Pset_shuffle " + where);
    check(H5Pset_deflate(dcpl.get(), kDeflateLevel), "H5Pset_deflate " + where);
    // A chunk cache of two chunks: a chunk is compressed and written out as soon as it is
    // full, so the memory a stream holds does not grow with its rows (HDF5's default cache
    // would keep up to 1 MiB per dataset).
    Handle dapl = open(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose, "H5Pcreate " + where);
    const std::size_t chunk_bytes = static_cast<std::size_t>(chunk[0] * per_row) * H5Tget_size(file_type);
    check(H5Pset_chunk_cache(dapl.get(), 11, 2 * chunk_bytes, 1.0), "H5Pset_chunk_cache " + where);
    return open(H5Dcreate2(loc, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(), dapl.get()),
                H5Dclose, "H5Dcreate2 " + where);
  }

  // Append `count` rows (row-major) to a dataset of create_rows() that holds `at` rows.
  template <class T>
  void append_rows(hid_t dset, hsize_t at, hsize_t count, const std::vector<hsize_t>& row_dims,
                   const T* data, const std::string& where) {
    if (count == 0) return;
    std::vector<hsize_t> dims{at + count}, start{at}, block{count};
    for (hsize_t d : row_dims) {
      dims.push_back(d);
      start.push_back(0);
      block.push_back(d);
    }
    check(H5Dset_extent(dset, dims.data()), "H5Dset_extent " + where);
    Handle fspace = open(H5Dget_space(dset), H5Sclose, "H5Dget_space " + where);
    check(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, block.data(), nullptr),
          "H5Sselect_hyperslab " + where);
    Handle mspace = open(H5Screate_simple(static_cast<int>(block.size()), block.data(), nullptr), H5Sclose,
                         "H5Screate_simple " + where);
    check(H5Dwrite(dset, H5Types<T>::mem(), mspace.get(), fspace.get(), H5P_DEFAULT, data), "H5Dwrite " + where);
  }

  // A 1-D dataset; `unit` and `description` attributes when description is given.
  template <class T>
  void write_vector(hid_t loc, const char* name, const std::vector<T>& v,
                    const std::string& where, bool chunked, const char* unit = nullptr,
                    const char* description = nullptr) {
    Handle d = write_dataset(loc, name, {static_cast<hsize_t>(v.size())}, v.data(),
                             H5Types<T>::file(), H5Types<T>::mem(), chunked, where);
    if (description) {
      attr_string(d.get(), "unit", unit ? unit : "", where);
      attr_string(d.get(), "description", description, where);
    }
    close(d, "H5Dclose " + where);
  }

  // A 1-D dataset of fixed-length strings, each as long as the longest plus its terminator.
  // A float64 array of `shape` (row-major), chunked when it has more than one row, with its
  // description (and unit) as attributes.
  void matrix(hid_t loc, const char* name, const std::vector<std::size_t>& shape, const std::vector<double>& v,
              const std::string& where, const char* description, const char* unit = nullptr) {
    std::vector<hsize_t> dims(shape.begin(), shape.end());
    Handle d = write_dataset(loc, name, dims, v.data(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims[0] > 1, where);
    attr_string(d.get(), "description", description, where);
    if (unit) attr_string(d.get(), "unit", unit, where);
    close(d, "H5Dclose " + where);
  }

  void write_strings(hid_t loc, const char* name, const std::vector<std::string>& v,
                     const std::string& where, bool chunked) {
    std::size_t size = 1;
    for (const std::string& s : v) size = std::max(size, s.size() + 1);
    Handle type = string_type(size, where);
    std::vector<char> buf(v.size() * size, '\0');
    for (std::size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), buf.begin() + static_cast<long>(i * size));
    Handle d = write_dataset(loc, name, {static_cast<hsize_t>(v.size())}, buf.data(),
                             type.get(), type.get(), chunked, where);
    close(d, "H5Dclose " + where);
  }

  Handle create_group(hid_t loc, const char* name, const std::string& where) {
    Handle gcpl = open(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "H5Pcreate " + where);
    keep_compact(gcpl.get(), where);
    return open(H5Gcreate2(loc, name, H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
                "H5Gcreate2 " + where);
  }

  // Keep a group's (or the root's) links and attributes in its object header: settle's
  // objects are small, and compact storage keeps the reader off HDF5's fractal heaps.
  void keep_compact(hid_t plist, const std::string& where) {
    check(H5Pset_link_phase_change(plist, kMaxCompact, kMaxCompact), "H5Pset_link_phase_change " + where);
    check(H5Pset_attr_phase_change(plist, kMaxCompact, kMaxCompact), "H5Pset_attr_phase_change " + where);
  }
};

// The temporary name a file for `path` is built under (beside it, this process's own).
std::string temporary_name(const std::string& path);

// Build a file at a temporary name beside `path` with build(tmp) and publish it onto `path`
// (fsync + rename); the temporary is removed when build or publishing throws.
void write_published(const std::string& path, const std::function<void(const std::string&)>& build);

// ---- reading ------------------------------------------------------------------------------

class ReaderBase : public Checked<InputError> {
 protected:
  // `noun` names the kind of file in messages: "settle run file", "settle tuning file".
  ReaderBase(std::string path, std::string noun) : Checked(std::move(path)), noun_(std::move(noun)) {
    wrap_ = "not a " + noun_;
  }

  // Open the file read-only and check its signature: an existing HDF5 file whose root
  // attribute `format` is `format` and `format_version` is `version`. Its root string
  // attributes go to *attributes. Afterwards problems are reported as a damaged file.
  Handle open_file(const char* format, const char* version, std::map<std::string, std::string>* attributes);

  bool read_string_attr(hid_t loc, const char* name, std::string* value,
                        const std::string& where) const {
    const std::string call = fmt::format("{} attribute {}", where, name);
    Handle attr = open(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose, "H5Aopen " + call);
    return read_string_attr_id(attr.get(), value, call);
  }

  // Reads a scalar fixed-length string attribute; false when it is not a scalar string. A
  // variable-length string is refused, never read (HDF5 would parse the global heap, which
  // libhdf5 1.10.8 does unsafely on a damaged file), as is a size beyond the file's.
  bool read_string_attr_id(hid_t attr, std::string* value, const std::string& call) const {
    Handle ftype = open(H5Aget_type(attr), H5Tclose, "H5Aget_type " + call);
    if (H5Tget_class(ftype.get()) != H5T_STRING) return false;
    Handle space = open(H5Aget_space(attr), H5Sclose, "H5Aget_space " + call);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) return false;
    const std::size_t size = fixed_string_size(ftype.get(), call);
    // (HDF5 reports an attribute's declared size as its storage, so this bounds it by the file.)
    const hsize_t stored = std::min<hsize_t>(H5Aget_storage_size(attr), file_size_);
    if (stored < size) fail(fmt::format("{} declares {} bytes but the file holds {}", call, size, stored));
    Handle mtype = memory_string_type(ftype.get(), size, call);
    std::vector<char> buf(size + 1, '\0');
    check(H5Aread(attr, mtype.get(), buf.data()), "H5Aread " + call);
    *value = buf.data();
    return true;
  }

  // The size of a fixed-length string type; a variable-length one is refused.
  std::size_t fixed_string_size(hid_t ftype, const std::string& call) const {
    const htri_t is_var = H5Tis_variable_str(ftype);
    check(is_var, "H5Tis_variable_str " + call);
    if (is_var > 0)
      fail(fmt::format("{} is a variable-length string (settle reads only the fixed-length "
                       "strings it writes since format_version 2)", call));
    const std::size_t size = H5Tget_size(ftype);
    if (size == 0) fail_call("H5Tget_size " + call);
    return size;
  }

  // The memory type a fixed-length string of `size` bytes is read into: one byte longer, so
  // that every value ends in a terminator whatever the file's padding.
  Handle memory_string_type(hid_t ftype, std::size_t size, const std::string& call) const {
    Handle mtype = open(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy " + call);
    check(H5Tset_cset(mtype.get(), H5Tget_cset(ftype)), "H5Tset_cset " + call);
    check(H5Tset_size(mtype.get(), size + 1), "H5Tset_size " + call);
    check(H5Tset_strpad(mtype.get(), H5T_STR_NULLTERM), "H5Tset_strpad " + call);
    return mtype;
  }

  void read_root_strings(hid_t f, std::map<std::string, std::string>* out) const {
    H5O_info_t info;
    check(H5Oget_info2(f, &info, H5O_INFO_NUM_ATTRS), "H5Oget_info2 /");
    for (hsize_t i = 0; i < info.num_attrs; ++i) {
      const std::string call = fmt::format("/ attribute #{}", i);
      Handle attr = open(H5Aopen_by_idx(f, ".", H5_INDEX_NAME, H5_ITER_INC, i, H5P_DEFAULT,
                                        H5P_DEFAULT),
                         H5Aclose, "H5Aopen_by_idx " + call);
      const ssize_t len = H5Aget_name(attr.get(), 0, nullptr);
      if (len < 0) fail_call("H5Aget_name " + call);
      std::string name(static_cast<std::size_t>(len) + 1, '\0');
      if (H5Aget_name(attr.get(), name.size(), name.data()) < 0)
        fail_call("H5Aget_name " + call);
      name.resize(static_cast<std::size_t>(len));
      std::string value;
      if (read_string_attr_id(attr.get(), &value, "/ attribute " + name)) (*out)[name] = value;
    }
  }

  // `name` must exist as a hard link: settle writes no soft or external links, and following
  // one would open another object or another file.
  void require_hard_link(hid_t loc, const char* name, const std::string& where) const {
    const htri_t exists = H5Lexists(loc, name, H5P_DEFAULT);
    if (exists < 0) fail_call("H5Lexists " + where);
    if (exists == 0) fail(where + " is missing");
    H5L_info_t info;
    check(H5Lget_info(loc, name, &info, H5P_DEFAULT), "H5Lget_info " + where);
    if (info.type != H5L_TYPE_HARD) fail(where + " is a link to elsewhere, not an object");
  }

  // Opens a dataset and returns its dimensions.
  Handle open_dataset(hid_t loc, const char* name, const std::string& where,
                      std::vector<hsize_t>* dims) const {
    require_hard_link(loc, name, where);
    Handle dset = open(H5Dopen2(loc, name, H5P_DEFAULT), H5Dclose, "H5Dopen2 " + where);
    Handle space = open(H5Dget_space(dset.get()), H5Sclose, "H5Dget_space " + where);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) fail_call("H5Sget_simple_extent_ndims " + where);
    dims->assign(static_cast<std::size_t>(rank), 0);
    if (rank > 0)
      check(H5Sget_simple_extent_dims(space.get(), dims->data(), nullptr),
            "H5Sget_simple_extent_dims " + where);
    (void)elements(*dims, where);  // refuse a shape whose element count overflows
    return dset;
  }

  // The element count of a shape (checked: a damaged file may declare any dimensions).
  std::size_t elements(const std::vector<hsize_t>& dims, const std::string& where) const {
    constexpr hsize_t kMax = hsize_t{1} << 40;
    hsize_t total = 1;
    for (hsize_t d : dims) {
      if (d != 0 && total > kMax / d) fail(fmt::format("{} declares an impossible shape", where));
      total *= d;
    }
    return static_cast<std::size_t>(total);
  }

  // Refuse a dataset whose storage a damaged file has forged, before HDF5 allocates or reads
  // anything for it. settle writes every value
  // of a dataset into the file itself, contiguous or chunked along the first dimension (with
  // shuffle and deflate), so anything else is refused: another layout, external storage (it
  // would read a local file the damaged one names), another filter, a chunk shape settle does
  // not write, a missing chunk, a chunk outside the file or overlapping another; and a
  // dataset must store at least bytes / 1100 (deflate compresses at most 1032:1), `bytes`
  // being its declared size in the file's type.
  void check_readable(hid_t dset, const std::vector<hsize_t>& dims, std::size_t bytes,
                      const std::string& where) const {
    Handle dcpl = open(H5Dget_create_plist(dset), H5Pclose, "H5Dget_create_plist " + where);
    const H5D_layout_t layout = H5Pget_layout(dcpl.get());
    if (layout < 0) fail_call("H5Pget_layout " + where);
    if (layout != H5D_CONTIGUOUS && layout != H5D_CHUNKED && layout != H5D_COMPACT)
      fail(fmt::format("{} has a storage layout settle does not write", where));
    const int external = H5Pget_external_count(dcpl.get());
    if (external < 0) fail_call("H5Pget_external_count " + where);
    if (external > 0) fail(fmt::format("{} keeps its data outside the file", where));
    const int filters = H5Pget_nfilters(dcpl.get());
    if (filters < 0) fail_call("H5Pget_nfilters " + where);
    for (int i = 0; i < filters; ++i) {
      unsigned flags = 0, config = 0;
      std::size_t values = 0;
      const H5Z_filter_t id = H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &values,
                                             nullptr, 0, nullptr, &config);
      if (id != H5Z_FILTER_SHUFFLE && id != H5Z_FILTER_DEFLATE)
        fail(fmt::format("{} uses a filter settle does not write", where));
    }
    const hsize_t stored = layout == H5D_CHUNKED ? chunk_bytes(dset, dcpl.get(), dims, bytes, where)
                                                 : std::min<hsize_t>(H5Dget_storage_size(dset), file_size_);
    if (bytes > (std::size_t{1} << 20) && bytes / 1100 > stored)
      fail(fmt::format("{} declares {} bytes but stores {}", where, bytes, stored));
  }

  // The bytes a chunked dataset stores, from its chunks (each checked; see check_readable).
  hsize_t chunk_bytes(hid_t dset, hid_t dcpl, const std::vector<hsize_t>& dims, std::size_t bytes,
                      const std::string& where) const {
    std::vector<hsize_t> chunk(H5S_MAX_RANK, 0);
    const int rank = H5Pget_chunk(dcpl, H5S_MAX_RANK, chunk.data());
    if (rank < 0) fail_call("H5Pget_chunk " + where);
    chunk.resize(static_cast<std::size_t>(rank));
    bool settles = chunk.size() == dims.size() && !dims.empty() && chunk[0] >= 1 && chunk[0] <= kMaxChunkRows;
    for (std::size_t i = 1; settles && i < dims.size(); ++i) settles = chunk[i] == dims[i];
    if (!settles) fail(fmt::format("{} has a chunk shape settle does not write", where));
    const hsize_t cells = (dims[0] + chunk[0] - 1) / chunk[0];
    if (cells > 0 && bytes / cells > (std::size_t{1} << 28))
      fail(fmt::format("{} declares chunks of over 256 MiB", where));
    Handle space = open(H5Dget_space(dset), H5Sclose, "H5Dget_space " + where);
    hsize_t count = 0;
    check(H5Dget_num_chunks(dset, space.get(), &count), "H5Dget_num_chunks " + where);
    if (count != cells) fail(fmt::format("{} stores {} of its {} chunks", where, count, cells));
    std::vector<std::pair<haddr_t, hsize_t>> spans;
    std::vector<hsize_t> offset(dims.size(), 0);
    for (hsize_t c = 0; c < cells; ++c) {
      offset[0] = c * chunk[0];
      unsigned mask = 0;
      haddr_t addr = HADDR_UNDEF;
      hsize_t size = 0;
      check(H5Dget_chunk_info_by_coord(dset, offset.data(), &mask, &addr, &size),
            "H5Dget_chunk_info_by_coord " + where);
      if (addr == HADDR_UNDEF || size == 0 || size > file_size_ || addr > file_size_ - size)
        fail(fmt::format("{} chunk {} lies outside the file", where, c));
      spans.emplace_back(addr, size);
    }
    std::sort(spans.begin(), spans.end());
    hsize_t sum = 0;
    for (std::size_t i = 0; i < spans.size(); ++i) {
      if (i + 1 < spans.size() && spans[i].first + spans[i].second > spans[i + 1].first)
        fail(fmt::format("{} has overlapping chunks", where));
      sum += spans[i].second;
    }
    return sum;
  }

  // Runs a whole read: memory exhaustion on a forged file becomes this file's InputError.
  template <class F>
  auto guarded(F&& read) const -> decltype(read()) {
    try {
      return read();
    } catch (const std::bad_alloc&) {
      fail("it declares more data than this machine can hold");
    } catch (const std::length_error&) {
      fail("it declares more data than this machine can hold");
    }
  }

  // Reads a whole numeric dataset of the type settle writes: floats for T = double (an
  // integer dataset would be converted silently, truncating times), integers no wider than T
  // (and signed when as wide) for an integer T, so that HDF5's conversion is exact.
  template <class T>
  std::vector<T> read_all(hid_t dset, const std::vector<hsize_t>& dims,
                          const std::string& where) const {
    Handle ftype = open(H5Dget_type(dset), H5Tclose, "H5Dget_type " + where);
    const H5T_class_t cls = H5Tget_class(ftype.get());
    const std::size_t total = elements(dims, where), file_size = H5Tget_size(ftype.get());
    if (file_size == 0) fail_call("H5Tget_size " + where);
    const char* kind = cls == H5T_INTEGER ? "integer" : cls == H5T_FLOAT ? "floating-point" : cls == H5T_STRING ? "string" : "non-numeric";
    if constexpr (std::is_floating_point_v<T>) {
      if (cls != H5T_FLOAT || file_size > sizeof(T))
        fail(fmt::format("{} is a {}-byte {} dataset, expected 64-bit floating point", where, file_size, kind));
    } else {
      const bool is_signed = cls == H5T_INTEGER && H5Tget_sign(ftype.get()) == H5T_SGN_2;
      if (cls != H5T_INTEGER || file_size > sizeof(T) || (file_size == sizeof(T) && !is_signed))
        fail(fmt::format("{} is a {}-byte {}{} dataset, expected {}-bit signed integers", where, file_size,
                         cls == H5T_INTEGER && !is_signed ? "unsigned " : "", kind, 8 * sizeof(T)));
    }
    const std::size_t memory = total * std::max(sizeof(T), file_size);  // HDF5 converts in place
    if (memory > (std::size_t{1} << 34)) fail(fmt::format("{} declares {} bytes", where, memory));
    check_readable(dset, dims, total * file_size, where);
    std::vector<T> v(total);
    if (total > 0)
      check(H5Dread(dset, H5Types<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
            "H5Dread " + where);
    return v;
  }

  template <class T>
  std::vector<T> read_vector(hid_t loc, const char* name, const std::string& where) const {
    std::vector<hsize_t> dims;
    Handle dset = open_dataset(loc, name, where, &dims);
    if (dims.size() != 1) fail(fmt::format("{} has rank {}, expected 1", where, dims.size()));
    std::vector<T> v = read_all<T>(dset.get(), dims, where);
    close(dset, "H5Dclose " + where);
    return v;
  }

  std::vector<std::string> read_strings(hid_t loc, const char* name,
                                        const std::string& where) const {
    std::vector<hsize_t> dims;
    Handle dset = open_dataset(loc, name, where, &dims);
    if (dims.size() != 1) fail(fmt::format("{} has rank {}, expected 1", where, dims.size()));
    Handle ftype = open(H5Dget_type(dset.get()), H5Tclose, "H5Dget_type " + where);
    if (H5Tget_class(ftype.get()) != H5T_STRING) fail(where + " is not a string dataset");
    const std::size_t n = static_cast<std::size_t>(dims[0]);
    std::vector<std::string> out;
    if (n == 0) return out;
    const std::size_t size = fixed_string_size(ftype.get(), where);
    // In memory: the read buffer, and each value as a std::string.
    const std::size_t per_value = 2 * (size + 1) + sizeof(std::string);
    if (n > (std::size_t{1} << 30) / per_value) fail(fmt::format("{} declares {} strings of {} bytes", where, n, size));
    check_readable(dset.get(), dims, n * size, where);
    out.reserve(n);
    Handle mtype = memory_string_type(ftype.get(), size, where);
    std::vector<char> buf(n * (size + 1), '\0');
    check(H5Dread(dset.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()),
          "H5Dread " + where);
    for (std::size_t i = 0; i < n; ++i) out.emplace_back(buf.data() + i * (size + 1));
    close(dset, "H5Dclose " + where);
    return out;
  }

  // A string attribute of a dataset; "" when absent.
  std::string optional_string_attr(hid_t loc, const char* name, const std::string& where) const {
    const htri_t exists = H5Aexists(loc, name);
    if (exists < 0) fail_call(fmt::format("H5Aexists {} attribute {}", where, name));
    std::string value;
    if (exists > 0 && !read_string_attr(loc, name, &value, where))
      fail(fmt::format("{} attribute {} is not a string", where, name));
    return value;
  }

  std::vector<std::string> member_names(hid_t g, const std::string& where) const {
    H5G_info_t info;
    check(H5Gget_info(g, &info), "H5Gget_info " + where);
    std::vector<std::string> names;
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t len =
          H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (len < 0) fail_call("H5Lget_name_by_idx " + where);
      std::string name(static_cast<std::size_t>(len) + 1, '\0');
      if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                             H5P_DEFAULT) < 0)
        fail_call("H5Lget_name_by_idx " + where);
      name.resize(static_cast<std::size_t>(len));
      names.push_back(std::move(name));
    }
    return names;
  }

  Handle open_group(hid_t loc, const char* name, const std::string& where) const {
    require_hard_link(loc, name, where);
    return open(H5Gopen2(loc, name, H5P_DEFAULT), H5Gclose, "H5Gopen2 " + where);
  }

  std::string noun_;
  hsize_t file_size_ = 0;  // of the open file (open_file): what any stored size must fit in
};

}  // namespace settle::data::h5
