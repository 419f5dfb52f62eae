// The timeline: key times, frame ranges and in-between values; the Kochanek-Bartels spline.
#include "anim/spline.h"
#include "anim/timeline.h"
#include "script/parser.h"
#include "script/resolve.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

using namespace hf;
using anim::SplineKey;

namespace {
script::Program resolve(const std::string& text) {
  static script::SourceManager sources;  // FileLocs in the Program point into it
  script::Diagnostics diagnostics;
  const script::SourceFile& file = sources.addText("anim.hf", text);
  script::Program program = script::resolveCommands(script::parseCommands(file, diagnostics), "anim.hf", diagnostics);
  EXPECT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  return program;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

double value(const std::vector<SplineKey>& keys, double t) { return anim::evaluateSpline(keys, t); }

// splineDerivative at a key is the right derivative; the left one is the limit from below.
double rightDerivative(const std::vector<SplineKey>& keys, double t) { return anim::splineDerivative(keys, t); }
double leftDerivative(const std::vector<SplineKey>& keys, double t) {
  return anim::splineDerivative(keys, std::nextafter(t, -kInf));
}

// One-sided second-order finite differences (error O(h^2)), independent of splineDerivative.
template <class F>
double leftDifference(F f, double t, double h) {
  return (3 * f(t) - 4 * f(t - h) + f(t - 2 * h)) / (2 * h);
}
template <class F>
double rightDifference(F f, double t, double h) {
  return (-3 * f(t) + 4 * f(t + h) - f(t + 2 * h)) / (2 * h);
}

// The maximum / minimum of the curve over samples strictly inside (a, b).
double maxInside(const std::vector<SplineKey>& keys, double a, double b) {
  double m = -kInf;
  for (int i = 1; i < 1000; ++i) m = std::max(m, value(keys, a + (b - a) * i / 1000.0));
  return m;
}
double minInside(const std::vector<SplineKey>& keys, double a, double b) {
  double m = kInf;
  for (int i = 1; i < 1000; ++i) m = std::min(m, value(keys, a + (b - a) * i / 1000.0));
  return m;
}

// Random keys: increasing times with gaps in [0.05, 3] s, values in [-100, 100], t, c, b in [-1, 1].
std::vector<SplineKey> randomKeys(std::mt19937& rng, int count) {
  std::uniform_real_distribution<double> gap(0.05, 3), val(-100, 100), tcb(-1, 1);
  std::vector<SplineKey> keys;
  double time = gap(rng) - 1;
  for (int i = 0; i < count; ++i) {
    keys.push_back({time, val(rng), tcb(rng), tcb(rng), tcb(rng)});
    time += gap(rng);
  }
  return keys;
}
}  // namespace

// --- The spline ------------------------------------------------------------------------------------

TEST(Spline, HitsEveryKeyExactly) {
  std::mt19937 rng(1984);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<SplineKey> keys = randomKeys(rng, 2 + trial % 15);
    for (const SplineKey& k : keys) EXPECT_EQ(value(keys, k.time), k.value) << "trial " << trial << " at t = " << k.time;
  }
}

TEST(Spline, NoKeysGiveZeroAndOneKeyIsConstant) {
  EXPECT_EQ(anim::evaluateSpline({}, 3.0), 0);
  EXPECT_EQ(anim::splineDerivative({}, 3.0), 0);
  std::vector<SplineKey> one = {{2.0, 7.5, 0.3, -0.4, 0.9}};
  for (double t : {-1e9, 0.0, 2.0, 2.5, 1e9}) {
    EXPECT_EQ(value(one, t), 7.5);
    EXPECT_EQ(anim::splineDerivative(one, t), 0);
  }
}

TEST(Spline, HoldsConstantBeforeTheFirstKeyAndAfterTheLast) {
  std::vector<SplineKey> keys = {{1, 3}, {2, -4}, {4, 8}, {5, 6}};
  for (double t : {-1e12, -3.0, 0.0, 0.999, 1.0}) EXPECT_EQ(value(keys, t), 3) << t;
  for (double t : {5.0, 5.001, 9.0, 1e12}) EXPECT_EQ(value(keys, t), 6) << t;
  for (double t : {-3.0, 0.5, 5.0, 7.0}) EXPECT_EQ(anim::splineDerivative(keys, t), 0) << t;
  // The end keys have zero tangents: the curve leaves the first key and reaches the last at rest,
  // so there is no velocity jump where the hold begins.
  EXPECT_EQ(rightDerivative(keys, 1), 0);
  EXPECT_NEAR(leftDerivative(keys, 5), 0, 1e-12);
  auto f = [&](double t) { return value(keys, t); };
  EXPECT_NEAR(rightDifference(f, 1, 1e-4), 0, 1e-6);
  EXPECT_NEAR(leftDifference(f, 5, 1e-4), 0, 1e-6);
}

