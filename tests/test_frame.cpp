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
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0.0f, 0.0f, 1.0004f));
    CHECK(frame.n == glm::vec3(0, 0, 1));
    CHECK_THROWS_AS(rlpg::Frame<float>::from_normal(glm::vec3(0.0f, 0.0f, 1.001f)),
                    rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(rlpg::Frame<float>::from_normal(glm::vec3(0.0f, 0.0f, 2.0f)),
                    rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(rlpg::Frame<float>::from_normal(glm::vec3(0.0f)), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(rlpg::Frame<float>::from_normal(glm::vec3(NAN, 0.0f, 1.0f)),
                    rlpg_test::AssertionFailure);
}

namespace {
/// The local direction a world direction has in the frame about(n, tangent), for the frame
/// tests below.
glm::vec3 local_in(const glm::vec3& n, const glm::vec3& tangent, const glm::vec3& w) {
    return rlpg::Frame<float>::about(n, tangent).to_local(w);
}
} // namespace

TEST_CASE("about() turns a fixed tangent about the normal: orthonormal, right-handed, and "
          "the same for either sign of a zero component",
          "[frame]") {
    const float tolerance = 8 * std::numeric_limits<float>::epsilon();
    rlpg_test::Random random(13);
    for (const glm::vec3& n : hard_normals<float>()) {
        // A tangent near the normal, none, and a tangent of a state about 30 degrees away.
        const glm::vec3 near = glm::normalize(n + glm::vec3(0.01f, -0.02f, 0.015f));
        const glm::vec3 other = glm::normalize(glm::cross(n, glm::vec3(0.3f, 0.5f, 0.8f)));
        for (const glm::vec3& tangent : {glm::vec3(0.0f), near, n, other}) {
            const auto f = rlpg::Frame<float>::about(n, tangent);
            CHECK(std::abs(glm::length(f.s) - 1) < tolerance);
            CHECK(std::abs(glm::dot(f.s, f.n)) < tolerance);
            CHECK(std::abs(glm::dot(f.t, f.n)) < tolerance);
            CHECK(glm::length(glm::cross(f.s, f.t) - f.n) < tolerance);
            CHECK(f.n == n);
        }
        CHECK(glm::length(rlpg::Frame<float>::about(n, other).s - other) < 4 * tolerance);
    }
    // n = (1, 0, +0) and (1, 0, -0), and tiny z of either sign: Duff's frame turns half a turn
    // between them, about() not at all.
    for (const float z : {1e-7f, 1e-20f}) {
        const glm::vec3 plus = glm::normalize(glm::vec3(1.0f, 0.0f, z));
        const glm::vec3 minus = glm::normalize(glm::vec3(1.0f, 0.0f, -z));
        const glm::vec3 w = glm::normalize(glm::vec3(0.6f, 0.3f, -0.2f));
        CHECK(glm::length(rlpg::Frame<float>::from_normal(plus).to_local(w) -
                          rlpg::Frame<float>::from_normal(minus).to_local(w)) > 0.5f);
        for (const glm::vec3& tangent : {glm::vec3(0.0f), glm::vec3(0, 1, 0)}) {
            CHECK(glm::length(local_in(plus, tangent, w) - local_in(minus, tangent, w)) < 1e-6f);
        }
    }
    const glm::vec3 w = glm::normalize(glm::vec3(0.6f, 0.3f, -0.2f));
    CHECK(local_in(glm::vec3(1, 0, 0.0f), glm::vec3(0.0f), w) ==
          local_in(glm::vec3(1, 0, -0.0f), glm::vec3(0.0f), w));
}

TEST_CASE("axis_tangent is the axis after the largest component, never near the vector",
          "[frame]") {
    using F = rlpg::Frame<float>;
    CHECK(F::axis_tangent(glm::vec3(1, 0, 0)) == glm::vec3(0, 1, 0));
    CHECK(F::axis_tangent(glm::vec3(0, -1, 0)) == glm::vec3(0, 0, 1));
    CHECK(F::axis_tangent(glm::vec3(0, 0, 1)) == glm::vec3(1, 0, 0));
    CHECK(F::axis_tangent(glm::vec3(0.6f, -0.8f, 0)) == glm::vec3(0, 0, 1));
    for (const glm::vec3& n : hard_normals<float>()) {
        CHECK(std::abs(glm::dot(F::axis_tangent(n), n)) <= std::sqrt(0.5f) + 1e-6f);
    }
}
