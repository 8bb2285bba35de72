#pragma once
/// @file
/// The Q-table: one row of `Columns` entries per state, each entry a value and its visit count
/// packed into one 64-bit atomic, so that one compare-and-swap updates both: no update is lost
/// and the learning rate always matches the count it was computed from. A row's change flag
/// tells the refresh which rows to rebuild; the flag's store-buffering pattern needs
/// sequential consistency on both sides (docs/design.md, Concurrency contract).
///
/// Concurrency: update(), value(), visits(), read_row() and take_changed() from any number of
/// threads; a row read while others write sees each entry before or after any one update,
/// never torn, but not one consistent row. Construction, move and destruction alone.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <stdexcept>

#include "rlpg/assert.hpp"
#include "rlpg/detail/prefetch.hpp"

namespace rlpg {

/// How far an update moves an entry towards its target.
struct LearningRate {
    /// 0 selects the harmonic rate 1 / (1 + visits): the entry is the running mean of its
    /// targets. A value in (0, 1] is a constant rate: an exponential moving average.
    float constant = 0.0f;

    [[nodiscard]] static constexpr LearningRate harmonic() { return {}; }
    /// A constant rate in (0, 1]. fixed(0), a table that never learns, and fixed(NaN) are
    /// invalid (valid() is false, the guide refuses them) rather than taken for harmonic().
    [[nodiscard]] static constexpr LearningRate fixed(float rate) {
        return {rate > 0.0f ? rate : -1.0f};
    }
    [[nodiscard]] constexpr bool valid() const { return constant >= 0.0f && constant <= 1.0f; }
    [[nodiscard]] constexpr float operator()(std::uint32_t visits) const {
        return constant > 0.0f ? constant : 1.0f / (1.0f + float(visits));
    }
};

/// @tparam Columns entries per row (the number of direction patches), at least 1.
template <unsigned Columns>
class QTable {
    static_assert(Columns > 0, "a Q-table row needs at least one column");

  public:
    static constexpr unsigned columns = Columns;
    /// Visit counts saturate here instead of wrapping (a wrap would reset the rate to 1).
    static constexpr std::uint32_t max_visits = std::numeric_limits<std::uint32_t>::max();

    /// Throws std::invalid_argument, naming the argument, for zero states or a negative or
    /// non-finite initial value.
    QTable(std::size_t states, float initial_value = 0.0f) : states_(states) {
        if (states == 0) {
            throw std::invalid_argument("rlpg::QTable: zero states");
        }
        if (!(initial_value >= 0.0f) || !std::isfinite(initial_value)) {
            throw std::invalid_argument("rlpg::QTable: initial_value must be finite and >= 0");
        }
        rows_.reset(new Row[states]);
        const std::uint64_t initial = pack(initial_value, 0);
        for (std::size_t s = 0; s < states; ++s) {
            for (auto& entry : rows_[s].entries) {
                entry.store(initial, std::memory_order_relaxed);
            }
        }
        changed_.reset(new std::atomic<std::uint8_t>[states]);
        for (std::size_t s = 0; s < states; ++s) {
            changed_[s].store(0, std::memory_order_relaxed);
        }
    }

    [[nodiscard]] std::size_t states() const { return states_; }

    [[nodiscard]] float value(std::size_t state, unsigned column) const {
        return unpack_value(entry(state, column).load(std::memory_order_relaxed));
    }
    [[nodiscard]] std::uint32_t visits(std::size_t state, unsigned column) const {
        return unpack_visits(entry(state, column).load(std::memory_order_relaxed));
    }
    /// Copies the row's values into values[0 .. Columns), and its visit counts into visits
    /// unless that is null.
    void read_row(std::size_t state, float* values, std::uint32_t* visits = nullptr) const {
        RLPG_ASSERT(state < states_, "state out of range");
        for (unsigned k = 0; k < Columns; ++k) {
            // seq_cst: see "Change flags" above.
            const std::uint64_t packed = rows_[state].entries[k].load(std::memory_order_seq_cst);
            values[k] = unpack_value(packed);
            if (visits) {
                visits[k] = unpack_visits(packed);
            }
        }
    }

