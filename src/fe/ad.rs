//! Second-order forward-mode automatic differentiation in N variables (six for the strain energies).
//!
//! Hyperelastic energies are written once, generic over [`Real`]; evaluating them with [`Hd6`] seeded by the
//! Green-Lagrange strain (Voigt, engineering shears) gives W, the second Piola-Kirchhoff stress and the
//! material tangent in one pass, so stress and tangent can never disagree with the energy.
//!
//! Kept rather than `num-dual`: it does this one job on the stack for a fixed six variables, the energies are
//! generic over its [`Real`], and `tests/it/fe/material.rs` checks it against finite differences; a crate's
//! second-order duals would replace it without adding a capability the solver uses.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A scalar an energy can be written in: `f64` for plain values, [`Hd6`] for derivatives.
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// A constant.
    fn cst(v: f64) -> Self;
    /// The plain value (used for branches such as tension-only fibres).
    fn val(&self) -> f64;
    /// e^x.
    fn exp(self) -> Self;
    /// ln x.
    fn ln(self) -> Self;
    /// x^p for a real constant p.
    fn powf(self, p: f64) -> Self;
    /// √x.
    fn sqrt(self) -> Self {
        self.powf(0.5)
    }
    /// Multiplication by a constant (cheaper than `* cst(k)`).
    fn scale(self, k: f64) -> Self;
    /// Addition of a constant.
    fn shift(self, k: f64) -> Self;
}

impl Real for f64 {
    fn cst(v: f64) -> Self {
        v
    }
    fn val(&self) -> f64 {
        *self
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn ln(self) -> Self {
        f64::ln(self)
    }
    fn powf(self, p: f64) -> Self {
        f64::powf(self, p)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn scale(self, k: f64) -> Self {
        self * k
    }
    fn shift(self, k: f64) -> Self {
        self + k
    }
}

/// Derivatives with respect to the six Green-Lagrange strain components (the hyperelastic energies).
pub(crate) type Hd6 = Hd<6>;

/// Value, gradient and (symmetric) Hessian with respect to N variables.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hd<const N: usize> {
    /// Value.
    pub v: f64,
    /// First derivatives.
    pub g: [f64; N],
    /// Second derivatives.
    pub h: [[f64; N]; N],
}

impl<const N: usize> Hd<N> {
    /// The variable number `i` with value `v` and derivative `d` with respect to itself.
    pub fn var(i: usize, v: f64, d: f64) -> Self {
        let mut x = Self::cst(v);
        x.g[i] = d;
        x
    }
    /// Apply a scalar function with value f, first derivative f1 and second derivative f2 at self.v.
    fn chain(self, f: f64, f1: f64, f2: f64) -> Self {
        let mut r = Hd { v: f, g: [0.0; N], h: [[0.0; N]; N] };
        for i in 0..N {
            r.g[i] = f1 * self.g[i];
            for j in 0..N {
                r.h[i][j] = f1 * self.h[i][j] + f2 * self.g[i] * self.g[j];
            }
        }
        r
    }
}

impl<const N: usize> Real for Hd<N> {
    fn cst(v: f64) -> Self {
        Hd { v, g: [0.0; N], h: [[0.0; N]; N] }
    }
    fn val(&self) -> f64 {
        self.v
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }
    fn ln(self) -> Self {
        self.chain(self.v.ln(), 1.0 / self.v, -1.0 / (self.v * self.v))
    }
    fn powf(self, p: f64) -> Self {
        let a = self.v.powf(p - 2.0);
        self.chain(a * self.v * self.v, p * a * self.v, p * (p - 1.0) * a)
    }
    fn scale(self, k: f64) -> Self {
        let mut r = self;
        r.v *= k;
        for i in 0..N {
            r.g[i] *= k;
            for j in 0..N {
                r.h[i][j] *= k;
            }
        }
        r
    }
    fn shift(self, k: f64) -> Self {
        let mut r = self;
        r.v += k;
        r
    }
}

impl<const N: usize> Add for Hd<N> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        for i in 0..N {
            self.g[i] += o.g[i];
            for j in 0..N {
                self.h[i][j] += o.h[i][j];
            }
        }
        self
    }
}

impl<const N: usize> Sub for Hd<N> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self + o.scale(-1.0)
    }
}

impl<const N: usize> Neg for Hd<N> {
    type Output = Self;
    fn neg(self) -> Self {
        self.scale(-1.0)
    }
}

impl<const N: usize> Mul for Hd<N> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut r = Hd { v: self.v * o.v, g: [0.0; N], h: [[0.0; N]; N] };
        for i in 0..N {
            r.g[i] = self.v * o.g[i] + o.v * self.g[i];
            for j in 0..N {
                r.h[i][j] = self.v * o.h[i][j] + o.v * self.h[i][j] + self.g[i] * o.g[j] + o.g[i] * self.g[j];
            }
        }
        r
    }
}

impl<const N: usize> Div for Hd<N> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let inv = o.chain(1.0 / o.v, -1.0 / (o.v * o.v), 2.0 / (o.v * o.v * o.v));
        self * inv
    }
}