TEST(Spline, TwoKeysEaseMonotonicallyBetweenTheirValues) {
  std::vector<SplineKey> keys = {{1, 10}, {3, -5}};
  double previous = 10;
  for (int i = 1; i < 200; ++i) {
    double v = value(keys, 1 + 2 * i / 200.0);
    EXPECT_LT(v, 10);
    EXPECT_GT(v, -5);
    EXPECT_LT(v, previous) << "not strictly decreasing at sample " << i;
    previous = v;
  }
  EXPECT_DOUBLE_EQ(value(keys, 2), 2.5);  // a symmetric ease: half way at half time
  EXPECT_EQ(rightDerivative(keys, 1), 0);
  EXPECT_NEAR(leftDerivative(keys, 3), 0, 1e-12);
  EXPECT_DOUBLE_EQ(anim::splineDerivative(keys, 2), -15.0 / 2 * 1.5);  // smoothstep' (1/2) = 3/2
}

TEST(Spline, IsC1AtAKeyWithZeroContinuity) {
  // Evenly spaced, with tension and bias at the key: c = 0 still joins the two segments smoothly.
  std::vector<SplineKey> keys = {{0, 0}, {1, 2, 0.3, 0, 0.4}, {2, 1, -0.5, 0, -0.7}, {3, 3}};
  auto f = [&](double t) { return value(keys, t); };
  for (double t : {1.0, 2.0}) {
    double left = leftDerivative(keys, t), right = rightDerivative(keys, t);
    EXPECT_NEAR(left, right, 1e-12) << "at key t = " << t;
    EXPECT_GT(std::abs(right), 0.1);  // not trivially zero
    EXPECT_NEAR(leftDifference(f, t, 1e-4), right, 1e-6);
    EXPECT_NEAR(rightDifference(f, t, 1e-4), right, 1e-6);
  }
}

TEST(Spline, NonZeroContinuityBreaksC1) {
  for (double c : {-0.5, 0.5, 1.0}) {
    std::vector<SplineKey> keys = {{0, 0}, {1, 2, 0, c, 0}, {2, 1}};
    auto f = [&](double t) { return value(keys, t); };
    double left = leftDerivative(keys, 1), right = rightDerivative(keys, 1);
    // K&B: incoming ((1-c)(p1-p0) + (1+c)(p2-p1)) / 2, outgoing ((1+c)(p1-p0) + (1-c)(p2-p1)) / 2.
    EXPECT_NEAR(left, ((1 - c) * 2 + (1 + c) * -1) / 2, 1e-12) << "c = " << c;
    EXPECT_NEAR(right, ((1 + c) * 2 + (1 - c) * -1) / 2, 1e-12) << "c = " << c;
    EXPECT_GT(std::abs(left - right), 1.0) << "c = " << c;
    EXPECT_NEAR(leftDifference(f, 1, 1e-4), left, 1e-6);
    EXPECT_NEAR(rightDifference(f, 1, 1e-4), right, 1e-6);
  }
}

TEST(Spline, TensionOneStopsTheCurveAtTheKey) {
  std::vector<SplineKey> keys = {{0, 0}, {1, 2, 1, 0.3, -0.6}, {2.5, 5}, {3, 1}};
  auto f = [&](double t) { return value(keys, t); };
  EXPECT_EQ(rightDerivative(keys, 1), 0);
  EXPECT_NEAR(leftDerivative(keys, 1), 0, 1e-12);
  EXPECT_NEAR(leftDifference(f, 1, 1e-4), 0, 1e-6);
  EXPECT_NEAR(rightDifference(f, 1, 1e-4), 0, 1e-6);
  keys[1].tension = 0;  // the same key with no tension does move through it
  EXPECT_GT(rightDerivative(keys, 1), 0.5);
}

