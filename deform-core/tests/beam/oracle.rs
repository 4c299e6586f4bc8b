//! A 256-bit evaluation of the TEXTBOOK curved-beam tip formulas (docs/model.md §4.2, "Tip
//! displacement at (r0, θ = 0)", the clamp rotation δω, and §4.3 for the thin beam), used as the
//! oracle for the f64 cancellation-free forms. The textbook forms are exact but ill-conditioned;
//! at 256 bits (≈ 77 digits) the worst cancellation met in the tested range (N at z = 1e-7
//! loses ≈ 21 digits, α − sin α terms at α = 1e-4 lose ≈ 16) still leaves > 40 digits.
//!
//! Inputs are the f64 values passed to the Rust API, taken exactly; a = R − h/2 and b = R + h/2
//! are formed exactly in 256-bit arithmetic.

use astro_float::{BigFloat, Consts, Radix, RoundingMode};
use std::cell::{Cell, RefCell};
use std::ops::{Add, Div, Mul, Neg, Sub};

const RM: RoundingMode = RoundingMode::ToEven;

thread_local! {
    static CC: RefCell<Consts> = RefCell::new(Consts::new().expect("astro-float constants cache"));
    /// Working precision in bits (256 unless a test raises it with [`with_precision`]).
    static BITS: Cell<usize> = const { Cell::new(256) };
}

/// The current working precision in bits.
#[allow(non_snake_case)]
fn PREC() -> usize {
    BITS.with(Cell::get)
}

/// Runs `f` with the oracle at `bits` of precision (for inputs whose textbook cancellation
/// exceeds what 256 bits leave, e.g. R = 1e10 with α = 1e-10).
pub fn with_precision<T>(bits: usize, f: impl FnOnce() -> T) -> T {
    let old = BITS.with(|b| b.replace(bits));
    let out = f();
    BITS.with(|b| b.set(old));
    out
}

/// A 256-bit float with operators.
#[derive(Clone, Debug)]
pub struct B(BigFloat);

impl B {
    pub fn f(x: f64) -> Self {
        B(BigFloat::from_f64(x, PREC()))
    }
    pub fn ln(&self) -> Self {
        CC.with(|cc| B(self.0.ln(PREC(), RM, &mut cc.borrow_mut())))
    }
    pub fn sin(&self) -> Self {
        CC.with(|cc| B(self.0.sin(PREC(), RM, &mut cc.borrow_mut())))
    }
    pub fn cos(&self) -> Self {
        CC.with(|cc| B(self.0.cos(PREC(), RM, &mut cc.borrow_mut())))
    }
    pub fn sq(&self) -> Self {
        self.clone() * self.clone()
    }
    /// Rounds to the nearest f64 (via a decimal string of ~77 digits; the round trip is
    /// accurate to well below 1 ulp of f64).
    pub fn to_f64(&self) -> f64 {
        let s = CC
            .with(|cc| self.0.format(Radix::Dec, RM, &mut cc.borrow_mut()))
            .expect("format BigFloat");
        s.parse::<f64>()
            .unwrap_or_else(|e| panic!("parse {s:?} as f64: {e}"))
    }
}

macro_rules! binop {
    ($tr:ident, $m:ident) => {
        impl $tr for B {
            type Output = B;
            fn $m(self, o: B) -> B {
                B(self.0.$m(&o.0, PREC(), RM))
            }
        }
        impl $tr<f64> for B {
            type Output = B;
            fn $m(self, o: f64) -> B {
                B(self.0.$m(&BigFloat::from_f64(o, PREC()), PREC(), RM))
            }
        }
        impl $tr<B> for f64 {
            type Output = B;
            fn $m(self, o: B) -> B {
                B(BigFloat::from_f64(self, PREC()).$m(&o.0, PREC(), RM))
            }
        }
    };
}
binop!(Add, add);
binop!(Sub, sub);
binop!(Mul, mul);
binop!(Div, div);

impl Neg for B {
    type Output = B;
    fn neg(self) -> B {
        B(self.0.neg())
    }
}

