// Reading a glTF file's node tree and the rotation channels of its animations, and sampling them
// (motion_import.h).
#include "hand/motion_import.h"

#include "mesh/gltf_document.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace hf::hand {

namespace {

using namespace mesh::gltf_document;

// A sampler's quaternion element `i` (FLOAT, or the normalized integer types glTF allows).
Imath::Quatd readQuat(const AccessorData& data, std::size_t i) {
  const unsigned char* p = data.first + i * data.stride;
  double c[4] = {0, 0, 0, 0};
  for (int k = 0; k < 4; ++k) {
    switch (data.componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float v;
        std::memcpy(&v, p + 4 * k, 4);
        c[k] = v;
        break;
      }
      case TINYGLTF_COMPONENT_TYPE_BYTE: c[k] = std::max(static_cast<signed char>(p[k]) / 127.0, -1.0); break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: c[k] = p[k] / 255.0; break;
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        std::int16_t v;
        std::memcpy(&v, p + 2 * k, 2);
        c[k] = std::max(v / 32767.0, -1.0);
        break;
      }
      default: {
        std::uint16_t v;
        std::memcpy(&v, p + 2 * k, 2);
        c[k] = v / 65535.0;
      }
    }
  }
  return Imath::Quatd(c[3], c[0], c[1], c[2]);  // glTF's (x, y, z, w)
}

RotationChannel readChannel(const GltfReader& reader, const tinygltf::Model& gltf, const tinygltf::Animation& animation,
                            const tinygltf::AnimationChannel& channel, const std::string& where) {
  if (channel.sampler < 0 || std::size_t(channel.sampler) >= animation.samplers.size()) reader.fail(where + ": sampler " + std::to_string(channel.sampler) + " is out of range");
  const tinygltf::AnimationSampler& sampler = animation.samplers[std::size_t(channel.sampler)];
  RotationChannel out;
  out.node = channel.target_node;
  if (sampler.interpolation == "STEP") out.interpolation = ClipInterpolation::Step;
  else if (sampler.interpolation == "CUBICSPLINE") out.interpolation = ClipInterpolation::CubicSpline;
  else if (sampler.interpolation.empty() || sampler.interpolation == "LINEAR") out.interpolation = ClipInterpolation::Linear;
  else reader.fail(where + ": unknown interpolation '" + mesh::printableExcerpt(sampler.interpolation) + "'");
  const AccessorData times = reader.accessorData(sampler.input, where + " input", TINYGLTF_TYPE_SCALAR);
  if (times.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) reader.fail(where + " input: has component type " + componentTypeName(times.componentType) + ", expected FLOAT");
  out.times.resize(times.count);
  for (std::size_t i = 0; i < times.count; ++i) {
    float t;
    std::memcpy(&t, times.first + i * times.stride, 4);
    if (!std::isfinite(t) || t < 0 || t > 1e6f) reader.fail(where + " input: time " + std::to_string(i) + " is not a finite time in [0, 1e6] s");
    if (i > 0 && !(t > out.times[i - 1])) reader.fail(where + " input: times must increase (time " + std::to_string(i) + ")");
    out.times[i] = t;
  }
  const AccessorData values = reader.accessorData(sampler.output, where + " output", TINYGLTF_TYPE_VEC4);
  if (values.componentType == TINYGLTF_COMPONENT_TYPE_INT || values.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT ||
      values.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE)
    reader.fail(where + " output: has component type " + componentTypeName(values.componentType) + ", expected FLOAT or a normalized integer type");
  const std::size_t per = out.interpolation == ClipInterpolation::CubicSpline ? 3 : 1;
  if (values.count != per * times.count)
    reader.fail(where + " output: has " + std::to_string(values.count) + " rotations for " + std::to_string(times.count) + " times" +
                (per == 3 ? " (CUBICSPLINE needs three per time)" : ""));
  out.values.resize(values.count);
  for (std::size_t i = 0; i < values.count; ++i) {
    Imath::Quatd q = readQuat(values, i);
    const double length = q.length();
    if (!std::isfinite(length)) reader.fail(where + " output: rotation " + std::to_string(i) + " is not finite");
    const bool tangent = per == 3 && i % 3 != 1;
    if (!tangent) {
      if (!(length > 0)) reader.fail(where + " output: rotation " + std::to_string(i) + " is a zero quaternion");
      q /= length;
    }
    out.values[i] = q;
  }
  (void)gltf;
  return out;
}

Imath::Quatd sampleChannel(const RotationChannel& channel, double time) {
  const std::vector<double>& t = channel.times;
  const bool cubic = channel.interpolation == ClipInterpolation::CubicSpline;
  auto value = [&](std::size_t i) { return channel.values[cubic ? 3 * i + 1 : i]; };
  if (time <= t.front()) return value(0);
  if (time >= t.back()) return value(t.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin()) - 1;
  const double span = t[i + 1] - t[i];
  const double u = (time - t[i]) / span;
  switch (channel.interpolation) {
    case ClipInterpolation::Step: return value(i);
    case ClipInterpolation::Linear: return Imath::slerpShortestArc(value(i), value(i + 1), u);
    case ClipInterpolation::CubicSpline: break;
  }
  // glTF's cubic Hermite spline: v_i, its out-tangent b_i, v_i+1 and its in-tangent a_i+1, the
  // tangents scaled by the span; the result normalised.
  const double u2 = u * u, u3 = u2 * u;
  const Imath::Quatd& b = channel.values[3 * i + 2];
  const Imath::Quatd& a = channel.values[3 * (i + 1)];
  Imath::Quatd q = value(i) * (2 * u3 - 3 * u2 + 1) + b * (span * (u3 - 2 * u2 + u)) + value(i + 1) * (-2 * u3 + 3 * u2) + a * (span * (u3 - u2));
  const double length = q.length();
  return length > 0 ? q / length : value(i);
}

}  // namespace

