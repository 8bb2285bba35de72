#pragma once
// Spectra to linear sRGB, for Mitsuba's <spectrum> in an RGB renderer.
//
// The CIE 1931 2-degree colour-matching functions come from their analytic multi-lobe fit
// (Wyman, Sloan and Shirley, "Simple Analytic Approximations to the CIE XYZ Color Matching
// Functions", JCGT 2013), evaluated here rather than tabulated. A spectrum is integrated against
// them from 360 to 830 nm, taken to linear sRGB (the sRGB primaries' matrix), and divided channel
// by channel by what a flat spectrum of 1 gives: so a flat spectrum of c is rgb (c, c, c), for a
// reflectance and for an emitter's radiance alike.

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

namespace pt {

/// x-bar, y-bar and z-bar at a wavelength in nanometres (the fit's piecewise Gaussians).
[[nodiscard]] inline glm::dvec3 cie_1931(double nm) {
    // A Gaussian whose width differs on either side of its peak.
    const auto lobe = [nm](double peak, double below, double above) {
        const double t = (nm - peak) / (nm < peak ? below : above);
        return std::exp(-0.5 * t * t);
    };
    return {1.056 * lobe(599.8, 37.9, 31.0) + 0.362 * lobe(442.0, 16.0, 26.7) -
                0.065 * lobe(501.1, 20.4, 26.2),
            0.821 * lobe(568.8, 46.9, 40.5) + 0.286 * lobe(530.9, 16.3, 31.1),
            1.217 * lobe(437.0, 11.8, 36.0) + 0.681 * lobe(459.0, 26.0, 13.8)};
}

/// Linear sRGB of a spectrum given as (wavelength in nm, value) pairs in increasing wavelength,
/// interpolated linearly between them and held at the end values beyond them. Needs at least
/// one pair.
[[nodiscard]] inline glm::vec3
spectrum_to_rgb(const std::vector<std::pair<float, float>>& samples) {
    const auto value = [&](double nm) {
        if (nm <= samples.front().first) {
            return double(samples.front().second);
        }
        if (nm >= samples.back().first) {
            return double(samples.back().second);
        }
        const auto upper = std::upper_bound(samples.begin(), samples.end(), nm,
                                            [](double l, const auto& s) { return l < s.first; });
        const auto lower = upper - 1;
        const double t = (nm - lower->first) / (upper->first - lower->first);
        return (1.0 - t) * lower->second + t * upper->second;
    };
    // XYZ to linear sRGB (IEC 61966-2-1), column-major.
    const glm::dmat3 to_rgb(3.2406, -0.9689, 0.0557, -1.5372, 1.8758, -0.2040, -0.4986, 0.0415,
                            1.0570);
    glm::dvec3 xyz(0.0);
    glm::dvec3 flat(0.0);
    for (int nm = 360; nm <= 830; ++nm) {
        const glm::dvec3 cmf = cie_1931(nm);
        xyz += value(nm) * cmf;
        flat += cmf;
    }
    return glm::vec3((to_rgb * xyz) / (to_rgb * flat));
}

} // namespace pt
