// settle/data: the programs settle runs (the Python figure scripts) and the shipped files it reads.
#pragma once

#include <string>
#include <vector>

namespace settle::data {

// Run argv (no shell), capturing stdout and stderr together. Returns the exit status, or -1
// when the program could not be started.
int run_capture(const std::vector<std::string>& argv, std::string* out);

// The interpreter with h5py and matplotlib: $SETTLE_PYTHON3, else /usr/bin/python3 (Debian's,
// where python3-h5py and python3-matplotlib install), else python3 on the PATH.
std::string python3();

// The directory of settle's shipped files (tools/, data/scenarios/, data/tuning/):
// $SETTLE_DATA_DIR, else the installed PREFIX/share/settle beside the executable's bin/, else
// (the executable of the build tree) the source tree. Throws std::runtime_error when none is.
std::string shipped_dir();
// A script of tools/: $<env_name> when set, else shipped_dir()/tools/<file>.
std::string tool_script(const char* env_name, const std::string& file);

// The figures a plot script reported: every "wrote PATH.png" line of its output whose
// PATH.svg exists too (the scripts write each figure as PNG and SVG).
std::vector<std::string> written_figures(const std::string& out);

// Why an output file cannot be written at `out` ("" when it can): it is a directory, its
// directory does not exist, or it is the input file itself (`input_noun`, e.g. "scenario").
// Checked before any work is spent on the output.
std::string output_path_problem(const std::string& out, const std::string& input, const std::string& input_noun);

// The last non-empty line of a program's output (for one-line error messages).
std::string last_line(const std::string& out);

}  // namespace settle::data
