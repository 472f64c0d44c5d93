// Slots of work computed once by whichever thread claims them first (a part's box tree, a fastener's
// first placement, a pair's short-sweep set-up): the planning thread and one thread working ahead of it.
// A slot goes 0 (free) -> 1 (claimed, being computed) -> 2 (ready); work that fails gives its slot back.
#pragma once
#include <atomic>
#include <cstddef>
#include <memory>
#include <thread>

namespace asmplan {

class ClaimSlots {
 public:
  explicit ClaimSlots(std::size_t n = 0) : n_(n), state_(new std::atomic<int>[n]) {
    for (std::size_t k = 0; k < n; ++k) state_[k].store(0);
  }
  std::size_t size() const { return n_; }
  // Runs f() for slot k on this thread unless another thread has claimed it; false when one had.
  template <class F>
  bool claim_and_run(std::size_t k, F f) {
    int none = 0;
    if (!state_[k].compare_exchange_strong(none, 1)) return false;
    try {
      f();
    } catch (...) {
      state_[k].store(0, std::memory_order_release);   // free again: the other thread may compute it
      throw;
    }
    state_[k].store(2, std::memory_order_release);
    return true;
  }
  // Slot k ready on return: computed here with f() when free, else waited for while another thread has it.
  template <class F>
  void ensure(std::size_t k, F f) {
    while (state_[k].load(std::memory_order_acquire) != 2 && !claim_and_run(k, f)) std::this_thread::yield();
  }

 private:
  std::size_t n_;
  std::unique_ptr<std::atomic<int>[]> state_;
};

}  // namespace asmplan
