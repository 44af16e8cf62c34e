//! Lanes: the number type that every force law and integrator is written against.
//!
//! A [`Real`] is either one `f64` (a flight alone) or an [`F64x`] of `N` lanes, one
//! flight per lane (a batch). The physics is written once, generic over `R: Real`;
//! nothing in it knows the width. Its three-vectors are `R::V3`: glam's `DVec3` for
//! `f64`, [`V3`] (x, y and z apart, each a vector of lanes) for a batch.
//!
//! # Bit identity
//! Every lane operation is the IEEE operation of `f64` on that lane, in the same
//! order as the scalar code: `+ - * /` and `sqrt` are correctly rounded, there is no
//! fused multiply-add (Rust never contracts `a * b + c`), and `max`/`min` are
//! `f64::max`/`f64::min` lane by lane. Vector products follow glam's order
//! (`dot = x x' + y y' + z z'`, left to right). So lane `k` of a batch computes the
//! same bits as the same flight at `f64`, whatever the width and the instruction set.
//!
//! Branches on data become masks: [`Real::select`] picks per lane, and the scalar
//! `f64` path runs the same select (on a `bool`).
//!
//! # Instruction sets
//! [`F64x`] is plain arrays; the compiler turns its lane loops into vector
//! instructions. The step's hot loops (the link pass, the Verlet kicks, the
//! energy-budget pass) are compiled twice, for the target's baseline (SSE2 on
//! x86-64: 2 lanes a register) and for AVX2 (4 lanes a register), and the CPU picks
//! one at run time (the `multiversion` crate), so one release binary runs on any
//! x86-64 and on other architectures. Every version computes the same bits.
//!
//! ```
//! use netcast_core::lane::{F64x, Real};
//! let a = F64x::<4>::from_fn(|k| k as f64);
//! let b = (a * a + F64x::splat(1.0)).sqrt();
//! for k in 0..4 {
//!     let x = k as f64;
//!     assert_eq!(b.lane(k).to_bits(), (x * x + 1.0).sqrt().to_bits());
//! }
//! let m = a.gt(F64x::splat(1.5)); // lanes 2 and 3
//! assert_eq!(F64x::select(m, a, F64x::splat(0.0)).lane(3), 3.0);
//! assert_eq!(F64x::select(m, a, F64x::splat(0.0)).lane(1), 0.0);
//! ```

use glam::DVec3;
use std::fmt::Debug;
use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

/// A per-lane boolean: `bool` for `f64`, [`MaskX`] for a batch.
pub trait Mask: Copy + Send + Sync + Debug + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    /// Every lane set to `b`.
    fn splat(b: bool) -> Self;
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Whether every lane is set.
    fn all(self) -> bool;
    /// Lane `k`.
    fn lane(self, k: usize) -> bool;
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
}

/// A real number per lane: the scalar type of the physics.
pub trait Real:
    Copy
    + Send
    + Sync
    + Debug
    + PartialEq
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// Flights per value.
    const LANES: usize;
    /// Per-lane boolean.
    type Mask: Mask;
    /// Three-vector of this lane type.
    type V3: Vec3<Self>;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Lane `k` from `f(k)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `k`.
    fn lane(self, k: usize) -> f64;
    /// Sets lane `k`.
    fn set_lane(&mut self, k: usize, x: f64);
    /// Square root, correctly rounded.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `f64::max` per lane.
    fn max(self, o: Self) -> Self;
    /// `f64::min` per lane.
    fn min(self, o: Self) -> Self;
    /// `self < o` per lane.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self <= o` per lane.
    fn le(self, o: Self) -> Self::Mask;
    /// `self > o` per lane.
    fn gt(self, o: Self) -> Self::Mask;
    /// `self >= o` per lane.
    fn ge(self, o: Self) -> Self::Mask;
    /// `self == o` per lane.
    fn eq_lanes(self, o: Self) -> Self::Mask;
    /// Whether each lane is finite.
    fn is_finite(self) -> Self::Mask;
    /// `a` where `m` is set, else `b`, per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
}