/// The inputs of one oracle evaluation (all as passed to the Rust API).
#[derive(Clone, Copy, Debug)]
pub struct Input {
    pub mid_radius: f64,
    pub width: f64,
    pub span: f64,
    pub youngs: f64,
    pub poisson: f64,
    pub plane_strain: bool,
    pub thickness: f64,
    /// Clamp rotation factor: 0 radial, 1 axial, 1/2 mean.
    pub kappa: f64,
    /// Arm: 0 centre, 1 mid, 2 outer.
    pub arm: u8,
}

/// Result: compliance [[u_F1, u_F2], [v_F1, v_F2]] and the couple column (u_M, v_M).
pub struct Tip {
    pub c: [[f64; 2]; 2],
    pub m: [f64; 2],
}

fn effective(inp: &Input) -> (B, B) {
    let e = B::f(inp.youngs);
    let mu = B::f(inp.poisson);
    if inp.plane_strain {
        (e / (1.0 - mu.sq()), mu.clone() / (1.0 - mu))
    } else {
        (e, mu)
    }
}

fn arm_radius(inp: &Input, r0: &B, b: &B) -> B {
    match inp.arm {
        0 => B::f(0.0),
        1 => r0.clone(),
        _ => b.clone(),
    }
}

fn finish(inp: &Input, col1: (B, B), col2: (B, B), colm: (B, B), rho: B) -> Tip {
    let tz = B::f(inp.thickness);
    let u1 = col1.0 / tz.clone();
    let v1 = col1.1 / tz.clone();
    let um = colm.0 / tz.clone();
    let vm = colm.1 / tz.clone();
    let u2 = col2.0 / tz.clone() - rho.clone() * um.clone();
    let v2 = col2.1 / tz - rho * vm.clone();
    Tip {
        c: [[u1.to_f64(), u2.to_f64()], [v1.to_f64(), v2.to_f64()]],
        m: [um.to_f64(), vm.to_f64()],
    }
}

