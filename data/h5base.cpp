// settle/data: the checked HDF5 layer (h5base.hpp).
#include "data/h5base.hpp"

#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <filesystem>

#include "data/run.hpp"

#include <H5PLpublic.h>

namespace settle::data::h5 {
namespace {

herr_t innermost_cb(unsigned, const H5E_error2_t* err, void* data) {
  if (err && err->desc && *err->desc) *static_cast<std::string*>(data) = err->desc;
  return 0;
}

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  return s;
}

// The most specific message on the default error stack (walked from the API call down to
// the lowest layer, keeping the last). Must run before the next HDF5 call clears the stack.
std::string hdf5_detail() {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, innermost_cb, &detail);
  return one_line(detail);
}

}  // namespace

// Also: HDF5 never loads a filter plugin. A run file names its filters, and a file alone must
// never make settle load code (docs/plugins.md); settle writes none that needs one.
void silence_hdf5() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  H5PLset_loading_state(0);
}

std::string call_failed(const std::string& call) {
  std::string detail = hdf5_detail();
  return detail.empty() ? call + " failed" : fmt::format("{} failed ({})", call, detail);
}

std::string iso8601_utc_now() {
  std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

Handle WriterBase::create_file(const std::string& tmp) {
  Handle fapl = open(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate(file access)");
#if H5_VERSION_GE(1, 10, 7)
  // Use file locks where the file system has them; do not fail where it has not.
  check(H5Pset_file_locking(fapl.get(), 1, 1), "H5Pset_file_locking");
#endif
  // The HDF5 1.8 file format (readable by every HDF5 since 1.8: h5py, MATLAB, HDF5.jl): it
  // stores a fixed-length string attribute of any size, which the 1.6 format caps at 64 KiB.
  check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), "H5Pset_libver_bounds");
  Handle fcpl = open(H5Pcreate(H5P_FILE_CREATE), H5Pclose, "H5Pcreate(file create)");
  keep_compact(fcpl.get(), "/");
  std::error_code rm_ec;
  std::filesystem::remove(tmp, rm_ec);
  Handle file = open(H5Fcreate(tmp.c_str(), H5F_ACC_EXCL, fcpl.get(), fapl.get()), H5Fclose,
                     fmt::format("H5Fcreate({})", tmp));
  close(fcpl, "H5Pclose(file create)");
  close(fapl, "H5Pclose(file access)");
  return file;
}

void WriterBase::finish_file(Handle& file) {
  check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "H5Fflush");
  close(file, "H5Fclose");
}

std::string temporary_name(const std::string& path) {
  return fmt::format("{}.tmp.{}", path, static_cast<long>(::getpid()));
}

void write_published(const std::string& path, const std::function<void(const std::string&)>& build) {
  silence_hdf5();
  const std::string tmp = temporary_name(path);
  try {
    build(tmp);  // every handle is closed when build() returns or throws
    publish_file(tmp, path);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
}

Handle ReaderBase::open_file(const char* format, const char* version,
                             std::map<std::string, std::string>* attributes) {
  namespace fs = std::filesystem;
  silence_hdf5();
  std::error_code ec;
  const fs::file_status st = fs::status(path_, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) fail(ec.message());
  if (!fs::exists(st)) fail("no such file");
  if (fs::is_directory(st)) fail("is a directory");
  if (!fs::is_regular_file(st)) fail("not a regular file");  // a FIFO or a device would block the probe
  const htri_t is_h5 = H5Fis_hdf5(path_.c_str());
  if (is_h5 < 0) fail_call("H5Fis_hdf5");
  if (is_h5 == 0) fail("not an HDF5 file");

  Handle fapl = open(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate(file access)");
#if H5_VERSION_GE(1, 10, 7)
  check(H5Pset_file_locking(fapl.get(), 1, 1), "H5Pset_file_locking");
#endif
  Handle file = open(H5Fopen(path_.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, "H5Fopen");
  const hid_t f = file.get();
  check(H5Fget_filesize(f, &file_size_), "H5Fget_filesize");

  const htri_t has_format = H5Aexists(f, "format");
  if (has_format < 0) fail_call("H5Aexists / attribute format");
  if (has_format == 0) fail("no 'format' attribute");
  {
    // settle's format_version 1 files (and many other programs') hold it as a
    // variable-length string, which is refused unread (read_string_attr_id): say so plainly.
    Handle attr = open(H5Aopen(f, "format", H5P_DEFAULT), H5Aclose, "H5Aopen / attribute format");
    Handle type = open(H5Aget_type(attr.get()), H5Tclose, "H5Aget_type / attribute format");
    if (H5Tget_class(type.get()) == H5T_STRING && H5Tis_variable_str(type.get()) > 0)
      fail("'format' is a variable-length string, as settle's format_version 1 wrote; this build "
           "does not read those: write the file again with this settle");
  }
  std::string found;
  if (!read_string_attr(f, "format", &found, "/")) fail("'format' is not a string");
  if (!format) {  // a probe of the kind of file (settle_file_format)
    (*attributes)["format"] = found;
    return file;
  }
  if (found != format) fail(fmt::format("format is '{}', expected '{}'", found, format));

  // A settle file from here on: problems are reported as a damaged one. The version is
  // compared before anything else is read, so a newer file is "not supported", not "damaged".
  wrap_ = "damaged " + noun_;
  const htri_t has_version = H5Aexists(f, "format_version");
  if (has_version < 0) fail_call("H5Aexists / attribute format_version");
  if (has_version == 0) fail("no format_version attribute");
  std::string found_version;
  if (!read_string_attr(f, "format_version", &found_version, "/")) fail("'format_version' is not a string");
  if (found_version != version) {
    wrap_.clear();
    fail(fmt::format("{} format_version '{}' is not supported (this build reads '{}')", noun_,
                     found_version, version));
  }
  read_root_strings(f, attributes);
  return file;
}

}  // namespace settle::data::h5

namespace settle::data {

std::string settle_file_format(const std::string& path) {
  struct Probe : h5::ReaderBase {
    explicit Probe(const std::string& p) : ReaderBase(p, "settle file") {}
    std::string format() {
      std::map<std::string, std::string> a;
      const h5::Handle f = open_file(nullptr, nullptr, &a);
      return a["format"];
    }
  };
  try {
    return Probe(path).format();
  } catch (const std::exception&) {
    return "";
  }
}

}  // namespace settle::data