TEST(Spline, BiasShiftsTheOvershootAfterOrBeforeTheKey) {
  // A peak 0, 1, 0: no bias has a flat top at the key; positive bias carries the rise on past it
  // (the overshoot comes after the key), negative bias arrives early (it comes before).
  auto peak = [](double b) { return std::vector<SplineKey>{{0, 0}, {1, 1, 0, 0, b}, {2, 0}}; };
  EXPECT_LE(maxInside(peak(0), 0, 1), 1);
  EXPECT_LE(maxInside(peak(0), 1, 2), 1);
  EXPECT_LE(maxInside(peak(1), 0, 1), 1);
  EXPECT_GT(maxInside(peak(1), 1, 2), 1.05);
  EXPECT_GT(maxInside(peak(-1), 0, 1), 1.05);
  EXPECT_LE(maxInside(peak(-1), 1, 2), 1);
  EXPECT_GT(maxInside(peak(0.5), 1, 2), 1);  // a partial bias, partial effect, same side
  EXPECT_LT(maxInside(peak(0.5), 1, 2), maxInside(peak(1), 1, 2));

  // A step 0, 0, 1, 1: Catmull-Rom dips before the rise and overshoots after it. Positive bias
  // removes the anticipation and doubles the overshoot; negative bias does the opposite.
  auto step = [](double b) { return std::vector<SplineKey>{{0, 0}, {1, 0, 0, 0, b}, {2, 1, 0, 0, b}, {3, 1}}; };
  EXPECT_LT(minInside(step(0), 0, 1), 0);
  EXPECT_GT(maxInside(step(0), 2, 3), 1);
  EXPECT_EQ(minInside(step(1), 0, 1), 0);
  EXPECT_GT(maxInside(step(1), 2, 3), maxInside(step(0), 2, 3));
  EXPECT_LT(minInside(step(-1), 0, 1), minInside(step(0), 0, 1));
  EXPECT_EQ(maxInside(step(-1), 2, 3), 1);
}

namespace {
// The same spline WITHOUT K&B's uneven-spacing adjustment: the unit-spacing tangents used as they
// are in every segment, whatever its length. Written out here, independently of spline.cpp.
double unadjusted(const std::vector<SplineKey>& k, double time) {
  auto tangentAt = [&](std::size_t i, bool outgoing) {
    if (i == 0 || i + 1 == k.size()) return 0.0;
    double t = k[i].tension, c = k[i].continuity, b = k[i].bias;
    double a = outgoing ? (1 + c) : (1 - c), d = outgoing ? (1 - c) : (1 + c);
    return (1 - t) * a * (1 + b) / 2 * (k[i].value - k[i - 1].value) + (1 - t) * d * (1 - b) / 2 * (k[i + 1].value - k[i].value);
  };
  std::size_t i = 0;
  while (i + 2 < k.size() && k[i + 1].time <= time) ++i;
  double dt = k[i + 1].time - k[i].time, s = (time - k[i].time) / dt;
  double m0 = tangentAt(i, true), m1 = tangentAt(i + 1, false);
  return (2 * s * s * s - 3 * s * s + 1) * k[i].value + (s * s * s - 2 * s * s + s) * m0 +
         (-2 * s * s * s + 3 * s * s) * k[i + 1].value + (s * s * s - s * s) * m1;
}
}  // namespace

