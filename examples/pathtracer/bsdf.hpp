#pragma once
// The tracer's materials: diffuse; conductors smooth and rough (GGX or Beckmann); dielectrics
// smooth, rough (Walter et al. 2007, "Microfacet Models for Refraction through Rough
// Surfaces") and thin; plastics, a diffuse base under a smooth or rough dielectric coat (as
// Mitsuba models them: light enters the coat, scatters diffusely in the base, and leaves).
// Everything works in a local frame whose z axis is the shading normal turned towards the outgoing
// direction, so wo.z > 0; a transmitted direction has wi.z < 0. Densities are with respect to solid
// angle; eval() is f_s without the cosine; a sample's weight is f_s |cos| / pdf. Transmission into
// a denser medium carries radiance, scaled by (eta_i / eta_t)^2 as the beam narrows.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "math.hpp"

namespace pt {

enum class BsdfKind : std::uint8_t {
    diffuse,
    conductor, ///< rough
    smooth_conductor,
    dielectric, ///< smooth
    rough_dielectric,
    thin_dielectric, ///< a pane: both faces smooth, light inside reflected back and forth
    plastic,         ///< a diffuse base under a smooth coat
    rough_plastic    ///< the same under a rough coat
};

/// A diffuse base under a dielectric coat.
[[nodiscard]] constexpr bool plastic(BsdfKind kind) {
    return kind == BsdfKind::plastic || kind == BsdfKind::rough_plastic;
}

/// Dielectrics take eta as the ratio of the indices across the surface from wo's side.
[[nodiscard]] constexpr bool dielectric(BsdfKind kind) {
    return kind == BsdfKind::dielectric || kind == BsdfKind::rough_dielectric ||
           kind == BsdfKind::thin_dielectric;
}
enum class Microfacet : std::uint8_t { ggx, beckmann };

/// A microfacet normal distribution, sampled in proportion to D(m) cos theta_m.
struct MicrofacetDistribution {
    Microfacet type = Microfacet::ggx;
    float alpha = 0.1f;

    [[nodiscard]] float D(const glm::vec3& m) const {
        if (m.z <= 0.0f) {
            return 0.0f;
        }
        const float cos2 = m.z * m.z;
        const float a2 = alpha * alpha;
        if (type == Microfacet::ggx) {
            const float d = cos2 * (a2 - 1.0f) + 1.0f;
            return a2 / (pi * d * d);
        }
        const float tan2 = std::max(0.0f, 1.0f - cos2) / cos2;
        return std::exp(-tan2 / a2) / (pi * a2 * cos2 * cos2);
    }
    /// Smith's Lambda; Beckmann's by Walter et al.'s rational fit.
    [[nodiscard]] float lambda(const glm::vec3& w) const {
        const float cos2 = w.z * w.z;
        const float tan2 = std::max(0.0f, 1.0f - cos2) / cos2;
        if (type == Microfacet::ggx) {
            return 0.5f * (std::sqrt(1.0f + alpha * alpha * tan2) - 1.0f);
        }
        if (tan2 == 0.0f) {
            return 0.0f;
        }
        const float a = 1.0f / (alpha * std::sqrt(tan2));
        return a >= 1.6f ? 0.0f
                         : (1.0f - 1.259f * a + 0.396f * a * a) / (3.535f * a + 2.181f * a * a);
    }
    /// Height-correlated masking and shadowing.
    [[nodiscard]] float G(const glm::vec3& wo, const glm::vec3& wi) const {
        return 1.0f / (1.0f + lambda(wo) + lambda(wi));
    }
    [[nodiscard]] glm::vec3 sample(const glm::vec2& u) const {
        const float a2 = alpha * alpha;
        const float tan2 =
            type == Microfacet::ggx ? a2 * u.x / (1.0f - u.x) : -a2 * std::log1p(-u.x);
        const float cos_theta = 1.0f / std::sqrt(1.0f + tan2);
        const float sin_theta = std::sqrt(std::max(0.0f, 1.0f - cos_theta * cos_theta));
        const float phi = 2.0f * pi * u.y;
        return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
    }
};

/// Unpolarised reflectance of a conductor of complex index eta + i k, per channel.
[[nodiscard]] inline Colour fresnel_conductor(float cos_i, const Colour& eta, const Colour& k) {
    const float c2 = cos_i * cos_i;
    const float s2 = 1.0f - c2;
    Colour r;
    for (int i = 0; i < 3; ++i) {
        const float t0 = eta[i] * eta[i] - k[i] * k[i] - s2;
        const float a2b2 = std::sqrt(t0 * t0 + 4.0f * eta[i] * eta[i] * k[i] * k[i]);
        const float a = std::sqrt(std::max(0.0f, 0.5f * (a2b2 + t0)));
        const float t1 = a2b2 + c2;
        const float t2 = 2.0f * a * cos_i;
        const float rs = (t1 - t2) / (t1 + t2);
        const float t3 = c2 * a2b2 + s2 * s2;
        const float t4 = t2 * s2;
        const float rp = rs * (t3 - t4) / (t3 + t4);
        r[i] = std::clamp(0.5f * (rs + rp), 0.0f, 1.0f);
    }
    return r;
}

/// Unpolarised reflectance of a dielectric interface, eta = eta_transmitted / eta_incident,
/// cos_i > 0; sets cos_t (> 0) unless the reflection is total (returns 1).
[[nodiscard]] inline float fresnel_dielectric(float cos_i, float eta, float& cos_t) {
    const float sin2_t = (1.0f - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0f) {
        cos_t = 0.0f;
        return 1.0f;
    }
    cos_t = std::sqrt(1.0f - sin2_t);
    const float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    const float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5f * (rs * rs + rp * rp);
}

struct BsdfSample {
    glm::vec3 wi;
    Colour weight;      ///< f_s cos / pdf, or for a delta lobe its throughput factor
    float pdf;          ///< solid angle; for a delta lobe the lobe's probability
    bool delta = false; ///< drawn from a delta lobe: no light sample could have found wi
};

/// What a plastic's coat lets through: its transmittance towards the base as a function of
/// cos theta (1 - F for a smooth coat, one minus the rough specular albedo for a rough one),
/// and the share of the base's diffuse light the coat reflects back into it. Computed once
/// per material by deterministic quadrature.
struct CoatTable {
    static constexpr int size = 33;
    std::array<float, size> transmittance{}; ///< at cos theta = i / (size - 1)
    float internal_reflectance = 0.0f;
    /// What the coat lets through of light arriving from all of the hemisphere outside,
    /// cosine-weighted: 2 (integral of t(mu) mu dmu).
    float diffuse_transmittance = 0.0f;

