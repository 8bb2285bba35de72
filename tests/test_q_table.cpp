#include "support.hpp"

#include <rlpg/q_table.hpp>

#include <cstdint>
#include <thread>
#include <vector>

TEST_CASE("the harmonic rate makes an entry the running mean of its targets", "[q_table]") {
    rlpg::QTable<16> table(3, 5.0f);
    CHECK(table.value(1, 4) == 5.0f);
    const float targets[] = {2.0f, 4.0f, 9.0f, 1.0f};
    for (const float t : targets) {
        table.update(1, 4, t, rlpg::LearningRate::harmonic());
    }
    CHECK(table.value(1, 4) == Approx(4.0f)); // the initial 5 is forgotten at the first visit
    CHECK(table.visits(1, 4) == 4);
    CHECK(table.visits(1, 5) == 0);
    CHECK(table.value(0, 4) == 5.0f);
}

TEST_CASE("a constant rate is an exponential moving average", "[q_table]") {
    rlpg::QTable<4> table(1, 0.0f);
    table.update(0, 2, 8.0f, rlpg::LearningRate::fixed(0.25f));
    CHECK(table.value(0, 2) == 2.0f);
    table.update(0, 2, 8.0f, rlpg::LearningRate::fixed(0.25f));
    CHECK(table.value(0, 2) == 3.5f);
    table.update(0, 2, 0.0f, rlpg::LearningRate::fixed(1.0f));
    CHECK(table.value(0, 2) == 0.0f);
}

TEST_CASE("visit counts saturate instead of wrapping", "[q_table]") {
    using Table = rlpg::QTable<4>;
    Table table(1);
    table.store(0, 0, 1.0f, Table::max_visits - 1);
    for (int i = 0; i < 3; ++i) {
        table.update(0, 0, 1.0f, rlpg::LearningRate::harmonic());
    }
    CHECK(table.visits(0, 0) == Table::max_visits);
    // Were the count to wrap, the rate would be 1 and the entry would jump to the target.
    table.update(0, 0, 1e6f, rlpg::LearningRate::harmonic());
    CHECK(table.value(0, 0) < 1.001f);
    CHECK(rlpg::LearningRate::harmonic()(Table::max_visits) > 0.0f);
}

TEST_CASE("a billion visits keep the count exact and the rate sane", "[q_table][hard]") {
    using Table = rlpg::QTable<4>;
    Table table(1);
    const std::uint32_t billion = 1'000'000'000u;
    table.store(0, 1, 2.0f, billion);
    for (int i = 0; i < 1000; ++i) {
        table.update(0, 1, 4.0f, rlpg::LearningRate::harmonic());
    }
    CHECK(table.visits(0, 1) == billion + 1000);
    // 1000 more targets among a billion move the running mean by about 2e-6.
    CHECK(table.value(0, 1) == Approx(2.0f + 2.0f * 1000.0f / float(billion)).epsilon(1e-6));
    CHECK(rlpg::LearningRate::harmonic()(billion) == Approx(1e-9f));
}

TEST_CASE("rows are cache-line aligned and changes are tracked", "[q_table]") {
    rlpg::QTable<10> table(4);
    CHECK(rlpg::QTable<10>::row_bytes() % 64 == 0);
    CHECK(table.bytes_used() >= 4 * rlpg::QTable<10>::row_bytes());
    CHECK_FALSE(table.take_changed(2));
    table.update(2, 9, 1.0f, rlpg::LearningRate::harmonic());
    CHECK(table.take_changed(2));
    CHECK_FALSE(table.take_changed(2));
    float row[10];
    table.read_row(2, row);
    CHECK(row[9] == 1.0f);
    CHECK(row[0] == 0.0f);
}

TEST_CASE("bad construction and bad targets", "[q_table]") {
    CHECK_THROWS_AS(rlpg::QTable<4>(0), std::invalid_argument);
    CHECK_THROWS_AS(rlpg::QTable<4>(1, -1.0f), std::invalid_argument);
    CHECK_THROWS_AS(rlpg::QTable<4>(1, NAN), std::invalid_argument);
    rlpg::QTable<4> table(1);
    CHECK_THROWS_AS(table.update(0, 0, NAN, {}), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(table.update(0, 0, -1.0f, {}), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(table.update(0, 4, 1.0f, {}), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(table.update(1, 0, 1.0f, {}), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(table.update(0, 0, 1.0f, rlpg::LearningRate::fixed(2.0f)),
                    rlpg_test::AssertionFailure);
}

TEST_CASE("threads hammering one row lose no update", "[q_table][threads]") {
    constexpr int threads = 4;
    constexpr int updates = 100000;
    rlpg::QTable<8> table(2);
    std::vector<std::thread> workers;
    for (int t = 0; t < threads; ++t) {
        workers.emplace_back([&table, t] {
            for (int i = 0; i < updates; ++i) {
                // Every thread writes entry 0; each also writes entries of its own and of
                // another thread's, so neighbouring entries of one cache line race too.
                table.update(0, 0, 3.0f, rlpg::LearningRate::harmonic());
                table.update(0, 1 + unsigned(t), 1.0f + float(t), rlpg::LearningRate::harmonic());
                table.update(0, 1 + unsigned((t + 1) % threads), 1.0f + float((t + 1) % threads),
                             rlpg::LearningRate::harmonic());
            }
        });
    }
    for (auto& w : workers) {
        w.join();
    }
    CHECK(table.visits(0, 0) == std::uint32_t(threads * updates));
    CHECK(table.value(0, 0) == 3.0f);
    for (int t = 0; t < threads; ++t) {
        CHECK(table.visits(0, 1 + unsigned(t)) == std::uint32_t(2 * updates));
        CHECK(table.value(0, 1 + unsigned(t)) == 1.0f + float(t));
    }
    CHECK(table.visits(1, 0) == 0);
}
