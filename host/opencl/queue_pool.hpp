#pragma once

#include <mutex>
#include <vector>

#include "opencl.hpp"

namespace phongcl {

// Command queues of one device, lent one per shade: concurrent shades on one Context each
// get their own queue, so they run side by side instead of waiting for each other. A queue
// is created only when every existing one is lent out, so the pool grows to the largest
// number of concurrent callers and no further.
class QueuePool {
 public:
  // Creates the first queue at once, so that a device that cannot make one fails here.
  QueuePool(cl::Context context, cl::Device device);

  class Lease {
   public:
    Lease(QueuePool& pool, cl::CommandQueue queue) : pool_(&pool), queue_(std::move(queue)) {}
    ~Lease() { pool_->give_back(std::move(queue_)); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    cl::CommandQueue& queue() { return queue_; }

   private:
    QueuePool* pool_;
    cl::CommandQueue queue_;
  };

  Lease lend();

 private:
  void give_back(cl::CommandQueue queue);
  cl::CommandQueue create_queue() const;

  cl::Context context_;
  cl::Device device_;
  std::mutex mutex_;
  std::vector<cl::CommandQueue> idle_;  // guarded by mutex_
};

}  // namespace phongcl
