// Rendering over the ranks of an MPI job (docs/cli.md, "several machines"): started by
// `mpirun -n N phongcl render ...`, frames are dealt to the ranks as they finish
// (--frames) or one frame is cut into bands over the ranks and gathered on rank 0
// (--split-frame). Built with Open MPI where CMake finds it (PHONGCL_HAVE_MPI); without
// it, or when not started by mpirun, the tool is the single process it always was.
#pragma once

#include <functional>
#include <phongcl/phongcl.hpp>
#include <string>

namespace phongcl::tool {

// MPI_Init when the process was started by mpirun (and the tool was built with MPI);
// MPI_Finalize at the end.
class MpiJob {
 public:
  MpiJob(int& argc, char**& argv);
  ~MpiJob();
  MpiJob(const MpiJob&) = delete;
  MpiJob& operator=(const MpiJob&) = delete;

  bool active() const { return size_ > 1; }
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  bool initialized_ = false;
  int rank_ = 0;
  int size_ = 1;
};

// Frames first..last of `sequence` dealt to the ranks one at a time, as each finishes
// its last (by a dealer thread on rank 0, through messages). Every output is the bytes a single
// process writes. A frame that fails stops the others from taking new frames; the rank that met the
// first failing frame prints its one line. Returns the exit code for every rank.
int render_frames_over_ranks(const MpiJob& job, DeviceGroup& devices,
                             const SequenceOptions& sequence);

// One frame to render: what it reads, how it is shaded and written, and what the tool
// writes after the image (the light-count heat map; unset: nothing).
struct FrameJob {
  std::string gbuffer_path, scene_path, out;
  ShadeOptions shade;
  SaveOptions save;
  Limits limits;
  std::function<void(const Image& image, const std::string& out)> written;
};

// Writes `image` to `frame.out`, says so ("wrote <out><detail>"), then calls `written`.
void write_frame(const FrameJob& frame, const Image& image, const std::string& detail = "");

// One frame in bands of rows, one per rank (multiples of 16 rows), gathered on rank 0,
// which writes it (write_frame). Returns the exit code for every rank; an input error is
// printed once, by rank 0.
int render_split_frame_over_ranks(const MpiJob& job, DeviceGroup& devices, const FrameJob& frame);

}  // namespace phongcl::tool
