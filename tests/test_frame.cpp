#include "support.hpp"

#include <rlpg/frame.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace {
template <class Float>
std::vector<glm::vec<3, Float>> hard_normals() {
    using V = glm::vec<3, Float>;
    const Float tiny = std::numeric_limits<Float>::epsilon();
    std::vector<V> normals{V(0, 0, 1),     V(0, 0, -1),   V(1, 0, 0),     V(0, 1, 0),
                           V(-1, 0, 0),    V(0, -1, 0),   V(tiny, 0, -1), V(0, tiny, -1),
                           V(1, 0, -0.0f), V(1, 0, tiny), V(1, 0, -tiny), V(tiny, tiny, -1)};
    rlpg_test::Random random(7);
    for (int i = 0; i < 2000; ++i) {
        const Float z = Float(2) * Float(random.uniform()) - 1;
        const Float phi = Float(6.283185307179586) * Float(random.uniform());
        const Float r = std::sqrt(std::max(Float(0), 1 - z * z));
        normals.push_back(V(r * std::cos(phi), r * std::sin(phi), z));
    }
    for (V& n : normals) {
        n = glm::normalize(n);
    }
    return normals;
}
} // namespace

TEMPLATE_TEST_CASE("Duff's frame is orthonormal and right-handed for every normal", "[frame]",
                   float, double) {
    const TestType tolerance = 8 * std::numeric_limits<TestType>::epsilon();
    for (const auto& n : hard_normals<TestType>()) {
        const auto frame = rlpg::Frame<TestType>::from_normal(n);
        CHECK(std::abs(glm::length(frame.s) - 1) < tolerance);
        CHECK(std::abs(glm::length(frame.t) - 1) < tolerance);
        CHECK(std::abs(glm::dot(frame.s, frame.t)) < tolerance);
        CHECK(std::abs(glm::dot(frame.s, frame.n)) < tolerance);
        CHECK(std::abs(glm::dot(frame.t, frame.n)) < tolerance);
        CHECK(glm::length(glm::cross(frame.s, frame.t) - frame.n) < tolerance);
    }
}

TEST_CASE("the frame is exact at n = -z and n = +z", "[frame]") {
    const auto down = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, -1));
    CHECK(down.s == glm::vec3(1, 0, 0));
    CHECK(down.t == glm::vec3(0, -1, 0));
    const auto up = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, 1));
    CHECK(up.s == glm::vec3(1, 0, 0));
    CHECK(up.t == glm::vec3(0, 1, 0));
}

TEMPLATE_TEST_CASE("to_world inverts to_local", "[frame]", float, double) {
    using V = glm::vec<3, TestType>;
    rlpg_test::Random random(11);
    for (const auto& n : hard_normals<TestType>()) {
        const auto frame = rlpg::Frame<TestType>::from_normal(n);
        const V v(TestType(random.uniform()) - TestType(0.5), TestType(random.uniform()),
                  TestType(random.uniform()) - 1);
        CHECK(glm::length(frame.to_world(frame.to_local(v)) - v) <
              32 * std::numeric_limits<TestType>::epsilon());
        CHECK(glm::length(frame.to_local(n) - V(0, 0, 1)) <
              8 * std::numeric_limits<TestType>::epsilon());
    }
}

TEST_CASE("a nearly unit normal is renormalized - a bad one asserts", "[frame]") {
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0.0f, 0.0f, 1.005f));
    CHECK(frame.n == glm::vec3(0, 0, 1));
    CHECK_THROWS_AS(rlpg::Frame<float>::from_normal(glm::vec3(0.0f, 0.0f, 2.0f)),
                    rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(rlpg::Frame<float>::from_normal(glm::vec3(0.0f)), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(rlpg::Frame<float>::from_normal(glm::vec3(NAN, 0.0f, 1.0f)),
                    rlpg_test::AssertionFailure);
}
