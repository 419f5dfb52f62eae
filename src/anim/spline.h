// Kochanek-Bartels (TCB) splines over scalar keys: the in-betweens of every animated parameter.
//
// Reference: D. Kochanek, R. Bartels, "Interpolating Splines with Local Tension, Continuity, and
// Bias Control", SIGGRAPH 1984. Each segment [t_i, t_{i+1}] is a cubic Hermite curve in
// s = (t - t_i) / (t_{i+1} - t_i) from p_i to p_{i+1}, leaving key i with its outgoing tangent and
// arriving at key i+1 with that key's incoming tangent. With Δ- = t_i - t_{i-1} and Δ+ = t_{i+1} - t_i,
// an interior key i has (per unit s, in the segment that uses it)
//
//   outgoing  d_out = (1-t)(1+c)(1+b)/2 (p_i - p_{i-1}) + (1-t)(1-c)(1-b)/2 (p_{i+1} - p_i),  times 2 Δ+ / (Δ- + Δ+)
//   incoming  d_in  = (1-t)(1-c)(1+b)/2 (p_i - p_{i-1}) + (1-t)(1+c)(1-b)/2 (p_{i+1} - p_i),  times 2 Δ- / (Δ- + Δ+)
//
// The factors are K&B section 4's adjustment for uneven spacing (the 3DS convention), with time
// intervals in place of frame counts: they make the speed (d value / d time) the same on both sides
// of a key whenever c = 0, however unevenly the keys are spaced. t = c = b = 0 on evenly spaced keys
// is the Catmull-Rom spline. Tension 1 stops the curve at the key (zero tangents), continuity != 0
// gives the key a corner (c = -1 towards straight lines, c = +1 towards inverted corners), and bias
// tilts the tangent towards the previous chord (b > 0: the motion overshoots after the key) or the
// next one (b < 0: it anticipates before the key).
//
// End keys. The first and the last key have a zero tangent: the curve leaves the first key and
// arrives at the last one at rest. Outside the keys the value holds constant, so this makes the
// curve C1 everywhere (for c = 0 at the interior keys): a film TD expects no velocity jump where a
// hold begins, e.g. a camera that stops dead at its last key rather than jerking to a halt. (The
// alternative, extrapolating a tangent from the neighbouring chord, moves the key at full speed and
// then stops in a single frame.) Two keys therefore give a smooth ease-in/ease-out, strictly between
// the two values inside the segment.
#pragma once

#include <span>

namespace hf::anim {

struct SplineKey {
  double time;         // seconds
  double value;
  double tension = 0;  // t, c, b: [-1, 1] in scripts; any finite value is evaluated
  double continuity = 0;
  double bias = 0;
};

// Precondition: keys sorted by strictly increasing time, all fields finite (a resolved Program
// guarantees both). Nothing is asserted; when the order is violated the answer is merely wrong, not
// undefined behaviour: the binary search still ends on some segment, a segment of no positive length
// gives its first key's value (derivative 0), and a key whose neighbours are out of order gets zero
// tangents. A NaN time gives NaN.
//
// The value at `time`: 0 with no keys (callers give their own rest value), the key's value with
// one key, the first key's value up to its time and the last key's value from its time on, and
// the TCB spline in between (exactly p_i at t_i). O(log n), allocates nothing.
double evaluateSpline(std::span<const SplineKey> keys, double time);

// d value / d time at `time`, with the same conventions; 0 outside the keys and with fewer than two
// keys. At an interior key's exact time it is the derivative of the segment that starts there (the
// right derivative); the left derivative is the limit from below (e.g. at std::nextafter(t_i, -inf)).
// Where c != 0 the two differ.
double splineDerivative(std::span<const SplineKey> keys, double time);

}  // namespace hf::anim
