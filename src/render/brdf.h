// Internal to src/render (include render/renderer.h from outside the stage): the shading models.
// Lambert diffuse, wrapped for skin (the extra light scattered past the terminator, tinted by the
// subsurface colour), plus a GGX specular lobe with Smith-Schlick visibility and Schlick's Fresnel;
// and the split-sum approximation of that lobe under environment light. Each per-lane pass is a
// branch-free loop that GCC vectorises (see surface.h for the records it reads; a material's
// inputs, the roughness clamp and the skin's wrap, are taken in ShadeCache::update, surface.cpp).
#pragma once

#include "core/math.h"
#include "render/surface.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace hf::render {

// The material pass: reads base, metal and hitMask of `s`; writes the BRDF weights kd (diffuse
// albedo / pi) and f0 (a missed lane's base colour is 0, so are they).
template <int N>
[[gnu::always_inline]] inline void evaluateMaterials(SurfaceLanes<N>& s) {
  for (int c = 0; c < 3; ++c)
    for (int lane = 0; lane < N; ++lane) {
      s.kd[c][lane] = s.base[c][lane] * (1.0f - s.metal[lane]) * (1.0f / kPi);
      s.f0[c][lane] = (0.04f * (1.0f - s.metal[lane]) + s.base[c][lane] * s.metal[lane]) * s.hitMask[lane];
    }
}

// The BRDF of one light at each lane, apart from the light's colour and irradiance.
template <int N>
struct DirectBrdfLanes {
  alignas(64) float diffuse[N];     // max(n.l, 0): Lambert's cosine (times kd)
  alignas(64) float wrapped[N];     // the wrap's extra cosine (times kd and the subsurface tint; 0 without wrap)
  alignas(64) float specular[3][N]; // the GGX lobe times n.l, per colour channel
};

// The direct-light BRDF pass: reads the unit direction towards the light (lx, ly, lz) per lane and
// the shading normal, view vector, n.v, alpha, wrap and f0 of `s`; writes `out`.
template <int N>
[[gnu::always_inline]] inline void evaluateDirectBrdf(const SurfaceLanes<N>& s, const float* lx, const float* ly, const float* lz,
                                                      DirectBrdfLanes<N>& out) {
  for (int lane = 0; lane < N; ++lane) {
    float nl = lx[lane] * s.nsx[lane] + ly[lane] * s.nsy[lane] + lz[lane] * s.nsz[lane];
    float nlPositive = std::max(nl, 0.0f);
    out.diffuse[lane] = nlPositive;
    const float w = s.wrap[lane];
    out.wrapped[lane] = std::max(0.0f, (nl + w) / (1.0f + w)) - nlPositive;  // extra light of the wrap (0 without)
    float hx = lx[lane] + s.vx[lane], hy = ly[lane] + s.vy[lane], hz = lz[lane] + s.vz[lane];
    float hl2 = std::max(hx * hx + hy * hy + hz * hz, 1e-24f);
    float invH = 1.0f / std::sqrt(hl2);
    float nh = std::max(0.0f, (hx * s.nsx[lane] + hy * s.nsy[lane] + hz * s.nsz[lane]) * invH);
    float vh = std::max(0.0f, (hx * s.vx[lane] + hy * s.vy[lane] + hz * s.vz[lane]) * invH);
    float a2 = s.alpha[lane] * s.alpha[lane];
    float denom = nh * nh * (a2 - 1.0f) + 1.0f;
    float d = a2 / (kPi * denom * denom);
    float nvl = s.nv[lane];
    // Smith's masking-shadowing in Schlick's form with k = alpha / 2 (Karis 2013), over the
    // 4 (n.l) (n.v) of the microfacet denominator: one division, no square roots.
    float k = s.alpha[lane] * 0.5f;
    float visibility = 0.25f / ((nlPositive * (1.0f - k) + k) * (nvl * (1.0f - k) + k));
    float fresnelWeight = 1.0f - vh;
    float fw2 = fresnelWeight * fresnelWeight;
    fresnelWeight = fw2 * fw2 * fresnelWeight;
    float lobe = d * visibility * nlPositive;
    for (int c = 0; c < 3; ++c) out.specular[c][lane] = (s.f0[c][lane] + (1.0f - s.f0[c][lane]) * fresnelWeight) * lobe;
  }
}

// 2^x for x in [-126, 0], to about 1e-4 relative: exact exponent bits times a cubic of the
// fraction. Written so that GCC vectorises it (std::exp2 is a scalar libm call).
inline float fastExp2(float x) {
  x = std::max(x, -126.0f);
  int whole = static_cast<int>(x);
  whole -= x < static_cast<float>(whole) ? 1 : 0;  // floor
  const float f = x - static_cast<float>(whole);
  const float p = 1.0f + f * (0.6951786f + f * (0.2261401f + f * 0.0786813f));
  return p * std::bit_cast<float>(static_cast<std::uint32_t>(whole + 127) << 23);
}

// The split-sum environment BRDF of a GGX lobe, fitted analytically (Karis, "Physically Based
// Shading on Mobile", 2014): the fraction of environment light a glossy surface reflects is
// f0 * scale + bias.
inline void environmentBrdf(float roughness, float nv, float* scale, float* bias) {
  const float r0 = roughness * -1.0f + 1.0f, r1 = roughness * -0.0275f + 0.0425f;
  const float r2 = roughness * -0.572f + 1.04f, r3 = roughness * 0.022f - 0.04f;
  float a004 = std::min(r0 * r0, fastExp2(-9.28f * nv)) * r0 + r1;
  *scale = a004 * -1.04f + r2;
  *bias = a004 * 1.04f + r3;
}

}  // namespace hf::render