    /// Moves entry (state, column) towards `target` by rate(visits) with one CAS loop and
    /// returns the value it stored. The target must be finite and >= 0: screening data is the
    /// caller's job (the guide does it), so a bad target here is a programmer error.
    float update(std::size_t state, unsigned column, float target, LearningRate rate) {
        RLPG_ASSERT(target >= 0.0f && std::isfinite(target), "Q target must be finite and >= 0");
        RLPG_ASSERT(rate.valid(), "learning rate outside [0, 1]");
        std::atomic<std::uint64_t>& e = entry(state, column);
        std::uint64_t old = e.load(std::memory_order_relaxed);
        float stored;
        std::uint64_t desired;
        do {
            const float q = unpack_value(old);
            const std::uint32_t n = unpack_visits(old);
            // q + a (t - q) stays exactly t for a constant target, unlike (1 - a) q + a t.
            stored = q + rate(n) * (target - q);
            desired = pack(stored, n == max_visits ? n : n + 1);
        } while (!e.compare_exchange_weak(old, desired, std::memory_order_seq_cst,
                                          std::memory_order_relaxed));
        mark_changed(state);
        return stored;
    }

    /// Marks the row for the next refresh, as an update does: for what the guide keeps beside
    /// the row and snapshots with it (the state's share), written before the call.
    void mark_changed(std::size_t state) {
        // Check first, so that a row updated again and again does not keep its flag's cache
        // line bouncing between cores; seq_cst: see "Change flags" above.
        if (!changed_[state].load(std::memory_order_seq_cst)) {
            changed_[state].store(1, std::memory_order_seq_cst);
        }
    }

    /// Starts loading an entry's cache line for a coming update.
    void prefetch(std::size_t state, unsigned column) const {
        detail::prefetch(&entry(state, column), sizeof(std::uint64_t), true);
    }

    /// True if the row was updated since the last call for this state; clears the mark.
    bool take_changed(std::size_t state) {
        RLPG_ASSERT(state < states_, "state out of range");
        return changed_[state].exchange(0, std::memory_order_seq_cst) != 0;
    }

    /// Whether the row was updated since its last take_changed(), without clearing the mark:
    /// for statistics (it may be out of date by the time it returns).
    [[nodiscard]] bool changed(std::size_t state) const {
        RLPG_ASSERT(state < states_, "state out of range");
        return changed_[state].load(std::memory_order_relaxed) != 0;
    }

    /// Sets an entry directly, visits included: for loading a saved table and for tests.
    void store(std::size_t state, unsigned column, float value, std::uint32_t visits) {
        entry(state, column).store(pack(value, visits), std::memory_order_seq_cst);
        changed_[state].store(1, std::memory_order_seq_cst);
    }

    [[nodiscard]] std::size_t bytes_used() const {
        return sizeof(*this) + states_ * (sizeof(Row) + sizeof(std::atomic<std::uint8_t>));
    }
    [[nodiscard]] static constexpr std::size_t row_bytes() { return sizeof(Row); }

  private:
    static_assert(std::atomic<std::uint64_t>::is_always_lock_free,
                  "QTable needs lock-free 64-bit atomics");
    struct alignas(64) Row {
        std::atomic<std::uint64_t> entries[Columns];
    };

    static std::uint64_t pack(float value, std::uint32_t visits) {
        std::uint32_t bits;
        std::memcpy(&bits, &value, sizeof bits);
        return std::uint64_t(visits) << 32 | bits;
    }
    static float unpack_value(std::uint64_t packed) {
        const auto bits = std::uint32_t(packed);
        float value;
        std::memcpy(&value, &bits, sizeof value);
        return value;
    }
    static std::uint32_t unpack_visits(std::uint64_t packed) { return std::uint32_t(packed >> 32); }

    std::atomic<std::uint64_t>& entry(std::size_t state, unsigned column) const {
        RLPG_ASSERT(state < states_ && column < Columns, "Q-table index out of range");
        return rows_[state].entries[column];
    }

    std::size_t states_;
    std::unique_ptr<Row[]> rows_;
    std::unique_ptr<std::atomic<std::uint8_t>[]> changed_;
};

} // namespace rlpg
