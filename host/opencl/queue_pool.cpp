#include "queue_pool.hpp"

#include <phongcl/error.hpp>

namespace phongcl {

QueuePool::QueuePool(cl::Context context, cl::Device device)
    : context_(std::move(context)), device_(std::move(device)) {
  idle_.push_back(create_queue());
}

cl::CommandQueue QueuePool::create_queue() const {
  try {
    // Profiling is on for detail::time_kernel, which reads kernel start and end times.
    return cl::CommandQueue(context_, device_, CL_QUEUE_PROFILING_ENABLE);
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "creating a command queue");
  }
}

QueuePool::Lease QueuePool::lend() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!idle_.empty()) {
      cl::CommandQueue queue = std::move(idle_.back());
      idle_.pop_back();
      return Lease(*this, std::move(queue));
    }
  }
  return Lease(*this, create_queue());
}

void QueuePool::give_back(cl::CommandQueue queue) {
  std::lock_guard<std::mutex> lock(mutex_);
  idle_.push_back(std::move(queue));
}

}  // namespace phongcl