TEST(Spline, UnevenSpacingKeepsTheSpeedContinuousAcrossAKey) {
  // Key 1 has 1 s before it and 3 s after it.
  std::vector<SplineKey> keys = {{0, 0}, {1, 1, 0.2, 0, -0.3}, {4, 5}, {5, 4}};
  auto f = [&](double t) { return value(keys, t); };
  double left = leftDerivative(keys, 1), right = rightDerivative(keys, 1);
  EXPECT_NEAR(left, right, 1e-12);
  EXPECT_NEAR(leftDifference(f, 1, 1e-4), right, 1e-6);
  EXPECT_NEAR(rightDifference(f, 1, 1e-4), right, 1e-6);
  // K&B's tangent d (per unit s) becomes 2 d / (Δ- + Δ+) per second on both sides.
  double d = 0.8 * 0.7 / 2 * 1 + 0.8 * 1.3 / 2 * 4;
  EXPECT_NEAR(right, 2 * d / (1 + 3), 1e-12);

  // Without the adjustment the curve arrives at d / Δ- and leaves at d / Δ+: a 3x speed jump.
  auto g = [&](double t) { return unadjusted(keys, t); };
  EXPECT_NEAR(g(1), 1, 1e-15);
  double unadjustedLeft = leftDifference(g, 1, 1e-4), unadjustedRight = rightDifference(g, 1, 1e-4);
  EXPECT_NEAR(unadjustedLeft, d / 1, 1e-6);
  EXPECT_NEAR(unadjustedRight, d / 3, 1e-6);
  EXPECT_GT(std::abs(unadjustedLeft - unadjustedRight), 1.0);
  // With even spacing the adjustment is the identity: both versions agree everywhere.
  std::vector<SplineKey> even = {{0, 0}, {1, 1, 0.2, 0.4, -0.3}, {2, 5}, {3, 4, -0.5, 0, 0.5}, {4, 2}};
  for (double t = 0; t < 4; t += 0.0625) EXPECT_NEAR(value(even, t), unadjusted(even, t), 1e-12) << t;
}

TEST(Spline, IsCatmullRomOnEvenlySpacedInteriorSegments) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> val(-10, 10);
  const double h = 0.5;  // even, but not 1 s
  std::vector<SplineKey> keys;
  for (int i = 0; i < 8; ++i) keys.push_back({2 + i * h, val(rng)});
  // Textbook Catmull-Rom between P1 and P2 (Catmull & Rom 1974, uniform parametrisation).
  auto catmullRom = [](double p0, double p1, double p2, double p3, double s) {
    return 0.5 * (2 * p1 + (-p0 + p2) * s + (2 * p0 - 5 * p1 + 4 * p2 - p3) * s * s + (-p0 + 3 * p1 - 3 * p2 + p3) * s * s * s);
  };
  for (std::size_t i = 1; i + 2 < keys.size(); ++i) {  // segments whose two keys are both interior
    for (double s = 0; s <= 1; s += 1.0 / 64) {
      double t = keys[i].time + s * h;
      double expected = catmullRom(keys[i - 1].value, keys[i].value, keys[i + 1].value, keys[i + 2].value, s);
      EXPECT_NEAR(value(keys, t), expected, 1e-12) << "segment " << i << ", s = " << s;
    }
  }
}

TEST(Spline, StaysFiniteForTinyAndHugeTimeGaps) {
  std::vector<SplineKey> keys = {{0, 0}, {1e-6, 1}, {1e6, -3, 0.5, 0, 0.5}, {1e6 + 1e-6, 2}, {2e6, 1, 0, 0.9, -0.2}, {3e6, 0}};
  std::vector<double> times;
  for (const SplineKey& k : keys) {
    times.insert(times.end(), {k.time, std::nextafter(k.time, -kInf), std::nextafter(k.time, kInf)});
  }
  for (std::size_t i = 0; i + 1 < keys.size(); ++i)
    for (double s : {1e-12, 1e-6, 0.25, 0.5, 0.75, 1 - 1e-6})
      times.push_back(keys[i].time + s * (keys[i + 1].time - keys[i].time));
  for (double t : times) {
    double v = value(keys, t), d = anim::splineDerivative(keys, t);
    EXPECT_TRUE(std::isfinite(v)) << t;
    EXPECT_TRUE(std::isfinite(d)) << t;
    EXPECT_LT(std::abs(v), 1e3) << t;  // overshoot stays of the order of the values
  }
  for (const SplineKey& k : keys) EXPECT_EQ(value(keys, k.time), k.value);
  // Gaps of 1e6 s and 1e-6 s on either side of a key (t = 1e6): the speed is still continuous.
  double left = leftDerivative(keys, 1e6), right = rightDerivative(keys, 1e6);
  EXPECT_NE(right, 0);
  EXPECT_NEAR(left / right, 1, 1e-9);
  // And the other way round (t = 1e-6). One ulp below the key the 1e-6 s segment's curvature
  // (~1e12 / s^2) already moves the slope by a few 1e-4 of itself, hence the looser tolerance.
  left = leftDerivative(keys, 1e-6), right = rightDerivative(keys, 1e-6);
  EXPECT_NE(right, 0);
  EXPECT_NEAR(left / right, 1, 1e-3);
}

