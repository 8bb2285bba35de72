#pragma once
/// @file
/// A relaxed event counter.

#include <atomic>
#include <cstdint>

namespace rlpg::detail {

/// Counts events from any number of threads, relaxed. It moves with its owner, as std::atomic
/// does not, and keeps a cache line of its own, so that the threads that bump it now and then
/// do not slow down those that read its neighbours.
class alignas(64) Counter {
  public:
    Counter() = default;
    Counter(Counter&& other) noexcept : n_(other.load()) {}
    Counter& operator=(Counter&& other) noexcept {
        n_.store(other.load(), std::memory_order_relaxed);
        return *this;
    }
    void add(std::uint64_t k = 1) { n_.fetch_add(k, std::memory_order_relaxed); }
    void subtract(std::uint64_t k = 1) { n_.fetch_sub(k, std::memory_order_relaxed); }
    [[nodiscard]] std::uint64_t load() const { return n_.load(std::memory_order_relaxed); }

  private:
    std::atomic<std::uint64_t> n_{0};
};

} // namespace rlpg::detail