    [[nodiscard]] float transmittance_at(float cos_theta) const {
        const float x = std::clamp(cos_theta, 0.0f, 1.0f) * float(size - 1);
        const int i = std::min(int(x), size - 2);
        const float t = x - float(i);
        return (1.0f - t) * transmittance[std::size_t(i)] + t * transmittance[std::size_t(i + 1)];
    }

    /// For a coat of index ratio eta (coat over outside); alpha 0: smooth.
    [[nodiscard]] static CoatTable make(float eta, MicrofacetDistribution rough, bool smooth) {
        const auto transmitted = [&](float cos_theta, float e) {
            float cos_t = 0.0f;
            if (smooth) {
                return 1.0f - fresnel_dielectric(cos_theta, e, cos_t);
            }
            // The coat's specular albedo, by its own sampling on a 64 x 64 grid: a sample's
            // weight is F G (wo.m) / (wo.z m.z).
            const glm::vec3 wo(std::sqrt(std::max(0.0f, 1.0f - cos_theta * cos_theta)), 0.0f,
                               cos_theta);
            constexpr int n = 64;
            double albedo = 0.0;
            for (int i = 0; i < n; ++i) {
                for (int j = 0; j < n; ++j) {
                    const glm::vec3 m =
                        rough.sample({(float(i) + 0.5f) / n, (float(j) + 0.5f) / n});
                    const float wo_m = glm::dot(wo, m);
                    const glm::vec3 wi = 2.0f * wo_m * m - wo;
                    if (wo_m > 0.0f && wi.z > 0.0f) {
                        albedo += fresnel_dielectric(wo_m, e, cos_t) * rough.G(wo, wi) * wo_m /
                                  (wo.z * m.z);
                    }
                }
            }
            return float(std::clamp(1.0 - albedo / (n * n), 0.0, 1.0));
        };
        CoatTable table;
        for (int i = 0; i < size; ++i) {
            // The grazing end by its neighbour's limit: cos 0 has no direction to integrate.
            const float cos_theta = std::max(float(i) / float(size - 1), 1e-3f);
            table.transmittance[std::size_t(i)] = transmitted(cos_theta, eta);
        }
        // Light from all of the hemisphere, cosine-weighted, from outside and from inside
        // (where 1 - 2 (integral of t(mu) mu dmu) is reflected back).
        constexpr int n = 64;
        double outside = 0.0;
        double inside = 0.0;
        for (int i = 0; i < n; ++i) {
            const float mu = (float(i) + 0.5f) / n;
            outside += 2.0 * transmitted(mu, eta) * mu / n;
            inside += 2.0 * transmitted(mu, 1.0f / eta) * mu / n;
        }
        table.diffuse_transmittance = float(outside);
        table.internal_reflectance = float(1.0 - inside);
        return table;
    }
};

/// A material at one surface point, its textures looked up. For a dielectric, eta is the
/// ratio of the indices across the surface as seen from wo's side.
struct Bsdf {
    BsdfKind kind = BsdfKind::diffuse;
    Colour reflectance{0.8f}; ///< diffuse, or a plastic's base
    MicrofacetDistribution microfacet;
    Colour eta{1.0f}; ///< a plastic's: its coat's index over the outside's
    Colour k{0.0f};
    Colour specular{1.0f};           ///< a plastic coat's specular reflectance
    const CoatTable* coat = nullptr; ///< a plastic's; outlives the Bsdf
    bool nonlinear = false;          ///< a plastic's: Mitsuba's colour shift of the base

