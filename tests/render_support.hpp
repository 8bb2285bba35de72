#pragma once
// What the tracer's tests share: a small, reproducible render.

#include <string>

#include "render.hpp"
#include "scene.hpp"

namespace rlpg_test {

inline pt::RenderResult tiny_render(pt::Scene scene, const std::string& strategy, int spp,
                                    int width, int height,
                                    rlpg::UpdateRule rule = rlpg::UpdateRule::expected_sarsa) {
    scene.width = width;
    scene.height = height;
    pt::RenderSettings settings;
    settings.strategy = pt::parse_strategy(strategy);
    settings.spp = spp;
    settings.threads = 2;
    // The same image on every run, so that a statistical check either always or never fails.
    settings.deterministic = true;
    settings.guide.rule = rule;
    return pt::render(scene, settings);
}

} // namespace rlpg_test
