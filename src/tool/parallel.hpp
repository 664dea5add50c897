// The tools' one thread pool: fn(i, worker) for every item i in [0, n), handed out in increasing
// order from a shared counter. `worker` names the thread, so that fn can reuse its own buffers
// (a flight log) from item to item; which worker flies an item depends on timing, so fn's result
// must depend on i alone. An exception in fn reaches the caller: an exception leaving a
// std::thread's function would end the program (std::terminate), so a worker catches it, the
// pool stops handing out items and the first one is rethrown after the join.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace helicontrol::tool {

/// Keeps the first exception of a pool's workers for the calling thread.
class WorkerFailure {
 public:
  void keep(std::exception_ptr e) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!first_) first_ = std::move(e);
  }
  void rethrow() const {
    if (first_) std::rethrow_exception(first_);
  }

 private:
  std::mutex mutex_;
  std::exception_ptr first_;
};

/// Runs fn(i, worker) for i in [0, n) on up to `threads` threads, each i exactly once (after an
/// exception, the items not yet started are skipped and the exception is rethrown here), worker
/// in [0, threads). Returns the number of workers used.
template <typename Fn> int parallel_for_workers(int n, int threads, Fn&& fn) {
  threads = std::max(1, std::min(threads, n));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) fn(i, 0);
    return 1;
  }
  std::atomic<int> next{0};
  WorkerFailure failure;
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        for (int i = next.fetch_add(1); i < n; i = next.fetch_add(1)) fn(i, t);
      } catch (...) {
        next.store(n);
        failure.keep(std::current_exception());
      }
    });
  for (std::thread& th : pool) th.join();
  failure.rethrow();
  return threads;
}

/// parallel_for_workers for an fn(i) that needs no buffers of its own.
template <typename Fn> void parallel_for(int n, int threads, Fn&& fn) {
  parallel_for_workers(n, threads, [&fn](int i, int /*worker*/) { fn(i); });
}

}  // namespace helicontrol::tool
