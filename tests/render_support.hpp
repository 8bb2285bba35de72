#pragma once
// What the tracer's tests share: a small, reproducible render.

#include <string>
#include <utility>

#include "render.hpp"
#include "scene.hpp"

namespace rlpg_test {

/// Settings for a small render of the strategy: two threads, deterministic, so that a
/// statistical check either always or never fails.
inline pt::RenderSettings tiny_settings(const std::string& strategy, int spp) {
    pt::RenderSettings settings;
    settings.strategy = pt::parse_strategy(strategy);
    settings.spp = spp;
    settings.threads = 2;
    settings.deterministic = true;
    return settings;
}

inline pt::RenderResult tiny_render(pt::Scene scene, const pt::RenderSettings& settings, int width,
                                    int height) {
    scene.width = width;
    scene.height = height;
    return pt::render(scene, settings);
}

inline pt::RenderResult tiny_render(pt::Scene scene, const std::string& strategy, int spp,
                                    int width, int height,
                                    rlpg::UpdateRule rule = rlpg::UpdateRule::expected_sarsa) {
    pt::RenderSettings settings = tiny_settings(strategy, spp);
    settings.guide.rule = rule;
    return tiny_render(std::move(scene), settings, width, height);
}

} // namespace rlpg_test
