// SPDX-License-Identifier: BSD-3-Clause
// track_kinect's one error path (issue 23, groups 1 and 2): what each exception becomes (the
// line and the exit code main prints and returns), and JSON lines that are whole or an error.
#include <filesystem>
#include <fstream>
#include <new>
#include <stdexcept>
#include <string>

#include <support/catch.hpp>
#include <track_kinect/failure.hpp>
#include <track_kinect/json.hpp>

namespace tk = track_kinect;

namespace {

tk::Failure failure_of(auto&& thrower, const std::string& context) {
  try {
    thrower();
  } catch (...) {
    return tk::as_failure(std::current_exception(), context);
  }
  FAIL("nothing was thrown");
  return tk::Failure("", 0);
}

}  // namespace

TEST_CASE("track_kinect: every exception becomes one line and a documented exit code",
          "[examples]") {
  const auto oom = failure_of([] { throw std::bad_alloc(); }, "frame 12 (a.ply)");
  CHECK(oom.code() == tk::exit_out_of_memory);
  CHECK(std::string(oom.what()) == "frame 12 (a.ply): out of memory");
  const auto library = failure_of(
      [] { throw std::invalid_argument("PlaneRansacParams: distance_threshold"); }, "frame 3");
  CHECK(library.code() == tk::exit_internal);
  CHECK(std::string(library.what()) == "frame 3: PlaneRansacParams: distance_threshold");
  // A Failure keeps its own line and code, whatever the context.
  const auto io = failure_of([] { tk::die("x.ply: data ends early", tk::exit_io); }, "frame 1");
  CHECK(io.code() == tk::exit_io);
  CHECK(std::string(io.what()) == "x.ply: data ends early");
  const auto usage = failure_of([] { tk::die("--seed needs a whole number"); }, "");
  CHECK(usage.code() == tk::exit_usage);
  CHECK(failure_of([] { throw 42; }, "").code() == tk::exit_internal);
}

TEST_CASE("track_kinect: JSON lines are written whole, and a full disk is an error", "[examples]") {
  const std::string path =
      (std::filesystem::temp_directory_path() / "handpose_json_lines.jsonl").string();
  {
    tk::JsonLines json(path);
    json.write("{\"frame\": 0}");
    json.write("{\"frame\": 1}");
    // Written as each line ends: readable before the file is closed.
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(text == "{\"frame\": 0}\n{\"frame\": 1}\n");
    json.close();
  }
  tk::JsonLines none("");  // no --json: writes nothing
  none.write("{}");
  tk::JsonLines full("/dev/full");
  try {
    full.write("{\"frame\": 0}");
    FAIL("a write to /dev/full should fail");
  } catch (const tk::Failure& f) {
    CHECK(f.code() == tk::exit_io);
    CHECK_THAT(f.what(), Contains("/dev/full: cannot write (No space left on device)"));
  }
  CHECK_THROWS_AS(tk::JsonLines("/no/such/folder/out.jsonl"), tk::Failure);
}