    [[nodiscard]] bool delta() const {
        return kind == BsdfKind::dielectric || kind == BsdfKind::smooth_conductor ||
               kind == BsdfKind::thin_dielectric;
    }
    /// Whether a direction below the surface (wi.z < 0) can have f_s > 0: light samples
    /// from the other side count.
    [[nodiscard]] bool transmits() const { return kind == BsdfKind::rough_dielectric; }

    /// Roughly the share of light leaving along wo that is reflected (or transmitted): the
    /// reflectance, and for a conductor its Fresnel term at normal-ish incidence.
    [[nodiscard]] Colour albedo(const glm::vec3& wo) const {
        if (kind == BsdfKind::diffuse) {
            return reflectance;
        }
        if (kind == BsdfKind::conductor || kind == BsdfKind::smooth_conductor) {
            return reflectance * fresnel_conductor(std::max(wo.z, 0.0f), eta, k);
        }
        if (plastic(kind)) {
            const float t = coat->transmittance_at(wo.z);
            return specular * (1.0f - t) + reflectance * t;
        }
        return Colour(1.0f);
    }

    [[nodiscard]] Colour eval(const glm::vec3& wo, const glm::vec3& wi) const {
        if (wo.z <= 0.0f || delta()) {
            return Colour(0.0f);
        }
        if (kind == BsdfKind::rough_dielectric) {
            return Colour(rough_dielectric(wo, wi).f);
        }
        if (wi.z <= 0.0f) {
            return Colour(0.0f);
        }
        if (kind == BsdfKind::diffuse) {
            return reflectance / pi;
        }
        if (kind == BsdfKind::plastic) {
            return base(wo, wi);
        }
        const glm::vec3 m = glm::normalize(wo + wi);
        const float d = microfacet.D(m) * microfacet.G(wo, wi) / (4.0f * wo.z * wi.z);
        if (kind == BsdfKind::rough_plastic) {
            float cos_t = 0.0f;
            return specular * (fresnel_dielectric(glm::dot(wo, m), eta.x, cos_t) * d) +
                   base(wo, wi);
        }
        return reflectance * fresnel_conductor(glm::dot(wo, m), eta, k) * d;
    }

    [[nodiscard]] float pdf(const glm::vec3& wo, const glm::vec3& wi) const {
        if (wo.z <= 0.0f || delta()) {
            return 0.0f;
        }
        if (kind == BsdfKind::rough_dielectric) {
            return rough_dielectric(wo, wi).pdf;
        }
        if (wi.z <= 0.0f) {
            return 0.0f;
        }
        if (kind == BsdfKind::diffuse) {
            return wi.z / pi;
        }
        if (kind == BsdfKind::plastic) {
            return (1.0f - coat_probability(wo)) * wi.z / pi;
        }
        const glm::vec3 m = glm::normalize(wo + wi);
        const float glossy = microfacet.D(m) * m.z / (4.0f * glm::dot(wo, m));
        if (kind == BsdfKind::rough_plastic) {
            const float p = coat_probability(wo);
            return p * glossy + (1.0f - p) * wi.z / pi;
        }
        return glossy;
    }