/// A three-vector of lanes: x, y and z, each an `R`.
pub trait Vec3<R: Real>:
    Copy
    + Send
    + Sync
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Mul<R, Output = Self>
    + Div<R, Output = Self>
{
    /// The zero vector.
    const ZERO: Self;
    /// From components.
    fn new(x: R, y: R, z: R) -> Self;
    /// Every lane `v`.
    fn splat(v: DVec3) -> Self;
    /// x component.
    fn x(self) -> R;
    /// y component.
    fn y(self) -> R;
    /// z component.
    fn z(self) -> R;
    /// Dot product, `x x' + y y' + z z'` (glam's order).
    #[inline(always)]
    fn dot(self, o: Self) -> R {
        self.x() * o.x() + self.y() * o.y() + self.z() * o.z()
    }
    /// Squared length.
    #[inline(always)]
    fn length_squared(self) -> R {
        self.dot(self)
    }
    /// Length.
    #[inline(always)]
    fn length(self) -> R {
        self.dot(self).sqrt()
    }
    /// Lane `k` as a `DVec3`.
    fn lane(self, k: usize) -> DVec3;
    /// Sets lane `k`.
    fn set_lane(&mut self, k: usize, v: DVec3);
    /// `a` where `m` is set, else `b`, per lane.
    #[inline(always)]
    fn select(m: R::Mask, a: Self, b: Self) -> Self {
        Self::new(R::select(m, a.x(), b.x()), R::select(m, a.y(), b.y()), R::select(m, a.z(), b.z()))
    }
    /// Whether every component of each lane is finite.
    #[inline(always)]
    fn is_finite(self) -> R::Mask {
        self.x().is_finite() & self.y().is_finite() & self.z().is_finite()
    }
}

impl Real for f64 {
    const LANES: usize = 1;
    type Mask = bool;
    type V3 = DVec3;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, x: f64) {
        *self = x;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn eq_lanes(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

impl Vec3<f64> for DVec3 {
    const ZERO: Self = DVec3::ZERO;
    #[inline(always)]
    fn new(x: f64, y: f64, z: f64) -> Self {
        DVec3::new(x, y, z)
    }
    #[inline(always)]
    fn splat(v: DVec3) -> Self {
        v
    }
    #[inline(always)]
    fn x(self) -> f64 {
        self.x
    }
    #[inline(always)]
    fn y(self) -> f64 {
        self.y
    }
    #[inline(always)]
    fn z(self) -> f64 {
        self.z
    }
    #[inline(always)]
    fn lane(self, _: usize) -> DVec3 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: DVec3) {
        *self = v;
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

/// `N` lanes of `f64`, one flight per lane; aligned so that a batch's arrays load
/// as whole vector registers.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F64x<const N: usize>(pub [f64; N]);

/// `N` lanes of a boolean, each all ones (set) or all zeros, as a vector compare
/// leaves it: a select is then three bitwise operations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct MaskX<const N: usize>(pub [u64; N]);

macro_rules! lanewise {
    ($n:ident, |$k:ident| $e:expr) => {{
        let mut out = [Default::default(); $n];
        let mut $k = 0;
        while $k < $n {
            out[$k] = $e;
            $k += 1;
        }
        out
    }};
}

/// All ones where `b`.
#[inline(always)]
fn bits(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

impl<const N: usize> BitAnd for MaskX<N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        MaskX(lanewise!(N, |k| self.0[k] & o.0[k]))
    }
}
impl<const N: usize> BitOr for MaskX<N> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        MaskX(lanewise!(N, |k| self.0[k] | o.0[k]))
    }
}
impl<const N: usize> Not for MaskX<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        MaskX(lanewise!(N, |k| !self.0[k]))
    }
}
impl<const N: usize> Mask for MaskX<N> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        MaskX([bits(b); N])
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.iter().fold(!0, |a, &b| a & b) == !0
    }
    #[inline(always)]
    fn lane(self, k: usize) -> bool {
        self.0[k] != 0
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt, $atr:ident, $af:ident) => {
        impl<const N: usize> $tr for F64x<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                F64x(lanewise!(N, |k| self.0[k] $op o.0[k]))
            }
        }
        impl<const N: usize> $atr for F64x<N> {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}
binop!(Add, add, +, AddAssign, add_assign);
binop!(Sub, sub, -, SubAssign, sub_assign);
binop!(Mul, mul, *, MulAssign, mul_assign);

impl<const N: usize> Div for F64x<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        F64x(lanewise!(N, |k| self.0[k] / o.0[k]))
    }
}
impl<const N: usize> Neg for F64x<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        F64x(lanewise!(N, |k| -self.0[k]))
    }
}

macro_rules! cmp {
    ($f:ident, $op:tt) => {
        #[inline(always)]
        fn $f(self, o: Self) -> MaskX<N> {
            MaskX(lanewise!(N, |k| bits(self.0[k] $op o.0[k])))
        }
    };
}

