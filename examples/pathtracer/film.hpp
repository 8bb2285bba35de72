#pragma once
// What the passes of an image add up to: the plain sum (Film) and an inverse-variance
// combination of iterations (IterationCombiner), with the statistics the report reads.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "image.hpp"
#include "math.hpp"
#include "render.hpp"

namespace pt {

/// What the passes of the image add up, per pixel: the radiance, its luminance's square, and
/// the luminance by bounces before light and through delta lobes with their squares, for the
/// variance breakdown.
class Film {
  public:
    explicit Film(std::size_t pixels)
        : sum_(pixels, glm::dvec3(0.0)), sum2_(pixels, 0.0), parts_(pixels), parts2_(pixels) {}

    /// Not concurrently for the same pixel.
    void add(std::size_t i, const PathRadiance& l) {
        sum_[i] += glm::dvec3(l.radiance);
        const double y = luminance(l.radiance);
        sum2_[i] += y * y;
        for (std::size_t b = 0; b < parts; ++b) {
            const double part = b < std::size_t(bounce_buckets) ? l.by_bounces[b] : l.through_delta;
            parts_[i][b] += part;
            parts2_[i][b] += part * part;
        }
    }
    void clear() { *this = Film(sum_.size()); }

    [[nodiscard]] std::size_t pixels() const { return sum_.size(); }
    [[nodiscard]] std::vector<glm::dvec3> means(int passes) const {
        std::vector<glm::dvec3> means(sum_.size());
        for (std::size_t i = 0; i < sum_.size(); ++i) {
            means[i] = sum_[i] / double(passes);
        }
        return means;
    }
    [[nodiscard]] Image image(int width, int height, int passes) const {
        Image image(width, height);
        for (std::size_t i = 0; i < sum_.size(); ++i) {
            image.pixels[i] = Colour(sum_[i] / double(passes));
        }
        return image;
    }

    /// See VarianceShares; `reference` may be null.
    [[nodiscard]] VarianceShares variance_shares(int passes, const Image* reference) const {
        if (passes < 2) {
            const double nan = std::nan("");
            return {{nan, nan, nan, nan}, nan};
        }
        std::array<double, parts> variance{};
        const double n = passes;
        for (std::size_t i = 0; i < sum_.size(); ++i) {
            const double r = reference ? double(luminance(reference->pixels[i]))
                                       : luminance(Colour(sum_[i] / n));
            const double weight = 1.0 / (r * r + 0.01);
            for (std::size_t b = 0; b < parts; ++b) {
                const double m = parts_[i][b] / n;
                variance[b] += weight * std::max(0.0, parts2_[i][b] / n - m * m);
            }
        }
        // The buckets split every path's light, the last part only some of it.
        const double total =
            std::accumulate(variance.begin(), variance.begin() + bounce_buckets, 0.0);
        const auto share = [&](double v) { return total > 0.0 ? v / total : 0.0; };
        return {{share(variance[0]), share(variance[1]), share(variance[2]), share(variance[3])},
                share(variance[bounce_buckets])};
    }

    /// The image's mean luminance and the standard error of that mean.
    [[nodiscard]] std::pair<double, double> mean_and_error(int passes) const {
        double mean = 0.0;
        double variance_of_mean = 0.0;
        const double n = passes;
        for (std::size_t i = 0; i < sum_.size(); ++i) {
            const double m = luminance(Colour(sum_[i] / n));
            mean += m;
            if (n > 1) {
                variance_of_mean += std::max(0.0, (sum2_[i] / n - m * m) * n / (n - 1)) / n;
            }
        }
        const double pixels = double(sum_.size());
        return {mean / pixels, std::sqrt(variance_of_mean) / pixels};
    }

  private:
    std::vector<glm::dvec3> sum_;
    std::vector<double> sum2_;
    /// The bounce buckets, then the light through delta lobes.
    static constexpr std::size_t parts = bounce_buckets + 1;
    std::vector<std::array<double, parts>> parts_;
    std::vector<std::array<double, parts>> parts2_;
};

/// The image as an inverse-variance combination of iterations of doubling length (2, 4, 8, ...
/// passes), so that the passes a guide renders before it has learned count less. Iteration k
/// weighs 1 / V_k, V_k the variance of its image's mean luminance from per-pixel sample
/// variance (n_k / v_k, v_k its per-sample variance); v_k is taken as at least the per-sample
/// variance of the longest iteration, the most reliable estimate, so that an iteration that
/// has found little light yet (little variance) cannot outweigh the rest. The weights come from
/// the samples they weigh: a bias that falls as the iterations grow (tested, docs/results.md).
class IterationCombiner {
  public:
    explicit IterationCombiner(std::size_t pixels) : current_(pixels) {}

    /// Not concurrently for the same pixel.
    void add(std::size_t i, const PathRadiance& l) { current_.add(i, l); }

    /// After a pass: closes the iteration once it has its passes.
    void end_pass() {
        if (++current_passes_ == length_) {
            done_.push_back(close(current_, current_passes_));
            current_.clear();
            current_passes_ = 0;
            length_ *= 2;
        }
    }

    void clear() { *this = IterationCombiner(current_.pixels()); }

    /// The combined image, with its mean luminance and that mean's standard error.
    [[nodiscard]] Image image(int width, int height, double& mean, double& standard_error) const {
        // The closed iterations and the open one, without copying their images.
        std::vector<const Iteration*> all;
        for (const Iteration& it : done_) {
            all.push_back(&it);
        }
        const Iteration open = current_passes_ > 0 ? close(current_, current_passes_) : Iteration{};
        if (current_passes_ > 0) {
            all.push_back(&open);
        }
        // The per-sample variance of the longest iteration with one (two passes or more).
        double floor = 0.0;
        int longest = 0;
        for (const Iteration* it : all) {
            if (it->passes >= std::max(2, longest)) {
                floor = it->variance_of_mean * it->passes;
                longest = it->passes;
            }
        }
        Image image(width, height);
        std::vector<glm::dvec3> sum(current_.pixels(), glm::dvec3(0.0));
        double total = 0.0;
        double total2 = 0.0; // sum of weight^2 V_k
        mean = 0.0;
        for (const Iteration* it : all) {
            const double per_sample = it->passes >= 2 ? it->variance_of_mean * it->passes : 0.0;
            // Without a variance to go by (a black image) every sample weighs the same.
            const double weight =
                floor > 0.0 ? it->passes / std::max(per_sample, floor) : it->passes;
            for (std::size_t i = 0; i < sum.size(); ++i) {
                sum[i] += weight * it->image[i];
            }
            total += weight;
            total2 += weight * weight * it->variance_of_mean;
            mean += weight * it->mean;
        }
        for (std::size_t i = 0; i < sum.size(); ++i) {
            image.pixels[i] = Colour(sum[i] / total);
        }
        mean /= total;
        standard_error = std::sqrt(total2) / total;
        return image;
    }

  private:
    struct Iteration {
        std::vector<glm::dvec3> image; ///< the iteration's own mean per pixel
        int passes = 0;
        double mean = 0.0;
        double variance_of_mean = 0.0;
    };
    static Iteration close(const Film& film, int passes) {
        const auto [mean, error] = film.mean_and_error(passes);
        return {film.means(passes), passes, mean, error * error};
    }

    Film current_;
    int current_passes_ = 0;
    int length_ = 2;
    std::vector<Iteration> done_;
};

} // namespace pt