    /// False when the sample falls below the surface (a conductor's lost mass), on the wrong
    /// side for its lobe (a rough dielectric's), or wo does.
    [[nodiscard]] bool sample(const glm::vec3& wo, float u_lobe, const glm::vec2& u,
                              BsdfSample& s) const {
        s.delta = false;
        if (wo.z <= 0.0f) {
            return false;
        }
        switch (kind) {
        case BsdfKind::diffuse:
            s.wi = cosine_hemisphere(u);
            s.pdf = s.wi.z / pi;
            s.weight = reflectance;
            return s.pdf > 0.0f;
        case BsdfKind::conductor:
            return reflect_off_microfacet(wo, u, s) && weigh(wo, s);
        case BsdfKind::smooth_conductor:
            s.wi = {-wo.x, -wo.y, wo.z};
            s.pdf = 1.0f;
            s.weight = reflectance * fresnel_conductor(wo.z, eta, k);
            s.delta = true;
            return true;
        case BsdfKind::plastic:
        case BsdfKind::rough_plastic:
            return sample_plastic(wo, u_lobe, u, s);
        case BsdfKind::rough_dielectric:
            return sample_rough_dielectric(wo, u_lobe, u, s);
        case BsdfKind::thin_dielectric:
            return sample_pane(wo, u_lobe, s);
        case BsdfKind::dielectric:
            break;
        }
        float cos_t = 0.0f;
        const float f = fresnel_dielectric(wo.z, eta.x, cos_t);
        if (u_lobe < f) {
            s.wi = {-wo.x, -wo.y, wo.z};
            s.pdf = f;
            s.weight = Colour(1.0f);
        } else {
            s.wi = glm::normalize(glm::vec3(-wo.x / eta.x, -wo.y / eta.x, -cos_t));
            s.pdf = 1.0f - f;
            s.weight = Colour(1.0f / (eta.x * eta.x));
        }
        s.delta = true;
        return true;
    }

    /// The coat (its mirror, or its microfacets) with coat_probability, else the base.
    [[nodiscard]] bool sample_plastic(const glm::vec3& wo, float u_lobe, const glm::vec2& u,
                                      BsdfSample& s) const {
        const float p = coat_probability(wo);
        if (u_lobe >= p) {
            s.wi = cosine_hemisphere(u);
        } else if (kind == BsdfKind::plastic) {
            s.wi = {-wo.x, -wo.y, wo.z};
            s.pdf = p;
            float cos_t = 0.0f;
            s.weight = specular * (fresnel_dielectric(wo.z, eta.x, cos_t) / p);
            s.delta = true;
            return p > 0.0f;
        } else if (!reflect_off_microfacet(wo, u, s)) {
            return false;
        }
        return weigh(wo, s);
    }

    /// A microfacet normal, then reflection off it with the Fresnel chance, else refraction.
    [[nodiscard]] bool sample_rough_dielectric(const glm::vec3& wo, float u_lobe,
                                               const glm::vec2& u, BsdfSample& s) const {
        const glm::vec3 m = microfacet.sample(u);
        const float wo_m = glm::dot(wo, m);
        if (wo_m <= 0.0f) {
            return false;
        }
        float cos_t = 0.0f;
        const float f = fresnel_dielectric(wo_m, eta.x, cos_t);
        if (u_lobe < f) {
            s.wi = 2.0f * wo_m * m - wo;
            if (s.wi.z <= 0.0f) {
                return false;
            }
        } else {
            s.wi = glm::normalize((wo_m / eta.x - cos_t) * m - wo / eta.x);
            if (s.wi.z >= 0.0f) {
                return false;
            }
        }
        return weigh(wo, s);
    }

    /// A thin pane: inside, light reflects back and forth, so of what enters R^2, R^4, ...
    /// comes back, and the pane reflects R + T^2 R / (1 - R^2) = 2R / (1 + R) in all.
    [[nodiscard]] bool sample_pane(const glm::vec3& wo, float u_lobe, BsdfSample& s) const {
        float cos_t = 0.0f;
        const float r = fresnel_dielectric(wo.z, eta.x, cos_t);
        const float reflected = 2.0f * r / (1.0f + r);
        const bool reflect = u_lobe < reflected;
        s.wi = reflect ? glm::vec3(-wo.x, -wo.y, wo.z) : -wo;
        s.pdf = reflect ? reflected : 1.0f - reflected;
        s.weight = Colour(1.0f);
        s.delta = true;
        return s.pdf > 0.0f;
    }