/// The textbook exact tip (docs/model.md §4.2).
pub fn exact(inp: &Input) -> Tip {
    let (e, mu) = effective(inp);
    let r0 = B::f(inp.mid_radius);
    let half_h = B::f(inp.width) * 0.5;
    let a = r0.clone() - half_h.clone();
    let b = r0.clone() + half_h;
    let al = B::f(inp.span);
    let (sa, ca) = (al.sin(), al.cos());
    let s2a = (al.clone() * 2.0).sin();
    let a2 = a.sq();
    let b2 = b.sq();
    let lba = (b.clone() / a.clone()).ln();
    let n = a2.clone() - b2.clone() + (a2.clone() + b2.clone()) * lba.clone();
    let ca_ = 1.0 / (n.clone() * 2.0);
    let cb = -(a2.clone() * b2.clone()) / (n.clone() * 2.0);
    let cd = -(a2.clone() + b2.clone()) / n.clone();
    let r02 = r0.sq();
    let p0 = (1.0 - mu.clone() * 3.0) * ca_.clone() * r02.clone()
        + (1.0 + mu.clone()) * cb.clone() / r02.clone();
    let q0 = (5.0 + mu.clone()) * ca_.clone() * r02.clone()
        + (1.0 + mu.clone()) * cb.clone() / r02.clone();
    let q0p = (5.0 + mu.clone()) * 2.0 * ca_.clone() * r0.clone()
        - (1.0 + mu.clone()) * 2.0 * cb.clone() / (r02.clone() * r0.clone())
        - (1.0 - mu.clone()) * cd.clone() / r0.clone();
    let s = p0 + q0.clone() - (1.0 + mu.clone()) * cd.clone();
    let x =
        (1.0 + mu.clone()) * 2.0 * (ca_ * r02.clone() - cb / r02.clone()) + mu.clone() * cd.clone();
    let two_d_alpha = cd.clone() * 2.0 * al.clone();
    let one_m_ca = 1.0 - ca.clone();
    let mut u1 = (two_d_alpha.clone() + x.clone() * s2a) / e.clone();
    let mut v1 =
        (-(s.clone() * sa.sq()) + r0.clone() * q0p * ca.clone() * one_m_ca.clone()) / e.clone();
    let mut u2 = x.clone() * 2.0 * sa.sq() / e.clone();
    let mut v2 =
        (two_d_alpha + s * sa.clone() + x * 2.0 * sa.clone() * one_m_ca.clone()) / e.clone();
    // Clamp rotation δω = κ γ(r0, α), γ = 2(1+μ)τ/E, τ = −(1/N)(r0 − (a²+b²)/r0 + a²b²/r0³)(cos α | sin α).
    if inp.kappa != 0.0 {
        let prof = r0.clone() - (a2.clone() + b2.clone()) / r0.clone()
            + a2.clone() * b2.clone() / (r02.clone() * r0.clone());
        let g = -(1.0 + mu.clone()) * 2.0 * prof / (n.clone() * e.clone()) * inp.kappa;
        let g1 = g.clone() * ca.clone();
        let g2 = g * sa.clone();
        u1 = u1 + g1.clone() * r0.clone() * sa.clone();
        v1 = v1 + g1 * r0.clone() * one_m_ca.clone();
        u2 = u2 + g2.clone() * r0.clone() * sa.clone();
        v2 = v2 + g2 * r0.clone() * one_m_ca.clone();
    }
    // Pure bending.
    let np = (b2.clone() - a2.clone()).sq() - a2.clone() * b2.clone() * 4.0 * lba.sq();
    let am = -(a2.clone() * b2.clone() * 4.0 * lba) / np.clone();
    let bm = -((b2.clone() - a2.clone()) * 2.0) / np.clone();
    let cm = (b2.clone() - a2.clone() + b2 * 2.0 * (b.clone() / r0.clone()).ln()
        - a2 * 2.0 * (a / r0.clone()).ln())
        / np;
    let up0 = (-(1.0 + mu.clone()) * am / r0.clone()
        - (1.0 + mu.clone()) * bm.clone() * r0.clone()
        + (1.0 - mu) * 2.0 * cm * r0.clone())
        / e.clone();
    let um = up0.clone() * one_m_ca;
    let vm = -(up0 * sa) - bm * 4.0 * r0.clone() * al / e;
    let rho = arm_radius(inp, &r0, &b);
    finish(inp, (u1, v1), (u2, v2), (um, vm), rho)
}

/// The textbook thin (Castigliano) tip (docs/model.md §4.3).
pub fn thin(inp: &Input) -> Tip {
    let (e, _) = effective(inp);
    let r0 = B::f(inp.mid_radius);
    let h = B::f(inp.width);
    let b = r0.clone() + h.clone() * 0.5;
    let ei = e * h.clone() * h.clone() * h / 12.0; // per unit thickness
    let al = B::f(inp.span);
    let (sa, ca) = (al.sin(), al.cos());
    let s2a = (al.clone() * 2.0).sin();
    let k = r0.clone() * r0.clone() * r0.clone() / ei.clone();
    let i_ss = al.clone() * 0.5 - s2a.clone() * 0.25;
    let i_sc = 1.0 - ca.clone() - sa.sq() * 0.5;
    let i_cc = al.clone() * 1.5 - sa.clone() * 2.0 + s2a * 0.25;
    let u1 = -(k.clone() * i_ss);
    let v1 = -(k.clone() * i_sc.clone());
    let u2c = -(k.clone() * i_sc);
    let v2c = -(k * i_cc);
    let km = r0.clone() * r0.clone() / ei;
    let um = km.clone() * (1.0 - ca);
    let vm = km * (al - sa);
    // Tangential at ρ = centroid force + couple −(ρ − R)F2; in `finish` terms (F2 through O
    // minus ρ·M column): F2_O = F2c + R·M.
    let u2 = u2c + r0.clone() * um.clone();
    let v2 = v2c + r0.clone() * vm.clone();
    let rho = arm_radius(inp, &r0, &b);
    finish(inp, (u1, v1), (u2, v2), (um, vm), rho)
}