TEST(Spline, UnsortedKeysGiveFiniteValuesNotUndefinedBehaviour) {
  // The precondition is broken on purpose (equal and decreasing times); run under ASan/UBSan too.
  std::vector<SplineKey> keys = {{0, 1}, {2, 4}, {2, 5}, {1, -2}, {3, 0}, {2.5, 7}, {4, 1}};
  for (double t = -1; t <= 5; t += 0.01) {
    EXPECT_TRUE(std::isfinite(value(keys, t))) << t;
    EXPECT_TRUE(std::isfinite(anim::splineDerivative(keys, t))) << t;
  }
  EXPECT_TRUE(std::isnan(value(keys, std::nan(""))));
}

// --- The timeline ----------------------------------------------------------------------------------

TEST(Timeline, KeysDefaultToTheirNumberInSeconds) {
  script::Program program = resolve("KEY 3 7.5\n");
  anim::Timeline timeline(program);
  EXPECT_EQ(timeline.keyTime(1), 1.0);
  EXPECT_EQ(timeline.keyTime(3), 7.5);
  EXPECT_EQ(timeline.keyTime(10), 10.0);
}

TEST(Timeline, FramesAreTimesTimesFps) {
  script::Program program = resolve("FPS 25\n");
  anim::Timeline timeline(program);
  EXPECT_DOUBLE_EQ(timeline.frameTime(50), 2.0);
  EXPECT_DOUBLE_EQ(timeline.frameTime(0), 0.0);
}

TEST(Timeline, FrameRangeFromKeysOrFrames) {
  EXPECT_EQ(anim::Timeline(resolve("CAMERA FOV 1 3 1 40\n")).frameRange(), std::make_pair(24, 72));
  EXPECT_EQ(anim::Timeline(resolve("FPS 10\nKEY 1 0.04\nCAMERA FOV 1 3 2 40\n")).frameRange(), std::make_pair(0, 30));
  EXPECT_EQ(anim::Timeline(resolve("CAMERA FOV 1 3 1 40\nFRAMES 5 9\n")).frameRange(), std::make_pair(5, 9));
  EXPECT_EQ(anim::Timeline(resolve("")).frameRange(), std::make_pair(1, 1));
}

TEST(Timeline, EvaluateHitsKeysAndHoldsOutside) {
  script::Program program = resolve("CAMERA FOV 1 1 1 20\nCAMERA FOV 3 3 1 60\n");
  anim::Timeline timeline(program);
  const script::Track& fov = *program.findTrack("CAMERA.FOV");
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 1.0), 20);
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 3.0), 60);
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 0.0), 20);
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 9.0), 60);
  // Two keys ease in and out (zero speed at both): half way at half time, a quarter of the way
  // (smoothstep(1/4) = 5/32) well before a quarter of the time.
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 2.0), 40);
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 1.5), 20 + 40 * 5.0 / 32);
  EXPECT_EQ(timeline.derivative(fov, 1.0), 0);
  EXPECT_DOUBLE_EQ(timeline.derivative(fov, 2.0), 30);  // 40 over 2 s, times smoothstep'(1/2) = 3/2
}

TEST(Timeline, TrackWithoutKeysKeepsItsRestValue) {
  script::Program program = resolve("CAMERA FOV 55\n");
  anim::Timeline timeline(program);
  EXPECT_EQ(timeline.evaluate(*program.findTrack("CAMERA.FOV"), 4.2), 55);
  EXPECT_EQ(timeline.derivative(*program.findTrack("CAMERA.FOV"), 4.2), 0);
}

