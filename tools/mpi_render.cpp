#include "mpi_render.hpp"

#include <algorithm>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <set>
#include <vector>

#ifdef PHONGCL_HAVE_MPI
#include <mpi.h>
#endif

namespace phongcl::tool {

namespace {

// Whether mpirun started this process (Open MPI's or a PMIx launcher's environment).
bool started_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr;
}

}  // namespace

#ifdef PHONGCL_HAVE_MPI

MpiJob::MpiJob(int& argc, char**& argv) {
  if (!started_by_mpirun()) return;
  // Funneled: the tool has threads of its own (loading, saving, PoCL's), but only the
  // main thread calls MPI.
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  initialized_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiJob::~MpiJob() {
  if (initialized_) MPI_Finalize();
}

int render_frames_over_ranks(const MpiJob& job, DeviceGroup& devices,
                             const SequenceOptions& sequence) {
  // Rank 0's window: [0] frames taken so far, [1] 1 once a frame has failed. Atomic
  // fetch-and-add hands out each frame once.
  long* shared = nullptr;
  MPI_Win window;
  MPI_Win_allocate(job.rank() == 0 ? MPI_Aint(2 * sizeof(long)) : 0, sizeof(long), MPI_INFO_NULL,
                   MPI_COMM_WORLD, &shared, &window);
  if (job.rank() == 0) shared[0] = shared[1] = 0;
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Win_lock_all(0, window);
  // Each rank runs one sequence (loading its next frame while it shades one and writes
  // the one before), taking frame numbers from the counter; none once a rank has failed.
  const long one = 1;
  std::mutex mutex;
  std::set<int> unfinished;  // taken and not yet written
  int frames_done = 0;
  SequenceOptions shared_out = sequence;
  shared_out.next_frame = [&]() -> int {
    long taken = 0, failed = 0;
    MPI_Fetch_and_op(&one, &taken, MPI_LONG, 0, 0, MPI_SUM, window);
    MPI_Fetch_and_op(&one, &failed, MPI_LONG, 0, 1, MPI_NO_OP, window);  // a read
    MPI_Win_flush(0, window);
    const long frame = sequence.first_frame + taken;
    if (failed != 0 || frame > sequence.last_frame) return sequence.last_frame + 1;
    std::lock_guard<std::mutex> lock(mutex);
    unfinished.insert(int(frame));
    return int(frame);
  };
  shared_out.frame_written = [&](int frame, const Image& image, const ShadeStats& stats) {
    if (sequence.frame_written) sequence.frame_written(frame, image, stats);
    std::lock_guard<std::mutex> lock(mutex);
    unfinished.erase(frame);
    ++frames_done;
  };
  int failed_frame = INT_MAX;
  std::string message;
  try {
    render_sequence(devices, shared_out);
  } catch (const Error& error) {
    // The frame that failed is the first this rank took and did not write.
    failed_frame = unfinished.empty() ? sequence.first_frame : *unfinished.begin();
    message = error.what();
    MPI_Accumulate(&one, 1, MPI_LONG, 0, 1, 1, MPI_LONG, MPI_SUM, window);
    MPI_Win_flush(0, window);
  }
  MPI_Win_unlock_all(window);
  MPI_Win_free(&window);

  int first_failure = INT_MAX, total = 0;
  MPI_Allreduce(&failed_frame, &first_failure, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  MPI_Reduce(&frames_done, &total, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
  if (first_failure != INT_MAX) {
    if (failed_frame == first_failure) std::fprintf(stderr, "phongcl: %s\n", message.c_str());
    return 1;
  }
  std::vector<int> per_rank(std::size_t(job.size()), 0);
  MPI_Gather(&frames_done, 1, MPI_INT, per_rank.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (job.rank() == 0) {
    std::string counts;
    for (int count : per_rank) counts += (counts.empty() ? "" : ", ") + std::to_string(count);
    std::printf("wrote %d frames: %s (%d ranks, frames per rank: %s)\n", total,
                sequence.out_pattern.c_str(), job.size(), counts.c_str());
  }
  return 0;
}

int render_split_frame_over_ranks(const MpiJob& job, DeviceGroup& devices,
                                  const std::string& gbuffer_path, const std::string& scene_path,
                                  const std::string& out, const ShadeOptions& options,
                                  const SaveOptions& save, const Limits& limits,
                                  const std::function<void(const Image&)>& written) {
  // Every rank reads the inputs (a shared file system) and shades its band; an input
  // error is the same on every rank, so rank 0 alone reports it.
  Scene scene;
  GBuffer gbuffer;
  Image band_image;
  std::string message;
  int first_row = 0, rows = 0;
  try {
    scene = load_scene(scene_path, limits);
    gbuffer = load_gbuffer(gbuffer_path, limits, colour_passes_used(scene));
    // Bands of whole 16-row steps (whole culling tiles and vectors), the rest to the last.
    const int steps = (gbuffer.height + 15) / 16;
    first_row = std::min(gbuffer.height, steps * job.rank() / job.size() * 16);
    const int end_row = job.rank() + 1 == job.size()
                            ? gbuffer.height
                            : std::min(gbuffer.height, steps * (job.rank() + 1) / job.size() * 16);
    rows = end_row - first_row;
    validate_material_indices(gbuffer, scene.materials.size());  // names the frame's pixel
    band_image = devices.shade(gbuffer.rows(first_row, rows), scene, options);
  } catch (const Error& error) {
    message = error.what();
  }
  int failed = message.empty() ? 0 : 1, any_failed = 0;
  MPI_Allreduce(&failed, &any_failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (any_failed != 0) {
    // The lowest failing rank speaks (rank 0 for an input error).
    int failing_rank = failed ? job.rank() : INT_MAX, lowest = INT_MAX;
    MPI_Allreduce(&failing_rank, &lowest, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (job.rank() == lowest) std::fprintf(stderr, "phongcl: %s\n", message.c_str());
    return 1;
  }

  // Gather the bands channel by channel into rank 0's image.
  const std::size_t band_pixels = std::size_t(rows) * std::size_t(gbuffer.width);
  std::vector<int> counts(std::size_t(job.size())), offsets(std::size_t(job.size()));
  const int count = int(band_pixels), offset = first_row * gbuffer.width;
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Gather(&offset, 1, MPI_INT, offsets.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  Image image;
  if (job.rank() == 0) {
    image.width = gbuffer.width;
    image.height = gbuffer.height;
    image.channels = band_image.channels;
    image.planes.resize(image.channels.size() * image.pixel_count());
  }
  for (std::size_t c = 0; c < band_image.channels.size(); ++c) {
    MPI_Gatherv(band_image.plane(c), count, MPI_FLOAT, job.rank() == 0 ? image.plane(c) : nullptr,
                counts.data(), offsets.data(), MPI_FLOAT, 0, MPI_COMM_WORLD);
  }
  int status = 0;
  if (job.rank() == 0) {
    try {
      save_image(image, out, save);
      std::printf("wrote %s (%d ranks, bands of", out.c_str(), job.size());
      for (int c : counts) std::printf(" %d", c / std::max(1, gbuffer.width));
      std::printf(" rows)\n");
      if (written) written(image);
    } catch (const Error& error) {
      std::fprintf(stderr, "phongcl: %s\n", error.what());
      status = 1;
    }
  }
  MPI_Bcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return status;
}

#else  // without MPI: one process, never a job of several ranks

MpiJob::MpiJob(int&, char**&) {
  if (started_by_mpirun()) {
    std::fprintf(stderr,
                 "phongcl: started by mpirun, but built without MPI (install "
                 "libopenmpi-dev and build again); running as one process\n");
  }
}

MpiJob::~MpiJob() = default;

int render_frames_over_ranks(const MpiJob&, DeviceGroup&, const SequenceOptions&) { return 1; }

int render_split_frame_over_ranks(const MpiJob&, DeviceGroup&, const std::string&,
                                  const std::string&, const std::string&, const ShadeOptions&,
                                  const SaveOptions&, const Limits&,
                                  const std::function<void(const Image&)>&) {
  return 1;
}

#endif

}  // namespace phongcl::tool
