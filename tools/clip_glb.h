// Writing glTF animation clips of a skinned hand from the paper's joint angles: the inverse of
// hand::convertClip (src/hand/motion_import.h), through forward kinematics. Used by
// tools/make_clip.cpp (the shipped scenes/clips/) and tests/motion_import_test.cpp.
//
// For each pose, forward kinematics (identity actor) gives each skeleton joint J its motion from
// rest in the actor's space, M_J = Rest_J^-1 World_J; in the file's space F_J = T M_J T^-1 (T the
// rigged hand's fileToActor). Every skin joint s that our skinning moves with J (RiggedHand::
// skeletonJointOf: a metacarpal with the wrist, a tip with its KNUCKLES3) gets the world matrix
// bindWorld_s F_J, and its node the local matrix world * parentWorld^-1 (parents posed first),
// written as LINEAR rotation and translation channels at the poses' times (each quaternion in the
// hemisphere of the one before). Other nodes keep their rest transform.
#pragma once

#include "anim/pose.h"
#include "hand/hand_rig.h"
#include "hand/skinned_gltf.h"
#include "skeleton/forward_kinematics.h"
#include "skeleton/skeleton.h"

#include <Imath/ImathMatrixAlgo.h>
#include <Imath/ImathQuat.h>
#include <tiny_gltf.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace hf::clip_glb {

struct Keyframe {
  double time = 0;   // seconds
  anim::Pose pose;   // radians (anim::Pose's units)
};

struct Clip {
  std::string name;
  std::vector<Keyframe> keys;  // ascending times
};

// The hand a clip is written for: its file, loaded and rigged, and the skeleton built around it.
struct Rig {
  hand::SkinnedHand hand;
  hand::RiggedHand rigged;
  skeleton::Skeleton skeleton;
};

inline Rig makeRig(const std::filesystem::path& handFile, script::Side side) {
  Rig rig;
  rig.hand = hand::loadSkinnedGltf(handFile);
  const script::Program program;
  rig.rigged = hand::rigSkinnedHand(rig.hand, side, skeleton::buildDefaultSkeleton(program));
  std::optional<skeleton::HandLayout> layouts[2];
  layouts[static_cast<int>(side)] = rig.rigged.layout;
  rig.skeleton = skeleton::buildSkeleton(program, layouts);
  return rig;
}

namespace detail {

inline Imath::M44d toDouble(const Mat44f& m) {
  Imath::M44d out;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) out[i][j] = m[i][j];
  return out;
}

// A node's local matrix from its TRS or matrix (row vectors), as the loaders read it.
inline Imath::M44d localMatrix(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) {
    const std::vector<double>& m = node.matrix;
    return Imath::M44d(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], m[12], m[13], m[14], m[15]);
  }
  Imath::M44d scale, rotation, translation;
  if (node.scale.size() == 3) scale.setScale(Imath::V3d(node.scale[0], node.scale[1], node.scale[2]));
  if (node.rotation.size() == 4) rotation = Imath::Quatd(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized().toMatrix44();
  if (node.translation.size() == 3) translation.setTranslation(Imath::V3d(node.translation[0], node.translation[1], node.translation[2]));
  return scale * rotation * translation;
}

inline int addView(tinygltf::Model& model, int buffer, const void* bytes, std::size_t size) {
  std::vector<unsigned char>& data = model.buffers[std::size_t(buffer)].data;
  while (data.size() % 4 != 0) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = buffer;
  view.byteOffset = data.size();
  view.byteLength = size;
  const auto* first = static_cast<const unsigned char*>(bytes);
  data.insert(data.end(), first, first + size);
  model.bufferViews.push_back(view);
  return int(model.bufferViews.size()) - 1;
}

inline int addAccessor(tinygltf::Model& model, int buffer, const std::vector<float>& values, int type, int components) {
  tinygltf::Accessor accessor;
  accessor.bufferView = addView(model, buffer, values.data(), values.size() * sizeof(float));
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.type = type;
  accessor.count = values.size() / std::size_t(components);
  if (type == TINYGLTF_TYPE_SCALAR) {  // glTF requires min and max on a sampler's input
    accessor.minValues = {values.front()};
    accessor.maxValues = {values.back()};
  }
  model.accessors.push_back(accessor);
  return int(model.accessors.size()) - 1;
}

}  // namespace detail