impl<const N: usize> Real for F64x<N> {
    const LANES: usize = N;
    type Mask = MaskX<N>;
    type V3 = V3<F64x<N>>;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F64x([x; N])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F64x(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        self.0[k]
    }
    #[inline(always)]
    fn set_lane(&mut self, k: usize, x: f64) {
        self.0[k] = x;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F64x(lanewise!(N, |k| self.0[k].sqrt()))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F64x(lanewise!(N, |k| self.0[k].abs()))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        F64x(lanewise!(N, |k| self.0[k].max(o.0[k])))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        F64x(lanewise!(N, |k| self.0[k].min(o.0[k])))
    }
    cmp!(lt, <);
    cmp!(le, <=);
    cmp!(gt, >);
    cmp!(ge, >=);
    cmp!(eq_lanes, ==);
    #[inline(always)]
    fn is_finite(self) -> MaskX<N> {
        MaskX(lanewise!(N, |k| bits(self.0[k].is_finite())))
    }
    #[inline(always)]
    fn select(m: MaskX<N>, a: Self, b: Self) -> Self {
        F64x(lanewise!(N, |k| f64::from_bits((a.0[k].to_bits() & m.0[k]) | (b.0[k].to_bits() & !m.0[k]))))
    }
}

/// A three-vector of lanes, x, y and z apart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<R> {
    /// x component.
    pub x: R,
    /// y component.
    pub y: R,
    /// z component.
    pub z: R,
}

impl<R: Real> Add for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}
impl<R: Real> Sub for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}
impl<R: Real> Neg for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3 { x: -self.x, y: -self.y, z: -self.z }
    }
}
impl<R: Real> AddAssign for V3<R> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<R: Real> SubAssign for V3<R> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
impl<R: Real> Mul<R> for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: R) -> Self {
        V3 { x: self.x * s, y: self.y * s, z: self.z * s }
    }
}
impl<R: Real> Div<R> for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn div(self, s: R) -> Self {
        V3 { x: self.x / s, y: self.y / s, z: self.z / s }
    }
}

impl<const N: usize> Vec3<F64x<N>> for V3<F64x<N>> {
    const ZERO: Self = V3 { x: F64x([0.0; N]), y: F64x([0.0; N]), z: F64x([0.0; N]) };
    #[inline(always)]
    fn new(x: F64x<N>, y: F64x<N>, z: F64x<N>) -> Self {
        V3 { x, y, z }
    }
    #[inline(always)]
    fn splat(v: DVec3) -> Self {
        V3 { x: F64x::splat(v.x), y: F64x::splat(v.y), z: F64x::splat(v.z) }
    }
    #[inline(always)]
    fn x(self) -> F64x<N> {
        self.x
    }
    #[inline(always)]
    fn y(self) -> F64x<N> {
        self.y
    }
    #[inline(always)]
    fn z(self) -> F64x<N> {
        self.z
    }
    #[inline(always)]
    fn lane(self, k: usize) -> DVec3 {
        DVec3::new(self.x.0[k], self.y.0[k], self.z.0[k])
    }
    #[inline(always)]
    fn set_lane(&mut self, k: usize, v: DVec3) {
        self.x.0[k] = v.x;
        self.y.0[k] = v.y;
        self.z.0[k] = v.z;
    }
}

/// Builds a lane vector from one `DVec3` per lane.
#[inline]
pub fn v3_from_lanes<R: Real>(mut f: impl FnMut(usize) -> DVec3) -> R::V3 {
    let mut v = R::V3::ZERO;
    for k in 0..R::LANES {
        v.set_lane(k, f(k));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// glam's `DVec3` and the lane vector compute a dot product and a length in
    /// the same order, so their bits agree (the basis of bit identity).
    #[test]
    fn lane_vectors_round_like_glam() {
        let a = DVec3::new(0.1, -0.7, 1e-3);
        let b = DVec3::new(3.3, 0.25, -2.0 / 3.0);
        let (la, lb) = (<V3<F64x<4>> as Vec3<_>>::splat(a), <V3<F64x<4>> as Vec3<_>>::splat(b));
        for k in 0..4 {
            assert_eq!(la.dot(lb).lane(k).to_bits(), a.dot(b).to_bits());
            assert_eq!((la - lb).length().lane(k).to_bits(), (a - b).length().to_bits());
            assert_eq!(((la - lb) / la.length()).lane(k), (a - b) / a.length());
        }
    }

    #[test]
    fn max_follows_f64_max_with_nan() {
        let a = F64x::<2>([f64::NAN, 1.0]);
        let m = a.max(F64x::splat(0.0));
        assert_eq!(m.0, [0.0, 1.0]);
    }
}
