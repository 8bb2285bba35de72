#pragma once
/// @file
/// Equal-area direction patches: the cylindrical equal-area map z = cos(theta), phi = 2 pi v cut
/// into CosCount x PhiCount cells. Equal steps in z and phi enclose equal solid angle, so each
/// patch covers exactly solid_angle = (2 pi or 4 pi) / count steradians, and a direction uniform
/// in (z, phi) inside a patch is uniform in solid angle there.
///
/// Directions are in the local frame (z along the normal). Patch k = cos_index * PhiCount +
/// phi_index; z and phi are closed below and open above, except that the top row and the last
/// phi column also hold their upper edge (z = 1, phi = 2 pi).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <utility>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"

namespace rlpg {

namespace detail {
/// sin and cos of x in [0, pi] at compile time (std::sin is not constexpr before C++26),
/// by Taylor series about pi / 2, accurate to double precision.
constexpr std::array<double, 2> constexpr_sin_cos(double x) {
    const double t = x - 3.14159265358979323846 / 2; // sin x = cos t, cos x = -sin t
    double cos_t = 0.0;
    double sin_t = 0.0;
    double term = 1.0; // t^n / n!
    for (int n = 0; n < 40; ++n) {
        const int phase = n % 4; // the signs of cos and sin terms repeat with period 4
        if (n % 2 == 0) {
            cos_t += phase == 0 ? term : -term;
        } else {
            sin_t += phase == 1 ? term : -term;
        }
        term *= t / (n + 1);
    }
    return {cos_t, -sin_t};
}
} // namespace detail

/// @tparam CosCount  number of bands in z = cos(theta)
/// @tparam PhiCount  number of sectors in phi
/// @tparam FullSphere false: the hemisphere z >= 0 (reflection); true: the whole sphere, for
///                    a caller's own tables (Guide, whose rows hold the hemisphere, refuses it)
template <unsigned CosCount, unsigned PhiCount, bool FullSphere = false>
struct PatchGrid {
    static_assert(CosCount > 0 && PhiCount > 0, "a patch grid needs at least one patch");
    static_assert(std::uint64_t(CosCount) * PhiCount <= (1u << 20), "too many patches");

    static constexpr unsigned cos_count = CosCount;
    static constexpr unsigned phi_count = PhiCount;
    static constexpr unsigned count = CosCount * PhiCount;
    static constexpr bool full_sphere = FullSphere;
    static constexpr double pi = 3.14159265358979323846;
    static constexpr double z_min = FullSphere ? -1.0 : 0.0;
    static constexpr double z_extent = 1.0 - z_min;
    /// Solid angle of every patch, in steradians.
    static constexpr double solid_angle = 2.0 * pi * z_extent / count;

    /// How far below the horizon a direction may dip and still count as on it: a direction
    /// sampled exactly on the horizon comes back from a world-frame round trip a few ulps
    /// below it, and must keep the pdf it was sampled with.
    static constexpr double horizon_tolerance = 1e-6;

    /// True if the local direction lies in the grid's domain (z >= 0 for the hemisphere, up
    /// to horizon_tolerance).
    template <class Float>
    [[nodiscard]] static constexpr bool contains(const glm::vec<3, Float>& local) {
        return FullSphere || local.z >= Float(-horizon_tolerance);
    }

    /// The patch holding a unit local direction inside the domain.
    template <class Float>
    [[nodiscard]] static unsigned index(const glm::vec<3, Float>& local) {
        RLPG_ASSERT(contains(local), "direction below the hemisphere");
        RLPG_ASSERT(std::isfinite(local.x) && std::isfinite(local.y) && std::isfinite(local.z),
                    "non-finite direction");
        const Float z = std::clamp(local.z, Float(z_min), Float(1));
        const auto band = static_cast<unsigned>((z - Float(z_min)) * Float(CosCount / z_extent));
        return std::min(band, CosCount - 1) * PhiCount + sector(local.x, local.y);
    }

