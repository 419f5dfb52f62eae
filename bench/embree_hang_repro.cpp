// embree_hang_repro: standalone reproduction of the Embree hang that makes the renderer (and the
// bare loop in render_bench) trace shadow rays with a default, incoherent context.
//
// Seen with Debian 12's Embree 3.13.5 on an AVX-512 machine (AMD EPYC, 2 cores): in a two-level
// scene (a top-level scene holding one instance of a triangle-mesh scene), a rtcIntersect16 with
// the COHERENT context flag followed by a rtcOccluded16 with the COHERENT flag never returns, even
// for a single active lane starting far above the mesh. Without the instance (mesh in the top-level
// scene), without the preceding rtcIntersect16, or with an incoherent occlusion context, the same
// call returns in ~0.1 ms.
//
//   cmake --build build --target embree_hang_repro && ./build/bench/embree_hang_repro
// prints one line per case and exits 1 if a case hung (detected with a 10 s alarm).
#include <embree3/rtcore.h>

#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <unistd.h>

namespace {

void onAlarm(int) {
  static const char message[] = "HANG: rtcOccluded16 did not return within 10 s\n";
  ssize_t ignored = write(STDOUT_FILENO, message, sizeof message - 1);
  (void)ignored;
  _exit(1);
}

// 224 x 112 quads of a bumpy grid in the XY plane, z = small bumps.
RTCScene makeMesh(RTCDevice device) {
  constexpr int nx = 224, ny = 112;
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry mesh = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(mesh, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), (nx + 1) * (ny + 1)));
  auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(mesh, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2 * nx * ny));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      float x = -1.8f + 3.6f * static_cast<float>(i) / nx, y = -1.05f + 2.1f * static_cast<float>(j) / ny;
      float* p = v + 3 * (j * (nx + 1) + i);
      p[0] = x, p[1] = y, p[2] = 0.012f * std::sin(20.0f * x) * std::cos(20.0f * y);
    }
  unsigned* t = ix;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      unsigned a = static_cast<unsigned>(j * (nx + 1) + i), b = a + 1, c = a + nx + 2, d = a + nx + 1;
      unsigned tri[6] = {a, b, c, a, c, d};
      std::memcpy(t, tri, sizeof tri);
      t += 6;
    }
  rtcCommitGeometry(mesh);
  rtcAttachGeometry(scene, mesh);
  rtcReleaseGeometry(mesh);
  rtcCommitScene(scene);
  return scene;
}

RTCScene makeInstanceScene(RTCDevice device, RTCScene prototype) {
  RTCScene top = rtcNewScene(device);
  RTCGeometry instance = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(instance, prototype);
  rtcSetGeometryTimeStepCount(instance, 1);
  const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
  rtcCommitGeometry(instance);
  rtcAttachGeometry(top, instance);
  rtcReleaseGeometry(instance);
  rtcCommitScene(top);
  return top;
}

void runCase(const char* name, RTCScene scene, bool primaryFirst, bool coherentShadow) {
  if (primaryFirst) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) int valid[16];
    alignas(64) RTCRayHit16 rays;
    std::memset(&rays, 0, sizeof rays);
    for (int k = 0; k < 16; ++k) {
      valid[k] = -1;
      rays.ray.org_z[k] = 2.5f;
      rays.ray.dir_x[k] = -0.3f + 0.001f * static_cast<float>(k % 4);
      rays.ray.dir_y[k] = 0.1f + 0.001f * static_cast<float>(k / 4);
      rays.ray.dir_z[k] = -1.0f;
      rays.ray.tfar[k] = std::numeric_limits<float>::infinity();
      rays.ray.mask[k] = ~0u;
      rays.hit.geomID[k] = rays.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, scene, &context, &rays);
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  if (coherentShadow) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) int valid[16];
  alignas(64) RTCRay16 shadow;
  std::memset(&shadow, 0, sizeof shadow);
  for (int k = 0; k < 16; ++k) {
    valid[k] = k == 0 ? -1 : 0;  // one active lane is enough
    shadow.org_x[k] = -0.94f, shadow.org_y[k] = 0.40f, shadow.org_z[k] = 3.0f;
    shadow.dir_x[k] = 0.26832816f, shadow.dir_y[k] = 0.35777089f, shadow.dir_z[k] = 0.89442718f;
    shadow.tfar[k] = std::numeric_limits<float>::infinity();
    shadow.mask[k] = ~0u;
  }
  std::printf("%-58s ... ", name);
  std::fflush(stdout);
  alarm(10);
  rtcOccluded16(valid, scene, &context, &shadow);
  alarm(0);
  std::printf("returned\n");
}

}  // namespace

int main() {
  std::signal(SIGALRM, onAlarm);
  RTCDevice device = rtcNewDevice("");
  RTCScene mesh = makeMesh(device);
  RTCScene instanced = makeInstanceScene(device, mesh);
  // The hanging case last: it exits the program.
  runCase("mesh only, coherent intersect16, coherent occluded16", mesh, true, true);
  runCase("instance, no intersect16 first, coherent occluded16", instanced, false, true);
  runCase("instance, coherent intersect16, incoherent occluded16", instanced, true, false);
  runCase("instance, coherent intersect16, coherent occluded16", instanced, true, true);
  rtcReleaseScene(instanced);
  rtcReleaseScene(mesh);
  rtcReleaseDevice(device);
  return 0;
}