    /// The chance a plastic samples its coat rather than its base: what the coat reflects,
    /// times the specular share of the two reflectances, against what reaches the base.
    [[nodiscard]] float coat_probability(const glm::vec3& wo) const {
        const float s_mean = (specular.r + specular.g + specular.b) / 3.0f;
        const float d_mean = (reflectance.r + reflectance.g + reflectance.b) / 3.0f;
        const float share = s_mean + d_mean > 0.0f ? s_mean / (s_mean + d_mean) : 0.5f;
        const float t = coat->transmittance_at(wo.z);
        const float coat_part = (1.0f - t) * share;
        const float base_part = t * (1.0f - share);
        return coat_part + base_part > 0.0f ? coat_part / (coat_part + base_part) : 1.0f;
    }
    /// What a plastic's coat reflects of light arriving along wo (so, by reciprocity, towards
    /// wo of light from around its mirror direction); for a smooth coat, its delta lobe.
    [[nodiscard]] Colour coat_reflectance(const glm::vec3& wo) const {
        return specular * (1.0f - coat->transmittance_at(wo.z));
    }
    /// What a plastic's base sends towards wo of light arriving evenly from all directions:
    /// eval's base part integrated against the cosine.
    [[nodiscard]] Colour base_albedo(const glm::vec3& wo) const {
        return base(wo, glm::vec3(0.0f, 0.0f, 1.0f)) * (pi / coat->transmittance_at(1.0f)) *
               coat->diffuse_transmittance;
    }

  private:
    /// A plastic's base: light through the coat both ways, scattered diffusely between, each
    /// internal reflection off the coat sending it back for another bounce (nonlinear: the
    /// base's colour takes part in each, which saturates it). Radiance inside the coat is
    /// 1 / eta^2 of what crosses it.
    [[nodiscard]] Colour base(const glm::vec3& wo, const glm::vec3& wi) const {
        const float r = coat->internal_reflectance;
        const Colour diffuse =
            nonlinear ? reflectance / (Colour(1.0f) - reflectance * r) : reflectance / (1.0f - r);
        return diffuse *
               (coat->transmittance_at(wo.z) * coat->transmittance_at(wi.z) / (pi * eta.x * eta.x));
    }

    /// wo mirrored by a microfacet normal drawn from D(m) cos; false below either surface.
    bool reflect_off_microfacet(const glm::vec3& wo, const glm::vec2& u, BsdfSample& s) const {
        const glm::vec3 m = microfacet.sample(u);
        const float wo_m = glm::dot(wo, m);
        s.wi = 2.0f * wo_m * m - wo;
        return wo_m > 0.0f && s.wi.z > 0.0f;
    }
    /// A sampled direction's pdf and weight f_s |cos| / pdf, from eval and pdf.
    bool weigh(const glm::vec3& wo, BsdfSample& s) const {
        s.pdf = pdf(wo, s.wi);
        if (!(s.pdf > 0.0f)) {
            return false;
        }
        s.weight = eval(wo, s.wi) * (std::abs(s.wi.z) / s.pdf);
        return true;
    }

    struct Lobe {
        float f;
        float pdf;
    };
    /// The rough dielectric's f_s and pdf for wi on either side. The half vector is
    /// wo + wi for a reflection and wo + eta wi for a refraction, turned to face wo's side;
    /// a refraction's pdf carries the Jacobian eta^2 |wi.m| / (wo.m + eta wi.m)^2 of the
    /// half-vector map, and its f_s the (1 / eta)^2 of radiance entering a denser medium.
    [[nodiscard]] Lobe rough_dielectric(const glm::vec3& wo, const glm::vec3& wi) const {
        const float e = eta.x;
        const bool reflection = wi.z > 0.0f;
        if (wi.z == 0.0f) {
            return {0.0f, 0.0f};
        }
        glm::vec3 m = reflection ? wo + wi : wo + e * wi;
        const float length = glm::length(m);
        if (!(length > 0.0f)) {
            return {0.0f, 0.0f};
        }
        m = (m.z < 0.0f ? -m : m) / length;
        const float wo_m = glm::dot(wo, m);
        const float wi_m = glm::dot(wi, m);
        // Each direction on its own side of the microfacet, as of the macro surface.
        if (wo_m <= 0.0f || (reflection ? wi_m <= 0.0f : wi_m >= 0.0f)) {
            return {0.0f, 0.0f};
        }
        float cos_t = 0.0f;
        const float f = fresnel_dielectric(wo_m, e, cos_t);
        const float d = microfacet.D(m);
        const float g = microfacet.G(wo, wi);
        if (reflection) {
            return {f * d * g / (4.0f * wo.z * wi.z), f * d * m.z / (4.0f * wo_m)};
        }
        const float denominator = wo_m + e * wi_m;
        const float jacobian = e * e * std::abs(wi_m) / (denominator * denominator);
        return {(1.0f - f) * d * g * wo_m * std::abs(wi_m) /
                    (wo.z * std::abs(wi.z) * denominator * denominator),
                (1.0f - f) * d * m.z * jacobian};
    }
};

} // namespace pt