    /// A unit local direction uniform in solid angle inside `patch`, for u in [0,1)^2.
    template <class Float>
    [[nodiscard]] static glm::vec<3, Float> direction(unsigned patch, const glm::vec<2, Float>& u) {
        RLPG_ASSERT(patch < count, "patch index out of range");
        const unsigned band = patch / PhiCount;
        const unsigned sector = patch % PhiCount;
        const Float z = Float(z_min) + (Float(band) + u.x) * Float(z_extent / CosCount);
        const Float r = std::sqrt(std::max(Float(0), Float(1) - z * z));
        const glm::vec<2, Float> xy = unit_circle(sector, u.y);
        return {r * xy.x, r * xy.y, z};
    }

    /// The inverse of direction(): the patch of a unit local direction in the domain, and the
    /// u in [0, 1]^2 that direction() maps to it there.
    template <class Float>
    [[nodiscard]] static std::pair<unsigned, glm::vec<2, Float>>
    invert(const glm::vec<3, Float>& local) {
        const unsigned patch = index(local);
        const unsigned band = patch / PhiCount;
        const unsigned sector = patch % PhiCount;
        const Float z = std::clamp(local.z, Float(z_min), Float(1));
        Float phi = std::atan2(local.y, local.x);
        phi += phi < 0 ? Float(2 * pi) : Float(0);
        const auto unit = [](Float x) { return std::clamp(x, Float(0), Float(1)); };
        return {patch,
                {unit((z - Float(z_min)) * Float(CosCount / z_extent) - Float(band)),
                 unit(phi * Float(1 / sector_angle) - Float(sector))}};
    }

    /// The sector of phi = atan2(y, x) in [0, 2 pi), with the pole (0, 0) in sector 0. For an
    /// even count without atan2, which costs more than the rest of a lookup: the half plane
    /// first, then the borders inside it, where the sign of a cross product orders angles.
    /// Both round like atan2 does on a border.
    template <class Float>
    [[nodiscard]] static unsigned sector(Float x, Float y) {
        if constexpr (PhiCount % 2 != 0) {
            Float v = std::atan2(y, x) * Float(0.5 / pi);
            v += v < 0 ? Float(1) : Float(0);
            return std::min(static_cast<unsigned>(v * Float(PhiCount)), PhiCount - 1);
        } else {
            // phi in [pi, 2 pi) (y = -0 counts as 0, as in atan2): turned by pi into [0, pi).
            // Without branches: a direction's half plane is a coin toss a branch mispredicts.
            const bool lower = (y < 0) | ((y == 0) & (x < 0));
            const Float turn = Float(1) - Float(2) * Float(lower);
            const Float sx = turn * x;
            const Float sy = turn * y;
            // The borders it is past, counted: independent tests, where a search would chain
            // them (the angles increase with k, so the count is the sector).
            unsigned passed = 0;
            for (unsigned k = 1; k < PhiCount / 2; ++k) {
                passed += unsigned(Float(border_cos[k]) * sy - Float(border_sin[k]) * sx >= 0);
            }
            const bool pole = (x == 0) & (y == 0);
            return pole ? 0 : passed + unsigned(lower) * (PhiCount / 2);
        }
    }

    /// The direction at the patch's centre in (z, phi).
    template <class Float>
    [[nodiscard]] static glm::vec<3, Float> centre(unsigned patch) {
        return direction<Float>(patch, glm::vec<2, Float>(Float(0.5)));
    }

    /// Mean of max(0, cos theta) over the patch: the exact cosine weight of a patch in a
    /// reflection integral, since z is uniform inside a patch.
    [[nodiscard]] static constexpr double mean_positive_cos(unsigned patch) {
        const unsigned band = patch / PhiCount;
        const double z0 = z_min + band * (z_extent / CosCount);
        const double z1 = z_min + (band + 1) * (z_extent / CosCount);
        const double lo = z0 > 0 ? z0 : 0.0;
        const double hi = z1 > 0 ? z1 : 0.0;
        return 0.5 * (hi * hi - lo * lo) / (z1 - z0);
    }

  private:
    static constexpr double sector_angle = 2.0 * pi / PhiCount;