TEST(Timeline, EvaluatesTheTcbSplineOfTheKeyCommands) {
  script::Program program = resolve(
      "CAMERA FOV 1 1 1 20\nCAMERA FOV 2 2 1 50\nCAMERA FOV 3 3 1 30\nCAMERA FOV 4 4 1 60\n"
      "KEY 2 1.5 TENSION 0.5 CONTINUITY -0.25 BIAS 0.75\nKEY 4 7 BIAS -1\n");
  anim::Timeline timeline(program);
  const script::Track& fov = *program.findTrack("CAMERA.FOV");
  // Key 1 at 1 s and key 3 at 3 s by default, with no shape; keys 2 and 4 from their KEY commands.
  std::vector<SplineKey> expected = {{1, 20}, {1.5, 50, 0.5, -0.25, 0.75}, {3, 30}, {7, 60, 0, 0, -1}};
  std::vector<SplineKey> keys = timeline.splineKeys(fov);
  ASSERT_EQ(keys.size(), expected.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    EXPECT_EQ(keys[i].time, expected[i].time);
    EXPECT_EQ(keys[i].value, expected[i].value);
    EXPECT_EQ(keys[i].tension, expected[i].tension);
    EXPECT_EQ(keys[i].continuity, expected[i].continuity);
    EXPECT_EQ(keys[i].bias, expected[i].bias);
  }
  for (double t = 0; t <= 8; t += 1.0 / 48) {
    EXPECT_EQ(timeline.evaluate(fov, t), anim::evaluateSpline(expected, t)) << t;
    EXPECT_EQ(timeline.derivative(fov, t), anim::splineDerivative(expected, t)) << t;
  }
  EXPECT_EQ(timeline.evaluate(fov, 1.5), 50);
  EXPECT_EQ(timeline.evaluate(fov, timeline.frameTime(72)), 30);  // key 3 at frame 72 (24 fps)
  // Continuity -0.25 at key 2 gives it a corner.
  EXPECT_GT(std::abs(timeline.derivative(fov, std::nextafter(1.5, 0.0)) - timeline.derivative(fov, 1.5)), 1);
  // Key 3 (c = 0) is smooth although its neighbours are 1.5 s and 4 s away.
  EXPECT_NEAR(timeline.derivative(fov, std::nextafter(3.0, 0.0)), timeline.derivative(fov, 3.0), 1e-12);
}

TEST(Timeline, StepKeysHoldFlatAndTensionStopsTheDipBeforeARise) {
  // FOV 40 held from key 1 to key 3 (a <key1> <key2> <step> range), then 70 at key 4.
  const char* text = "CAMERA FOV 1 3 1 40\nCAMERA FOV 4 4 1 70\n";
  script::Program loose = resolve(text);
  script::Program tight = resolve(std::string(text) + "KEY 3 3 TENSION 1\n");
  anim::Timeline looseTimeline(loose), tightTimeline(tight);
  const script::Track& looseFov = *loose.findTrack("CAMERA.FOV");
  const script::Track& tightFov = *tight.findTrack("CAMERA.FOV");
  double looseMin = 40, tightMin = 40, tightMax = 40;
  for (int frame = 24; frame <= 72; ++frame) {
    double t = looseTimeline.frameTime(frame);
    if (frame <= 48) {
      EXPECT_EQ(looseTimeline.evaluate(looseFov, t), 40) << frame;  // flat between equal keys
    }
    looseMin = std::min(looseMin, looseTimeline.evaluate(looseFov, t));
    tightMin = std::min(tightMin, tightTimeline.evaluate(tightFov, t));
    tightMax = std::max(tightMax, tightTimeline.evaluate(tightFov, t));
  }
  EXPECT_LT(looseMin, 40);     // Catmull-Rom anticipates the rise to 70 with a dip before key 3
  EXPECT_EQ(tightMin, 40);     // TENSION 1 at key 3 holds exactly until it
  EXPECT_EQ(tightMax, 40);
  EXPECT_EQ(tightTimeline.evaluate(tightFov, 3.5), 55);  // then eases from rest to rest
}

TEST(Timeline, ACopiedTrackEvaluatesLikeTheProgramsOwn) {
  script::Program program = resolve("CAMERA FOV 1 1 1 20\nCAMERA FOV 2 2 1 50\nCAMERA FOV 4 4 1 30\nKEY 2 2 BIAS 0.5\n");
  anim::Timeline timeline(program);
  const script::Track& fov = *program.findTrack("CAMERA.FOV");
  script::Track copy = fov;  // not one of the Program's tracks: evaluated without the cache
  for (double t = 0; t <= 5; t += 0.1) {
    EXPECT_EQ(timeline.evaluate(copy, t), timeline.evaluate(fov, t)) << t;
    EXPECT_EQ(timeline.derivative(copy, t), timeline.derivative(fov, t)) << t;
  }
  copy.keys[1].value = 10;  // and it is read as it is now
  EXPECT_EQ(timeline.evaluate(copy, 2), 10);
  EXPECT_EQ(timeline.evaluate(fov, 2), 50);
}
