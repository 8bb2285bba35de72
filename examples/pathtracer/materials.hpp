#pragma once
// Mitsuba's named materials: the complex indices of refraction of its metals (and other
// absorbing solids) as linear sRGB, and the indices of refraction of its named dielectrics.
//
// The metals' values are reduced here from the measured spectra Mitsuba ships for each name
// (mitsuba-data, ior/NAME.eta.spd and NAME.k.spd; the luxpop.com database, after Palik's
// Handbook of Optical Constants of Solids): eta(lambda) and k(lambda), each integrated against
// the CIE 1931 functions from 360 to 830 nm, taken to linear sRGB and divided channel by channel
// by what a flat spectrum gives (so a flat spectrum keeps its value), negative channels clipped
// to 0, rounded to four decimals. Mitsuba's RGB mode integrates them without that division, so
// its channels differ from these by up to a few percent; gold comes out with a normal-incidence
// reflectance of (0.96, 0.81, 0.35).

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "math.hpp"

namespace pt {

struct NamedConductor {
    std::string_view name;
    Colour eta;
    Colour k;
};

/// Every name Mitsuba's conductors accept, "none" (a perfect mirror) included.
inline constexpr std::array<NamedConductor, 72> named_conductors{{
    {"Ag", {0.1288f, 0.1231f, 0.1522f}, {3.9988f, 3.2990f, 2.3607f}},
    {"Al", {1.3692f, 0.9327f, 0.5728f}, {7.6439f, 6.6206f, 5.3189f}},
    {"AlAs", {2.9928f, 3.4072f, 2.4397f}, {0.0005f, 0.0000f, 0.0081f}},
    {"AlAs_palik", {2.9928f, 3.4072f, 2.4397f}, {0.0005f, 0.0000f, 0.0081f}},
    {"AlSb", {3.9190f, 4.2788f, 5.0421f}, {0.0000f, 0.0968f, 1.4301f}},
    {"AlSb_palik", {3.9190f, 4.2788f, 5.0421f}, {0.0000f, 0.0968f, 1.4301f}},
    {"Au", {0.1213f, 0.3926f, 1.5868f}, {3.2964f, 2.5225f, 1.7622f}},
    {"Be", {3.4728f, 3.3597f, 3.0619f}, {3.1826f, 3.1748f, 3.1553f}},
    {"Be_palik", {3.4728f, 3.3597f, 3.0619f}, {3.1826f, 3.1748f, 3.1553f}},
    {"Cr", {3.6208f, 3.0810f, 1.8194f}, {4.3211f, 4.4622f, 4.1300f}},
    {"CsI", {1.7803f, 1.7951f, 1.8283f}, {0.0000f, 0.0000f, 0.0000f}},
    {"CsI_palik", {1.7803f, 1.7951f, 1.8283f}, {0.0000f, 0.0000f, 0.0000f}},
    {"Cu", {0.1696f, 0.9708f, 1.2128f}, {3.2364f, 2.5938f, 2.3555f}},
    {"Cu2O", {2.9496f, 3.1097f, 3.0269f}, {0.0957f, 0.2035f, 0.6665f}},
    {"Cu2O_palik", {2.9496f, 3.1097f, 3.0269f}, {0.0957f, 0.2035f, 0.6665f}},
    {"CuO", {2.6931f, 2.5828f, 2.4307f}, {0.4345f, 0.5997f, 0.7944f}},
    {"CuO_palik", {2.6931f, 2.5828f, 2.4307f}, {0.4345f, 0.5997f, 0.7944f}},
    {"Cu_palik", {0.1798f, 0.9665f, 1.2130f}, {3.2435f, 2.5984f, 2.3493f}},
    {"Hg", {1.9853f, 1.5228f, 0.9999f}, {5.2446f, 4.6160f, 3.7628f}},
    {"HgTe", {3.9647f, 3.4100f, 2.9253f}, {1.3607f, 1.6631f, 1.9025f}},
    {"HgTe_palik", {3.9647f, 3.4100f, 2.9253f}, {1.3607f, 1.6631f, 1.9025f}},
    {"Hg_palik", {1.9853f, 1.5228f, 0.9999f}, {5.2446f, 4.6160f, 3.7628f}},
    {"Ir", {2.5588f, 2.1983f, 1.7790f}, {4.6372f, 4.2925f, 3.5930f}},
    {"Ir_palik", {2.5588f, 2.1983f, 1.7790f}, {4.6372f, 4.2925f, 3.5930f}},
    {"K", {0.0532f, 0.0490f, 0.0420f}, {1.7426f, 1.4254f, 1.0041f}},
    {"K_palik", {0.0532f, 0.0490f, 0.0420f}, {1.7426f, 1.4254f, 1.0041f}},
    {"Li", {0.2203f, 0.2064f, 0.2429f}, {2.9327f, 2.4416f, 1.8347f}},
    {"Li_palik", {0.2203f, 0.2064f, 0.2429f}, {2.9327f, 2.4416f, 1.8347f}},
    {"MgO", {1.7344f, 1.7408f, 1.7540f}, {0.0000f, 0.0000f, 0.0000f}},
    {"MgO_palik", {1.7344f, 1.7408f, 1.7540f}, {0.0000f, 0.0000f, 0.0000f}},
    {"Mo", {3.7194f, 3.7194f, 3.0530f}, {3.4110f, 3.6078f, 3.4653f}},
    {"Mo_palik", {3.7194f, 3.7194f, 3.0530f}, {3.4110f, 3.6078f, 3.4653f}},
    {"Na_palik", {0.0501f, 0.0591f, 0.0682f}, {2.6337f, 2.2314f, 1.7364f}},
    {"Nb", {2.8410f, 2.9414f, 2.6348f}, {2.8554f, 2.8873f, 2.8375f}},
    {"Nb_palik", {2.8410f, 2.9414f, 2.6348f}, {2.8554f, 2.8873f, 2.8375f}},
    {"Ni_palik", {1.9618f, 1.7562f, 1.6132f}, {3.7282f, 3.2210f, 2.5791f}},
    {"Rh", {2.1436f, 1.9634f, 1.7095f}, {5.6214f, 4.9653f, 4.3723f}},
    {"Rh_palik", {2.1436f, 1.9634f, 1.7095f}, {5.6214f, 4.9653f, 4.3723f}},
    {"Se-e", {4.7866f, 4.3876f, 4.4888f}, {0.7323f, 1.1600f, 1.7211f}},
    {"Se-e_palik", {4.7866f, 4.3876f, 4.4888f}, {0.7323f, 1.1600f, 1.7211f}},
    {"Se", {3.3929f, 2.9958f, 3.1016f}, {0.6316f, 0.6710f, 0.5736f}},
    {"Se_palik", {3.3929f, 2.9958f, 3.1016f}, {0.6316f, 0.6710f, 0.5736f}},
    {"SiC", {2.6332f, 2.6636f, 2.7268f}, {0.0000f, 0.0000f, 0.0000f}},
    {"SiC_palik", {2.6332f, 2.6636f, 2.7268f}, {0.0000f, 0.0000f, 0.0000f}},
    {"SnTe", {3.7471f, 2.0979f, 1.4083f}, {0.0000f, 0.0000f, 0.0000f}},
    {"SnTe_palik", {3.7471f, 2.0979f, 1.4083f}, {0.0000f, 0.0000f, 0.0000f}},
    {"Ta", {1.7193f, 2.5179f, 2.8911f}, {1.9920f, 1.8397f, 2.1410f}},
    {"Ta_palik", {1.7193f, 2.5179f, 2.8911f}, {1.9920f, 1.8397f, 2.1410f}},
    {"Te-e", {6.2159f, 4.5452f, 2.6048f}, {4.6462f, 5.2114f, 4.3972f}},
    {"Te-e_palik", {6.2159f, 4.5452f, 2.6048f}, {4.6462f, 5.2114f, 4.3972f}},
    {"Te", {6.1269f, 4.7349f, 2.8994f}, {2.7161f, 3.7111f, 3.6218f}},
    {"Te_palik", {6.1269f, 4.7349f, 2.8994f}, {2.7161f, 3.7111f, 3.6218f}},
    {"ThF4", {1.5194f, 1.5210f, 1.5261f}, {0.0000f, 0.0000f, 0.0000f}},
    {"ThF4_palik", {1.5194f, 1.5210f, 1.5261f}, {0.0000f, 0.0000f, 0.0000f}},
    {"TiC", {3.0693f, 2.9935f, 2.8399f}, {2.7084f, 2.4815f, 2.3894f}},
    {"TiC_palik", {3.0693f, 2.9935f, 2.8399f}, {2.7084f, 2.4815f, 2.3894f}},
    {"TiN", {1.3665f, 1.2142f, 1.5172f}, {2.7885f, 2.0553f, 1.2114f}},
    {"TiN_palik", {1.3665f, 1.2142f, 1.5172f}, {2.7885f, 2.0553f, 1.2114f}},
    {"TiO2-e", {2.5791f, 2.6497f, 2.8401f}, {0.0000f, 0.0000f, 0.0002f}},
    {"TiO2-e_palik", {2.5791f, 2.6497f, 2.8401f}, {0.0000f, 0.0000f, 0.0002f}},
    {"TiO2", {2.8696f, 2.9540f, 3.1950f}, {0.0001f, 0.0000f, 0.0007f}},
    {"TiO2_palik", {2.8696f, 2.9540f, 3.1950f}, {0.0001f, 0.0000f, 0.0007f}},
    {"VC", {3.0340f, 2.9042f, 2.7853f}, {2.5445f, 2.3203f, 2.1589f}},
    {"VC_palik", {3.0340f, 2.9042f, 2.7853f}, {2.5445f, 2.3203f, 2.1589f}},
    {"VN", {2.3765f, 2.2362f, 2.1335f}, {2.5137f, 2.1709f, 1.7773f}},
    {"VN_palik", {2.3765f, 2.2362f, 2.1335f}, {2.5137f, 2.1709f, 1.7773f}},
    {"V_palik", {3.5512f, 3.7045f, 3.0370f}, {2.8972f, 3.0466f, 3.4223f}},
    {"W", {3.6246f, 3.4825f, 3.2972f}, {2.9044f, 2.7482f, 2.5000f}},
    {"a-C", {2.4431f, 2.3493f, 2.1645f}, {0.7373f, 0.8423f, 0.8967f}},
    {"d-C", {2.4121f, 2.4235f, 2.4498f}, {0.0000f, 0.0000f, 0.0000f}},
    {"d-C_palik", {2.4121f, 2.4235f, 2.4498f}, {0.0000f, 0.0000f, 0.0000f}},
    {"none", {0.0f, 0.0f, 0.0f}, {1.0f, 1.0f, 1.0f}},
}};

[[nodiscard]] inline std::optional<NamedConductor> named_conductor(std::string_view name) {
    for (const NamedConductor& c : named_conductors) {
        if (c.name == name) {
            return c;
        }
    }
    return std::nullopt;
}

/// The index of refraction of a dielectric Mitsuba names (its documented values, at about
/// 589 nm), or none.
[[nodiscard]] inline std::optional<float> named_ior(std::string_view name) {
    static constexpr std::array<std::pair<std::string_view, float>, 23> table{{
        {"vacuum", 1.0f},      {"helium", 1.000036f},        {"hydrogen", 1.000132f},
        {"air", 1.000277f},    {"carbon dioxide", 1.00045f}, {"water", 1.3330f},
        {"acetone", 1.36f},    {"ethanol", 1.361f},          {"carbon tetrachloride", 1.461f},
        {"glycerol", 1.4729f}, {"benzene", 1.501f},          {"silicone oil", 1.52045f},
        {"bromine", 1.661f},   {"water ice", 1.31f},         {"fused quartz", 1.458f},
        {"pyrex", 1.470f},     {"acrylic glass", 1.49f},     {"polypropylene", 1.49f},
        {"bk7", 1.5046f},      {"sodium chloride", 1.544f},  {"amber", 1.55f},
        {"pet", 1.5750f},      {"diamond", 2.419f},
    }};
    for (const auto& [n, ior] : table) {
        if (n == name) {
            return ior;
        }
    }
    return std::nullopt;
}

} // namespace pt
