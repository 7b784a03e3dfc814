#include "mpi_render.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>
#include <vector>

#include "report.hpp"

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

void write_frame(const FrameJob& frame, const Image& image, const std::string& detail) {
  save_image(image, frame.out, frame.save);
  report_written("%s%s", frame.out.c_str(), detail.c_str());
  if (frame.written) frame.written(image, frame.out);
}

#ifdef PHONGCL_HAVE_MPI

MpiJob::MpiJob(int& argc, char**& argv) {
  if (!started_by_mpirun()) return;
  // Serialized: rank 0's frame dealer calls MPI from a thread of its own while the main
  // thread shades (the main thread makes no MPI call until the dealer has stopped).
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
  initialized_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (provided < MPI_THREAD_SERIALIZED && size_ > 1) {
    report_error(*this, "this MPI has no MPI_THREAD_SERIALIZED", MetBy::every_rank);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
}

MpiJob::~MpiJob() {
  if (initialized_) MPI_Finalize();
}

namespace {

// The frames a job has left, kept by rank 0: handed out one at a time, none once a frame
// has failed.
class FrameDealer {
 public:
  FrameDealer(int first, int last) : next_(first), last_(last) {}
  int take() {
    std::lock_guard<std::mutex> lock(mutex_);
    return failed_ || next_ > last_ ? last_ + 1 : next_++;
  }
  void fail() {
    std::lock_guard<std::mutex> lock(mutex_);
    failed_ = true;
  }

 private:
  std::mutex mutex_;
  int next_, last_;
  bool failed_ = false;
};

// Messages between the ranks and rank 0's dealer.
enum Tag : int { kAskForFrame = 1, kFrame = 2, kRankDone = 3 };

// Rank 0's dealer thread: answers every other rank's requests until each has said it is
// done. Point-to-point messages rather than a one-sided counter: Open MPI's one-sided
// windows need RDMA hardware (or UCX) between hosts, messages work over plain TCP. It
// polls every millisecond instead of blocking, which would spin a core the shading needs.
void serve_frames(MPI_Comm comm, int ranks, FrameDealer& dealer) {
  for (int done = 0; done < ranks - 1;) {
    int message = 0, arrived = 0;
    MPI_Status status;
    MPI_Request request;
    MPI_Irecv(&message, 1, MPI_INT, MPI_ANY_SOURCE, MPI_ANY_TAG, comm, &request);
    while (MPI_Test(&request, &arrived, &status), !arrived) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (status.MPI_TAG == kAskForFrame) {
      int frame = dealer.take();
      MPI_Send(&frame, 1, MPI_INT, status.MPI_SOURCE, kFrame, comm);
    } else {  // kRankDone, with 1 where that rank's frame failed
      if (message != 0) dealer.fail();
      ++done;
    }
  }
}

// Called by every rank once it has tried its part, with `failure` INT_MAX where it did not
// fail: whether any rank failed (every rank gets the same answer). The failing rank with
// the lowest `failure` (the frame it failed on, or its rank number) prints its `message`.
bool any_rank_failed(const MpiJob& job, int failure, const std::string& message) {
  int first = INT_MAX;
  MPI_Allreduce(&failure, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (first == INT_MAX) return false;
  if (failure == first) report_error(job, message);
  return true;
}

// This rank's band of a frame `height` rows tall: an equal share of the frame as
// split_rows cuts it (whole 16-row steps, the rest to the last rank).
RowBand band_of_rank(const MpiJob& job, int height) {
  return split_rows(height,
                    std::vector<double>(std::size_t(job.size()), 1.0))[std::size_t(job.rank())];
}

// Every rank's band (`rows` of the frame, its image `band`) gathered channel by channel into
// rank 0's image; the other ranks' stays empty. `counts`: the pixels of each rank's band.
Image gather_bands(const MpiJob& job, const Image& band, int width, int height, const RowBand& rows,
                   std::vector<int>& counts) {
  counts.assign(std::size_t(job.size()), 0);
  std::vector<int> offsets(std::size_t(job.size()));
  const int count = rows.rows * width, offset = rows.first_row * width;
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Gather(&offset, 1, MPI_INT, offsets.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  Image image;
  if (job.rank() == 0) {
    image.width = width;
    image.height = height;
    image.channels = band.channels;
    image.planes.resize(image.channels.size() * image.pixel_count());
  }
  for (std::size_t c = 0; c < band.channels.size(); ++c) {
    MPI_Gatherv(band.plane(c), count, MPI_FLOAT, job.rank() == 0 ? image.plane(c) : nullptr,
                counts.data(), offsets.data(), MPI_FLOAT, 0, MPI_COMM_WORLD);
  }
  return image;
}

}  // namespace

int render_frames_over_ranks(const MpiJob& job, DeviceGroup& devices,
                             const SequenceOptions& sequence) {
  // Each rank runs one sequence (loading its next frame while it shades one and writes
  // the one before), taking frame numbers from rank 0's dealer as it needs them.
  MPI_Comm comm;
  MPI_Comm_dup(MPI_COMM_WORLD, &comm);
  FrameDealer dealer(sequence.first_frame, sequence.last_frame);
  std::thread dealer_thread;
  if (job.rank() == 0)
    dealer_thread = std::thread(serve_frames, comm, job.size(), std::ref(dealer));

  std::mutex mutex;
  std::set<int> unfinished;  // taken and not yet written
  int frames_done = 0;
  SequenceOptions shared_out = sequence;
  shared_out.next_frame = [&]() -> int {
    int frame = 0;
    if (job.rank() == 0) {
      frame = dealer.take();
    } else {
      const int nothing = 0;
      MPI_Send(&nothing, 1, MPI_INT, 0, kAskForFrame, comm);
      MPI_Recv(&frame, 1, MPI_INT, 0, kFrame, comm, MPI_STATUS_IGNORE);
    }
    if (frame > sequence.last_frame) return frame;
    std::lock_guard<std::mutex> lock(mutex);
    unfinished.insert(frame);
    return frame;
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
  } catch (const std::exception& error) {  // any failure: the dealer must still be told
    // The frame that failed is the first this rank took and did not write.
    failed_frame = unfinished.empty() ? sequence.first_frame : *unfinished.begin();
    message = error.what();
  }
  const int failed = failed_frame == INT_MAX ? 0 : 1;
  if (job.rank() == 0) {
    if (failed != 0) dealer.fail();
    dealer_thread.join();
  } else {
    MPI_Send(&failed, 1, MPI_INT, 0, kRankDone, comm);
  }
  MPI_Comm_free(&comm);

  if (any_rank_failed(job, failed_frame, message)) return 1;
  int total = 0;
  MPI_Reduce(&frames_done, &total, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
  std::vector<int> per_rank(std::size_t(job.size()), 0);
  MPI_Gather(&frames_done, 1, MPI_INT, per_rank.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (job.rank() == 0) {
    std::string counts;
    for (int count : per_rank) counts += (counts.empty() ? "" : ", ") + std::to_string(count);
    report_written("%d frames: %s (%d ranks, frames per rank: %s)", total,
                   sequence.out_pattern.c_str(), job.size(), counts.c_str());
  }
  return 0;
}

int render_split_frame_over_ranks(const MpiJob& job, DeviceGroup& devices, const FrameJob& frame) {
  // Every rank reads the scene and its band's rows of the G-buffer (a shared file system)
  // and shades them. An error in the whole file is met by every rank; the lowest failing
  // rank reports it, which for an error in some rows is the one whose band holds the first.
  Image band;
  std::string message;
  int width = 0, height = 0;
  RowBand rows;
  try {
    const Scene scene = load_scene(frame.scene_path, frame.limits);
    std::tie(width, height) = gbuffer_size(frame.gbuffer_path, frame.limits);
    rows = band_of_rank(job, height);
    // The shade checks the band's material indices, naming pixels by their frame row.
    band = devices.shade(load_gbuffer_rows(frame.gbuffer_path, rows.first_row, rows.rows,
                                           frame.limits, colour_passes_used(scene)),
                         scene, frame.shade);
  } catch (const Error& error) {
    message = error.what();
  }
  // The lowest failing rank speaks (rank 0 for an input error).
  if (any_rank_failed(job, message.empty() ? INT_MAX : job.rank(), message)) return 1;

  std::vector<int> counts;
  const Image image = gather_bands(job, band, width, height, rows, counts);
  int status = 0;
  if (job.rank() == 0) {
    std::string bands = " (" + std::to_string(job.size()) + " ranks, bands of";
    for (int c : counts) bands += " " + std::to_string(c / std::max(1, width));
    try {
      write_frame(frame, image, bands + " rows)");
    } catch (const Error& error) {
      report_error(job, error.what());
      status = 1;
    }
  }
  MPI_Bcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return status;
}

#else  // without MPI: one process, never a job of several ranks

MpiJob::MpiJob(int&, char**&) {
  if (started_by_mpirun()) {
    report_error(*this,
                 "started by mpirun, but built without MPI (install libopenmpi-dev and build "
                 "again); running as one process");
  }
}

MpiJob::~MpiJob() = default;

int render_frames_over_ranks(const MpiJob&, DeviceGroup&, const SequenceOptions&) { return 1; }

int render_split_frame_over_ranks(const MpiJob&, DeviceGroup&, const FrameJob&) { return 1; }

#endif

}  // namespace phongcl::tool
