// A parallel loop for the stages' independent per-item work (contacts' pairs, sweeps' projections): body(k)
// for k in [0, n) on up to `threads` threads, taking items in order as each thread frees up. Results must
// be written per k by the body; the first exception a body throws is rethrown after every thread joined.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace asmplan {

template <class F>
void parallel_for(std::size_t n, int threads, F body) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    try {
      for (std::size_t k; (k = next.fetch_add(1)) < n;) body(k);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = n;   // the other threads stop at their next item
    }
  };
  threads = static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), n)));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace asmplan