int ClipFile::findNode(const std::string& name) const {
  for (std::size_t n = 0; n < nodes.size(); ++n)
    if (nodes[n].name == name) return static_cast<int>(n);
  return -1;
}

std::string ClipFile::animationList() const {
  std::string list;
  for (std::size_t a = 0; a < animations.size() && a < 20; ++a) {
    if (a) list += ", ";
    if (animations[a].name.empty()) {
      list += std::to_string(a);
      list += " (unnamed)";
    } else {
      list += '\'';
      list += mesh::printableExcerpt(animations[a].name, 60);
      list += '\'';
    }
  }
  if (animations.size() > 20) list += ", ...";
  return list;
}

ClipFile loadClipFile(const std::filesystem::path& file, const mesh::AssetPolicy& policy) {
  const tinygltf::Model gltf = readGltfFile(file, policy);
  const GltfReader reader(file, gltf, policy);
  ClipFile clip;
  clip.file = file;
  clip.hasSkin = !gltf.skins.empty();
  clip.nodes.resize(gltf.nodes.size());
  std::vector<char> hasParent(gltf.nodes.size(), 0);
  for (std::size_t n = 0; n < gltf.nodes.size(); ++n) {
    clip.nodes[n].name = gltf.nodes[n].name;
    const Imath::M44d local = reader.localMatrix(n);
    clip.nodes[n].rest = Imath::M33d(local[0][0], local[0][1], local[0][2], local[1][0], local[1][1], local[1][2], local[2][0], local[2][1], local[2][2]);
    const std::vector<double>& scale = gltf.nodes[n].scale;
    if (scale.size() == 3 && gltf.nodes[n].matrix.empty()) clip.nodes[n].scale = Imath::M33d(scale[0], 0, 0, 0, scale[1], 0, 0, 0, scale[2]);
    for (int child : gltf.nodes[n].children) {
      if (child < 0 || std::size_t(child) >= gltf.nodes.size()) reader.fail("node " + std::to_string(n) + ": child " + std::to_string(child) + " is out of range");
      if (hasParent[std::size_t(child)]) reader.fail("node " + std::to_string(child) + " has two parents: the node hierarchy must be a tree");
      hasParent[std::size_t(child)] = 1;
      clip.nodes[std::size_t(child)].parent = static_cast<int>(n);
    }
  }
  // A cycle would make the parent walk endless: every node must reach a root within the node count.
  for (std::size_t n = 0; n < clip.nodes.size(); ++n) {
    std::size_t steps = 0;
    for (int up = clip.nodes[n].parent; up >= 0; up = clip.nodes[std::size_t(up)].parent)
      if (++steps > clip.nodes.size()) reader.fail("node " + std::to_string(n) + " is its own ancestor: the node hierarchy must be a tree");
  }
  for (std::size_t a = 0; a < gltf.animations.size(); ++a) {
    const tinygltf::Animation& animation = gltf.animations[a];
    ClipAnimation& out = clip.animations.emplace_back();
    out.name = animation.name;
    for (std::size_t c = 0; c < animation.channels.size(); ++c) {
      const tinygltf::AnimationChannel& channel = animation.channels[c];
      if (channel.target_path != "rotation") continue;
      const std::string where = "animation " + std::to_string(a) + " channel " + std::to_string(c);
      if (channel.target_node < 0 || std::size_t(channel.target_node) >= gltf.nodes.size()) continue;  // glTF allows an untargeted channel
      out.rotations.push_back(readChannel(reader, gltf, animation, channel, where));
      out.duration = std::max(out.duration, out.rotations.back().times.back());
    }
  }
  return clip;
}

std::vector<Imath::M33d> sampleWorldRotations(const ClipFile& clip, int animation, double time) {
  std::vector<Imath::M33d> local(clip.nodes.size());
  for (std::size_t n = 0; n < clip.nodes.size(); ++n) local[n] = clip.nodes[n].rest;
  if (animation >= 0 && std::size_t(animation) < clip.animations.size())
    for (const RotationChannel& channel : clip.animations[std::size_t(animation)].rotations)
      local[std::size_t(channel.node)] = clip.nodes[std::size_t(channel.node)].scale * sampleChannel(channel, time).toMatrix33();
  // Parents first: a node's world is its local rotation then its parent's (row vectors).
  std::vector<Imath::M33d> world(clip.nodes.size());
  std::vector<char> done(clip.nodes.size(), 0);
  for (std::size_t n = 0; n < clip.nodes.size(); ++n) {
    std::vector<std::size_t> chain;
    for (int up = static_cast<int>(n); up >= 0 && !done[std::size_t(up)]; up = clip.nodes[std::size_t(up)].parent) chain.push_back(std::size_t(up));
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const int parent = clip.nodes[*it].parent;
      world[*it] = parent >= 0 ? local[*it] * world[std::size_t(parent)] : local[*it];
      done[*it] = 1;
    }
  }
  return world;
}

}  // namespace hf::hand