    /// (cos phi, sin phi) at phi = (sector + v) * sector_angle, v in [0, 1]. Narrow sectors turn
    /// their centre's tabled direction by the small angle left, whose sine and cosine short
    /// series give to full precision: cheaper than std::cos and std::sin, which must reduce
    /// any argument.
    template <class Float>
    [[nodiscard]] static glm::vec<2, Float> unit_circle(unsigned sector, Float v) {
        if constexpr (PhiCount < 8) {
            const Float phi = (Float(sector) + v) * Float(sector_angle);
            return {std::cos(phi), std::sin(phi)};
        } else {
            const Float d = (v - Float(0.5)) * Float(sector_angle); // |d| <= pi / 8
            const Float d2 = d * d;
            // Taylor series in Horner form, cut where the first term left out is below half an
            // ulp at pi / 8: d^8 / 8! < 2e-8 for float, d^16 / 16! < 1e-19 for double.
            constexpr int terms = sizeof(Float) > 4 ? 8 : 4;
            Float sin_d = 1;
            Float cos_d = 1;
            for (int k = terms - 1; k >= 1; --k) {
                sin_d = Float(1) - d2 * Float(1.0 / ((2 * k) * (2 * k + 1))) * sin_d;
                cos_d = Float(1) - d2 * Float(1.0 / ((2 * k - 1) * (2 * k))) * cos_d;
            }
            sin_d *= d;
            const Float cos_c = Float(centre_cos[sector]);
            const Float sin_c = Float(centre_sin[sector]);
            return {cos_c * cos_d - sin_c * sin_d, sin_c * cos_d + cos_c * sin_d};
        }
    }

    /// cos and sin of the sector borders 2 pi k / PhiCount in [0, pi).
    static constexpr auto border_table(std::size_t component) {
        std::array<double, PhiCount / 2 + 1> table{};
        for (unsigned k = 0; k < table.size(); ++k) {
            table[k] = detail::constexpr_sin_cos(2.0 * pi * k / PhiCount)[component];
        }
        return table;
    }
    static constexpr auto border_sin = border_table(0);
    static constexpr auto border_cos = border_table(1);
    /// cos and sin of the sector centres (k + 1/2) 2 pi / PhiCount, mirrored from [0, pi).
    static constexpr auto centre_table(std::size_t component) {
        std::array<double, PhiCount> table{};
        for (unsigned k = 0; k < PhiCount; ++k) {
            const double phi = (k + 0.5) * sector_angle;
            const bool lower = phi > pi;
            const double value = detail::constexpr_sin_cos(lower ? 2.0 * pi - phi : phi)[component];
            table[k] = lower && component == 0 ? -value : value;
        }
        return table;
    }
    static constexpr auto centre_sin = centre_table(0);
    static constexpr auto centre_cos = centre_table(1);
};

template <unsigned CosCount, unsigned PhiCount>
using HemispherePatches = PatchGrid<CosCount, PhiCount, false>;
template <unsigned CosCount, unsigned PhiCount>
using SpherePatches = PatchGrid<CosCount, PhiCount, true>;

/// The default: 8 bands x 16 sectors = 128 patches of 0.049 sr each.
using DefaultPatches = HemispherePatches<8, 16>;

namespace detail {
/// Whether a layout covers the whole sphere (a `full_sphere` member that is true).
template <class P, class = void>
inline constexpr bool covers_sphere_v = false;
template <class P>
inline constexpr bool covers_sphere_v<P, std::void_t<decltype(P::full_sphere)>> = P::full_sphere;
/// Whether a layout is a grid of bands and sectors (cos_count and phi_count members).
template <class P, class = void>
inline constexpr bool has_grid_v = false;
template <class P>
inline constexpr bool has_grid_v<P, std::void_t<decltype(P::cos_count + P::phi_count)>> = true;
} // namespace detail

/// Requirements of a patch layout, as used by the sampler and the guide.
template <class P>
inline constexpr bool is_patch_layout_v = std::conjunction_v<
    std::is_same<decltype(P::count), const unsigned>,
    std::is_same<decltype(P::solid_angle), const double>,
    std::is_same<decltype(P::template index<float>(glm::vec3())), unsigned>,
    std::is_same<decltype(P::template direction<float>(0u, glm::vec2())), glm::vec3>>;

} // namespace rlpg
