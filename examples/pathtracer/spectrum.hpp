#pragma once
// Spectra to linear sRGB, for Mitsuba's <spectrum> in an RGB renderer, as Mitsuba 3's RGB mode
// converts them (its parser's spectrum_list_to_srgb):
// - A list of wavelength:value pairs is interpolated linearly between its pairs and is zero
//   outside them; it is integrated against the CIE 1931 functions at 1000 points from 360 to
//   830 nm, normalised so that a spectrum of 1 has luminance 1, and taken to linear sRGB.
// - A reflectance (a colour of a BSDF or texture) is weighted by the D65 illuminant, itself
//   normalised to luminance 1, so that a flat reflectance is white, and is clamped to [0, 1].
//   A conductor's eta and k are weighted so too, and clamped at 0 only.
// - A radiance or intensity is not weighted, only clamped at 0: a flat emitter spectrum of 1 is
//   sRGB (1.205, 0.948, 0.909), the colour of equal energy under sRGB's D65 white.
// - A constant <spectrum value="c"> is c in every channel, but an emitter's is that colour
//   times c.
// The colour-matching functions come from their analytic multi-lobe fit (Wyman, Sloan and
// Shirley, "Simple Analytic Approximations to the CIE XYZ Color Matching Functions", JCGT 2013)
// rather than Mitsuba's 5 nm table; the two differ by under 1% in a channel.

#include <algorithm>
#include <array>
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

/// The CIE D65 illuminant's relative power (100 at 560 nm), from its published 10 nm table
/// over 360-830 nm, interpolated linearly.
[[nodiscard]] inline double cie_d65(double nm) {
    static constexpr std::array<double, 48> table{
        46.6383, 52.0891, 49.9755, 54.6482, 82.7549, 91.4860, 93.4318, 86.6823, 104.865, 117.008,
        117.812, 114.861, 115.923, 108.811, 109.354, 107.802, 104.790, 107.689, 104.405, 104.046,
        100.000, 96.3342, 95.7880, 88.6856, 90.0062, 89.5991, 87.6987, 83.2886, 83.6992, 80.0268,
        80.2146, 82.2778, 78.2842, 69.7213, 71.6091, 74.3490, 61.6040, 69.8856, 75.0870, 63.5927,
        46.4182, 66.8054, 63.3828, 64.3040, 59.4519, 51.9590, 57.4406, 60.3125};
    const double x = std::clamp((nm - 360.0) / 10.0, 0.0, double(table.size() - 1));
    const std::size_t i = std::min(std::size_t(x), table.size() - 2);
    return table[i] + (x - double(i)) * (table[i + 1] - table[i]);
}

/// XYZ to linear sRGB (IEC 61966-2-1), column-major.
inline const glm::dmat3 xyz_to_srgb(3.2406, -0.9689, 0.0557, -1.5372, 1.8758, -0.2040, -0.4986,
                                    0.0415, 1.0570);

/// What a spectrum describes: each converts differently (see the top of this file).
enum class SpectrumOf { reflectance, index, emission };

/// Linear sRGB of a spectrum given as (wavelength in nm, value) pairs in increasing wavelength.
/// Needs at least one pair.
[[nodiscard]] inline glm::vec3 spectrum_to_rgb(const std::vector<std::pair<float, float>>& samples,
                                               SpectrumOf of) {
    const auto value = [&](double nm) {
        if (nm < samples.front().first || nm > samples.back().first) {
            return 0.0;
        }
        if (samples.size() == 1) {
            return double(samples.front().second);
        }
        const auto upper =
            std::min(std::upper_bound(samples.begin(), samples.end(), nm,
                                      [](double l, const auto& s) { return l < s.first; }),
                     samples.end() - 1);
        const auto lower = upper - 1;
        const double t = (nm - lower->first) / (upper->first - lower->first);
        return (1.0 - t) * lower->second + t * upper->second;
    };
    constexpr int steps = 1000;
    glm::dvec3 xyz(0.0);
    double luminance = 0.0; // of a flat spectrum of 1, and of D65 for a reflectance
    for (int i = 0; i < steps; ++i) {
        const double nm = 360.0 + 470.0 * i / (steps - 1);
        const double weight = of == SpectrumOf::emission ? 1.0 : cie_d65(nm);
        const glm::dvec3 cmf = cie_1931(nm);
        xyz += value(nm) * weight * cmf;
        luminance += weight * cmf.y;
    }
    const glm::dvec3 rgb = glm::max(xyz_to_srgb * (xyz / luminance), glm::dvec3(0.0));
    return glm::vec3(of == SpectrumOf::reflectance ? glm::min(rgb, glm::dvec3(1.0)) : rgb);
}

/// A constant spectrum's sRGB, as Mitsuba 3's RGB mode gives it.
[[nodiscard]] inline glm::vec3 constant_spectrum_to_rgb(float value, SpectrumOf of) {
    return of == SpectrumOf::emission ? glm::vec3(xyz_to_srgb * glm::dvec3(1.0)) * value
                                      : glm::vec3(value);
}

} // namespace pt