// Writes `out` (.glb): the nodes of `handFile` (and with `withMesh` its meshes, skin and materials,
// a whole animated hand; without, the node tree alone) and one animation per clip. Throws
// std::runtime_error when tinygltf cannot read or write.
// Long: the nodes posed per key in parent order, then the channels written; one linear pass.
inline void writeClip(const std::filesystem::path& handFile, const std::filesystem::path& out, const Rig& rig, const std::vector<Clip>& clips,
                      bool withMesh) {
  tinygltf::TinyGLTF io;
  tinygltf::Model source;
  std::string error, warning;
  if (!io.LoadBinaryFromFile(&source, &error, &warning, handFile.string())) throw std::runtime_error(handFile.string() + ": " + error);
  tinygltf::Model model;
  if (withMesh) {
    model = source;
  } else {
    model.asset.version = "2.0";
    model.asset.generator = "handfactory tools/make_clip";
    model.nodes = source.nodes;
    for (tinygltf::Node& node : model.nodes) {
      node.mesh = -1;
      node.skin = -1;
    }
    model.scenes = source.scenes;
    model.defaultScene = source.defaultScene;
  }
  // A .glb has one binary chunk: the animation data goes at the end of the first buffer.
  if (model.buffers.empty()) model.buffers.emplace_back();
  const int buffer = 0;
  const std::size_t nodeCount = model.nodes.size();
  std::vector<int> parent(nodeCount, -1);
  for (std::size_t n = 0; n < nodeCount; ++n)
    for (int child : model.nodes[n].children) parent[std::size_t(child)] = int(n);
  // Which skeleton joint moves each node (-1: none).
  std::vector<int> jointOfNode(nodeCount, -1);
  std::vector<int> skinJointOfNode(nodeCount, -1);
  for (std::size_t s = 0; s < rig.hand.joints.size(); ++s) {
    jointOfNode[std::size_t(rig.hand.joints[s].node)] = rig.skeleton.find(rig.rigged.skeletonJointOf[s]);
    skinJointOfNode[std::size_t(rig.hand.joints[s].node)] = int(s);
  }
  const Imath::M44d toActor = detail::toDouble(rig.rigged.fileToActor);
  const Imath::M44d toFile = toActor.inverse();
  for (const Clip& clip : clips) {
    std::vector<float> times;
    std::vector<std::vector<float>> rotations(nodeCount), translations(nodeCount);
    std::vector<Mat44f> frames(rig.skeleton.size());
    for (const Keyframe& key : clip.keys) {
      times.push_back(float(key.time));
      skeleton::LocalToWorldJob fk;
      fk.skeleton = &rig.skeleton;
      fk.pose = &key.pose;
      fk.worldFrames = frames;
      if (!fk.Run()) throw std::runtime_error("forward kinematics refused the pose");
      std::vector<Imath::M44d> world(nodeCount);
      std::vector<char> done(nodeCount, 0);
      for (std::size_t n = 0; n < nodeCount; ++n) {
        std::vector<std::size_t> chain;
        for (int up = int(n); up >= 0 && !done[std::size_t(up)]; up = parent[std::size_t(up)]) chain.push_back(std::size_t(up));
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
          const std::size_t node = *it;
          const Imath::M44d parentWorld = parent[node] >= 0 ? world[std::size_t(parent[node])] : Imath::M44d();
          const int joint = jointOfNode[node];
          if (joint < 0) {
            world[node] = detail::localMatrix(model.nodes[node]) * parentWorld;
          } else {
            const skeleton::SkeletonJoint& j = rig.skeleton.joints[std::size_t(joint)];
            const Imath::M44d motion = detail::toDouble(j.restFrame).inverse() * detail::toDouble(frames[std::size_t(joint)]);
            const Imath::M44d bind = detail::toDouble(rig.hand.joints[std::size_t(skinJointOfNode[node])].bindWorld);
            world[node] = bind * (toActor * motion * toFile);
            const Imath::M44d local = world[node] * parentWorld.inverse();
            Imath::M44d rotation = local;
            Imath::V3d rows[3];
            for (int r = 0; r < 3; ++r) rows[r] = Imath::V3d(local[r][0], local[r][1], local[r][2]).normalized();
            for (int r = 0; r < 3; ++r)
              for (int c = 0; c < 3; ++c) rotation[r][c] = rows[r][c];
            rotation[3][0] = rotation[3][1] = rotation[3][2] = 0;
            Imath::Quatd q = Imath::extractQuat(rotation).normalized();
            // Each key in the hemisphere of the one before: q and -q are one rotation, but a
            // CUBICSPLINE (or any non-slerp reader) between opposite signs turns the long way round.
            std::vector<float>& previous = rotations[node];
            if (!previous.empty()) {
              const std::size_t last = previous.size() - 4;
              const double dot = q.v.x * previous[last] + q.v.y * previous[last + 1] + q.v.z * previous[last + 2] + q.r * previous[last + 3];
              if (dot < 0) q = -q;
            }
            rotations[node].insert(rotations[node].end(), {float(q.v.x), float(q.v.y), float(q.v.z), float(q.r)});
            translations[node].insert(translations[node].end(), {float(local[3][0]), float(local[3][1]), float(local[3][2])});
          }
          done[node] = 1;
        }
      }
    }
    tinygltf::Animation animation;
    animation.name = clip.name;
    const int input = detail::addAccessor(model, buffer, times, TINYGLTF_TYPE_SCALAR, 1);
    for (std::size_t n = 0; n < nodeCount; ++n) {
      if (rotations[n].empty()) continue;
      for (const bool rotation : {true, false}) {
        tinygltf::AnimationSampler sampler;
        sampler.input = input;
        sampler.output = rotation ? detail::addAccessor(model, buffer, rotations[n], TINYGLTF_TYPE_VEC4, 4)
                                  : detail::addAccessor(model, buffer, translations[n], TINYGLTF_TYPE_VEC3, 3);
        sampler.interpolation = "LINEAR";
        animation.samplers.push_back(sampler);
        tinygltf::AnimationChannel channel;
        channel.sampler = int(animation.samplers.size()) - 1;
        channel.target_node = int(n);
        channel.target_path = rotation ? "rotation" : "translation";
        animation.channels.push_back(channel);
      }
    }
    model.animations.push_back(animation);
  }
  if (!io.WriteGltfSceneToFile(&model, out.string(), true, true, false, true)) throw std::runtime_error("cannot write " + out.string());
}

}  // namespace hf::clip_glb
