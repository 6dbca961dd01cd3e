//! Exact propagation of one active subsystem together with its forcing.
//!
//! Between switching instants the active subsystem is m ü + d u̇ + k u = F(t) − σ F_c
//! (u the active spring's deformation, σ the sign of the slip velocity), and F(t) is a
//! step plus harmonics, itself the output of a linear exosystem. The augmented state
//! w = [u, v, 1, F0, p_1, q_1, …] with p_j = F̂_j sin(Ω_j t + φ_j), q_j = F̂_j cos(Ω_j t + φ_j)
//! obeys ẇ = A w, so w(t + τ) = e^{Aτ} w(t) exactly.
//!
//! Under base excitation (Eq. 6.1–6.4) u is the deformation of the active spring measured
//! from the base, v stays the absolute payload velocity ẋ1, and the base harmonics
//! x̂_j sin(Ω_j t + φ_j) follow the force harmonics in w as further pairs (p_j, q_j):
//! u̇ = v − ẋ0 with ẋ0 = Σ Ω_j q_j, and the damper acts on the relative velocity,
//! m v̇ = −k u − d (v − ẋ0) + F. The free (u, v) block is unchanged. The free 2×2 block is the closed-form
//! oscillator transition (kept symplectic when undamped, so energy does not drift over 10⁸
//! steps); the forced columns come from the matrix exponential; work and dissipation over
//! the step are exact quadratic forms in w(t) (Van Loan's integral).
//!
//! A table (a measured forcing or base motion, piecewise linear between knots) adds a ramp
//! (r, s) after the pairs, ṙ = s, ṡ = 0: F gains r, or x0 gains r and ẋ0 gains s. The
//! engine sets (r, s) at each knot, so between knots the solution stays exact.

use crate::disturbance::Harmonic;
use crate::plant::Oscillator;
use nalgebra::{DMatrix, DVector};

pub(crate) const U: usize = 0;
pub(crate) const V: usize = 1;
pub(crate) const ONE: usize = 2;
pub(crate) const STEP: usize = 3;
/// Index of p_j; q_j follows it.
pub(crate) const fn p_index(j: usize) -> usize {
    4 + 2 * j
}
pub(crate) const fn dim(harmonics: usize) -> usize {
    4 + 2 * harmonics
}

/// Angular frequencies of the exosystem's rotating pairs: the force harmonics first, then
/// the base harmonics (pair index `force.len() + j`).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Exo {
    /// Ω_j of the force harmonics [rad/s].
    pub force: Vec<f64>,
    /// Ω_j of the base-displacement harmonics [rad/s].
    pub base: Vec<f64>,
    /// Whether F carries a ramp (a forcing table).
    pub force_ramp: bool,
    /// Whether x0 carries a ramp (a base table).
    pub base_ramp: bool,
}

impl Exo {
    /// Number of rotating pairs.
    pub fn len(&self) -> usize {
        self.force.len() + self.base.len()
    }
    /// The dimension of w: the pairs, then the ramps.
    pub fn dim(&self) -> usize {
        dim(self.len()) + 2 * (self.force_ramp as usize + self.base_ramp as usize)
    }
    /// Index of the force ramp's level r; its slope s follows it.
    pub fn force_ramp(&self) -> Option<usize> {
        self.force_ramp.then(|| dim(self.len()))
    }
    /// Index of the base ramp's level r; its slope s follows it.
    pub fn base_ramp(&self) -> Option<usize> {
        self.base_ramp
            .then(|| dim(self.len()) + 2 * self.force_ramp as usize)
    }
    /// r ← r + s τ for every ramp.
    pub fn slide_ramps(&self, w: &mut [f64], tau: f64) {
        for r in self.force_ramp().into_iter().chain(self.base_ramp()) {
            w[r] += w[r + 1] * tau;
        }
    }
    /// Every Ω in pair order.
    pub fn omegas(&self) -> impl Iterator<Item = f64> + '_ {
        self.force.iter().chain(&self.base).copied()
    }
    /// (index of q_j, Ω_j) of each base pair: ẋ0 = Σ Ω_j w[q_j].
    pub fn base_rates(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        let nf = self.force.len();
        self.base
            .iter()
            .enumerate()
            .map(move |(j, &w)| (p_index(nf + j) + 1, w))
    }
    /// Σ p_j over the base pairs plus the base ramp's r: x0 without its constant part [m].
    #[inline(always)]
    pub fn base_oscillation(&self, w: &[f64]) -> f64 {
        let nf = self.force.len();
        let ramp = self.base_ramp().map_or(0.0, |r| w[r]);
        ramp + (0..self.base.len())
            .map(|j| w[p_index(nf + j)])
            .sum::<f64>()
    }
    /// ẋ0 = Σ Ω_j q_j over the base pairs plus the base ramp's s [m/s].
    #[inline(always)]
    pub fn base_velocity(&self, w: &[f64]) -> f64 {
        let ramp = self.base_ramp().map_or(0.0, |r| w[r + 1]);
        ramp + self.base_rates().map(|(q, om)| om * w[q]).sum::<f64>()
    }
}

/// Sets the pairs from `first` on to the harmonics at t, p = a sin(Ω t + φ),
/// q = a cos(Ω t + φ), or to zero when they are off.
pub(crate) fn set_pairs(w: &mut [f64], first: usize, harmonics: &[Harmonic], t: f64, on: bool) {
    for (j, h) in harmonics.iter().enumerate() {
        let (s, c) = if on {
            (h.omega * t + h.phase).sin_cos()
        } else {
            (0.0, 0.0)
        };
        w[p_index(first + j)] = h.amplitude * s;
        w[p_index(first + j) + 1] = h.amplitude * c;
    }
}

/// e^{Aτ} of one subsystem for one slip sign, with optional energy integrals.
#[derive(Clone, Debug)]
pub(crate) struct Propagator {
    pub tau: f64,
    row_u: Vec<f64>,
    row_v: Vec<f64>,
    /// (cos Ω_j τ, sin Ω_j τ).
    rot: Vec<(f64, f64)>,
    /// ∫₀^τ F v dt = wᵀ W w (packed as in `quadratic`).
    work: Option<Vec<f64>>,
    /// ∫₀^τ (v − ẋ0)² dt = wᵀ Q w, only when the subsystem is damped.
    vsq: Option<Vec<f64>>,
    /// Work of the base, −∫₀^τ (k u + d (v − ẋ0)) ẋ0 dt = wᵀ B w, only under base excitation.
    work_base: Option<Vec<f64>>,
    /// Levels of the ramps, each slope after its level.
    ramps: [Option<usize>; 2],
}

/// Work of F, ∫(v − ẋ0)² and the work of the base over one propagation; `None` where the
/// propagator has no such form (no books, no damping, no base motion).
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct StepIntegrals {
    pub work: Option<f64>,
    pub vsq: Option<f64>,
    pub work_base: Option<f64>,
}

impl Propagator {
    pub fn new(osc: &Oscillator, sigma: f64, exo: &Exo, tau: f64, energy: bool) -> Self {
        let n = exo.dim();
        let a = generator(osc, sigma, exo);
        let e = (&a * tau).exp();
        let mut row_u: Vec<f64> = (0..n).map(|c| e[(U, c)]).collect();
        let mut row_v: Vec<f64> = (0..n).map(|c| e[(V, c)]).collect();
        let phi = free_transition(osc, tau);
        row_u[U] = phi[0][0];
        row_u[V] = phi[0][1];
        row_v[U] = phi[1][0];
        row_v[V] = phi[1][1];
        let rot = exo
            .omegas()
            .map(|w| ((w * tau).cos(), (w * tau).sin()))
            .collect();
        let (work, vsq, work_base) = if energy {
            // F = fᵀ w, ẋ0 = bᵀ w, the relative velocity v − ẋ0 = rᵀ w.
            let mut f = DVector::zeros(n);
            f[STEP] = 1.0;
            for j in 0..exo.force.len() {
                f[p_index(j)] = 1.0;
            }
            if let Some(r) = exo.force_ramp() {
                f[r] = 1.0;
            }
            let mut b = DVector::zeros(n);
            for (q, w) in exo.base_rates() {
                b[q] = w;
            }
            if let Some(r) = exo.base_ramp() {
                b[r + 1] = 1.0;
            }
            let mut r = -&b;
            r[V] += 1.0;
            let mut e_v = DVector::zeros(n);
            e_v[V] = 1.0;
            let sym =
                |x: &DVector<f64>, y: &DVector<f64>| (x * y.transpose() + y * x.transpose()) * 0.5;
            let form = |q: DMatrix<f64>| pack_symmetric(&van_loan(&a, &q, tau), n);
            let vsq = (osc.damping > 0.0).then(|| form(&r * r.transpose()));
            let work_base = (!exo.base.is_empty() || exo.base_ramp).then(|| {
                let mut ku = DVector::zeros(n);
                ku[U] = osc.stiffness;
                form(-sym(&(ku + &r * osc.damping), &b))
            });
            (Some(form(sym(&e_v, &f))), vsq, work_base)
        } else {
            (None, None, None)
        };
        Propagator {
            tau,
            row_u,
            row_v,
            rot,
            work,
            vsq,
            work_base,
            ramps: [exo.force_ramp(), exo.base_ramp()],
        }
    }

    /// Advances w by τ in place and returns the integrals over the step.
    #[inline]
    pub fn apply(&self, w: &mut [f64]) -> StepIntegrals {
        let u = w[U];
        let out = advance::<false>(
            &self.row_u,
            &self.row_v,
            &self.rot,
            self.work.as_deref(),
            self.vsq.as_deref(),
            self.work_base.as_deref(),
            w,
            u,
        );
        for r in self.ramps.into_iter().flatten() {
            w[r] += w[r + 1] * self.tau;
        }
        out
    }

    /// The velocity after τ, without changing w.
    pub fn velocity_after(&self, w: &[f64]) -> f64 {
        dot::<false>(&self.row_v, w, 0, w[U])
    }
}

/// The step w ← e^{Aτ} w with its integrals, written once for the generic propagator and
/// the unrolled kernels: inlined into the latter, every length is a constant. A `LEAN` step
/// skips the entries [`reads`] leaves out, and takes u from `u0` (= w[U]): a switch has just
/// stored it, and reading it back as part of a wider load would wait for that store.
#[inline(always)]
fn advance<const LEAN: bool>(
    row_u: &[f64],
    row_v: &[f64],
    rot: &[(f64, f64)],
    work: Option<&[f64]>,
    vsq: Option<&[f64]>,
    work_base: Option<&[f64]>,
    w: &mut [f64],
    u0: f64,
) -> StepIntegrals {
    let mut out = StepIntegrals::default();
    // F and ẋ0 depend on (F0, p, q) only, so W and B vanish on the (u, v, 1) block.
    if let Some(q) = work {
        out.work = Some(quadratic::<LEAN>(q, w, STEP, u0));
    }
    if let Some(q) = vsq {
        out.vsq = Some(quadratic::<LEAN>(q, w, 0, u0));
    }
    if let Some(q) = work_base {
        out.work_base = Some(quadratic::<LEAN>(q, w, STEP, u0));
    }
    let u = dot::<LEAN>(row_u, w, 0, u0);
    let v = dot::<LEAN>(row_v, w, 0, u0);
    w[U] = u;
    w[V] = v;
    rotate(rot, w);
    out
}

/// Whether a step reads entry `i` of w. A lean step leaves out the constant 1 and the step
/// level F0: for a frictionless subsystem every coefficient on the 1 is zero (its column of
/// A is), and without a step F0 stays 0, so their products add nothing but the sign of a
/// zero, and the remaining terms keep their order.
#[inline(always)]
const fn reads<const LEAN: bool>(i: usize) -> bool {
    !LEAN || (i != ONE && i != STEP)
}

/// Advances the harmonic states (p_j, q_j) by the rotations in `rot`.
#[inline(always)]
pub(crate) fn rotate(rot: &[(f64, f64)], w: &mut [f64]) {
    for (j, &(c, s)) in rot.iter().enumerate() {
        let i = p_index(j);
        let (p, q) = (w[i], w[i + 1]);
        w[i] = p * c + q * s;
        w[i + 1] = q * c - p * s;
    }
}

/// Σ a_i b_i over the entries a step reads, `first` the index in w of b's first. The whole
/// step's is the iterator's sum; the lean one leaves terms out of the same fold.
#[inline(always)]
fn dot<const LEAN: bool>(a: &[f64], b: &[f64], first: usize, u0: f64) -> f64 {
    if !LEAN {
        return a.iter().zip(b).map(|(x, y)| x * y).sum();
    }
    // −0 is the identity of +, and the start of `Iterator::sum`.
    let mut s = -0.0;
    for i in 0..a.len().min(b.len()) {
        if reads::<LEAN>(first + i) {
            s += a[i] * if first + i == U { u0 } else { b[i] };
        }
    }
    s
}

/// wᵀ G w for a symmetric G packed row-major n×n as its upper triangle with the
/// off-diagonal entries doubled (the lower triangle is zero and never read): half the
/// products of the full form. G must vanish on the block of the first `from` indices.
#[inline(always)]
fn quadratic<const LEAN: bool>(g: &[f64], w: &[f64], from: usize, u0: f64) -> f64 {
    let n = w.len();
    let mut s = 0.0;
    for r in 0..n {
        if reads::<LEAN>(r) {
            let c0 = r.max(from);
            let wr = if LEAN && r == U { u0 } else { w[r] };
            s += wr * dot::<LEAN>(&g[r * n + c0..(r + 1) * n], &w[c0..], c0, u0);
        }
    }
    s
}

/// Packs a symmetric row-major n×n matrix for `quadratic`.
fn pack_symmetric(g: &[f64], n: usize) -> Vec<f64> {
    let mut p = vec![0.0; n * n];
    for r in 0..n {
        p[r * n + r] = g[r * n + r];
        for c in r + 1..n {
            p[r * n + c] = g[r * n + c] + g[c * n + r];
        }
    }
    p
}

/// Storage of w. Arrays of the exact dimension for none or one harmonic (every disturbance
/// of the thesis) let the per-sample code compile to straight lines without bounds checks;
/// a Vec serves any number of harmonics.
pub(crate) trait Augmented: AsRef<[f64]> + AsMut<[f64]> + Clone {
    /// The full-period propagator in the same shape.
    type Kernel;
    /// Whether a copy of w is cheap (an array, not a Vec): the run loop's stretch works on one.
    const CHEAP_COPY: bool;
    /// Whether w may carry a table's ramps (only the Vec storage does).
    const RAMPS: bool;
    fn zeros(dim: usize) -> Self;
    /// `step_free`: the disturbance has no step, so F0 stays 0.
    fn kernel(p: Propagator, step_free: bool) -> Self::Kernel;
    /// The full-period step; `u` is w[U], as its caller has it at hand. `LOSSLESS`: the
    /// kernel is [`Augmented::lossless`], so its shape need not be tested.
    fn apply<const LOSSLESS: bool>(k: &Self::Kernel, w: &mut Self, u: f64) -> StepIntegrals;
    /// Whether the kernel is lean and has neither a viscous nor a base-work form (an ideal
    /// plant without a base: the thesis's Chapters 2 and 3).
    fn lossless(k: &Self::Kernel) -> bool;
}

impl Augmented for Vec<f64> {
    type Kernel = Propagator;
    const CHEAP_COPY: bool = false;
    const RAMPS: bool = true;
    fn zeros(dim: usize) -> Self {
        vec![0.0; dim]
    }
    fn kernel(p: Propagator, _step_free: bool) -> Propagator {
        p
    }
    #[inline]
    fn apply<const LOSSLESS: bool>(k: &Propagator, w: &mut Self, _u: f64) -> StepIntegrals {
        k.apply(w)
    }
    fn lossless(_: &Propagator) -> bool {
        false
    }
}

macro_rules! unrolled {
    ($h:literal, $d:literal) => {
        impl Augmented for [f64; $d] {
            type Kernel = Unrolled<$h, $d>;
            const CHEAP_COPY: bool = true;
            const RAMPS: bool = false;
            fn zeros(dim: usize) -> Self {
                assert_eq!(dim, $d, "dimension of w");
                [0.0; $d]
            }
            fn kernel(p: Propagator, step_free: bool) -> Self::Kernel {
                Unrolled::new(&p, step_free)
            }
            #[inline(always)]
            fn apply<const LOSSLESS: bool>(
                k: &Self::Kernel,
                w: &mut Self,
                u: f64,
            ) -> StepIntegrals {
                k.apply::<LOSSLESS>(w, u)
            }
            fn lossless(k: &Self::Kernel) -> bool {
                k.lean && k.vsq.is_none() && k.work_base.is_none()
            }
        }
    };
}
unrolled!(0, 4);
unrolled!(1, 6);

/// [`Propagator`] in arrays of its exact dimension D = 4 + 2H.
#[derive(Clone, Debug)]
pub(crate) struct Unrolled<const H: usize, const D: usize> {
    row_u: [f64; D],
    row_v: [f64; D],
    rot: [(f64, f64); H],
    work: Option<[[f64; D]; D]>,
    vsq: Option<[[f64; D]; D]>,
    work_base: Option<[[f64; D]; D]>,
    /// Whether its steps are lean (see [`reads`]).
    lean: bool,
}

impl<const H: usize, const D: usize> Unrolled<H, D> {
    fn new(p: &Propagator, step_free: bool) -> Self {
        const { assert!(D == 4 + 2 * H) };
        assert!(
            p.ramps == [None, None],
            "a table's ramps need the Vec storage"
        );
        let square = |q: &Vec<f64>| std::array::from_fn(|r| std::array::from_fn(|c| q[r * D + c]));
        // Lean only where every coefficient on the constant 1 is exactly zero.
        let on_one = |q: &Vec<f64>| (0..D).any(|c| q[ONE * D + c] != 0.0 || q[c * D + ONE] != 0.0);
        let forms = [&p.work, &p.vsq, &p.work_base];
        let lean = step_free
            && p.row_u[ONE] == 0.0
            && p.row_v[ONE] == 0.0
            && !forms.iter().any(|f| f.as_ref().is_some_and(on_one));
        Unrolled {
            row_u: p.row_u[..].try_into().expect("dimension"),
            row_v: p.row_v[..].try_into().expect("dimension"),
            rot: p.rot[..].try_into().expect("dimension"),
            work: p.work.as_ref().map(square),
            vsq: p.vsq.as_ref().map(square),
            work_base: p.work_base.as_ref().map(square),
            lean,
        }
    }

    /// Compiled twice, lean and whole; the branch goes the same way every sample. A
    /// `LOSSLESS` kernel's step is the lean one with the work form alone.
    #[inline(always)]
    fn apply<const LOSSLESS: bool>(&self, w: &mut [f64; D], u: f64) -> StepIntegrals {
        let work = self.work.as_ref().map(|q| q.as_flattened());
        if LOSSLESS {
            return advance::<true>(&self.row_u, &self.row_v, &self.rot, work, None, None, w, u);
        }
        let (work, vsq, work_base) = (
            work,
            self.vsq.as_ref().map(|q| q.as_flattened()),
            self.work_base.as_ref().map(|q| q.as_flattened()),
        );
        // One call, spelt once, compiled for each value of the const.
        macro_rules! advance_as {
            ($lean:literal) => {
                advance::<$lean>(
                    &self.row_u,
                    &self.row_v,
                    &self.rot,
                    work,
                    vsq,
                    work_base,
                    w,
                    u,
                )
            };
        }
        if self.lean {
            advance_as!(true)
        } else {
            advance_as!(false)
        }
    }
}

/// The generator A of ẇ = A w for the subsystem `osc` slipping with sign `sigma`.
fn generator(osc: &Oscillator, sigma: f64, exo: &Exo) -> DMatrix<f64> {
    let n = exo.dim();
    let m = osc.mass;
    let mut a = DMatrix::zeros(n, n);
    a[(U, V)] = 1.0;
    a[(V, U)] = -osc.stiffness / m;
    a[(V, V)] = -osc.damping / m;
    a[(V, ONE)] = -sigma * osc.coulomb / m;
    a[(V, STEP)] = 1.0 / m;
    for (j, w) in exo.omegas().enumerate() {
        let i = p_index(j);
        a[(i, i + 1)] = w;
        a[(i + 1, i)] = -w;
    }
    for j in 0..exo.force.len() {
        a[(V, p_index(j))] = 1.0 / m;
    }
    // u̇ = v − ẋ0 and the damper on v − ẋ0 (Eq. 6.1–6.4).
    for (q, w) in exo.base_rates() {
        a[(U, q)] = -w;
        a[(V, q)] = osc.damping / m * w;
    }
    if let Some(r) = exo.force_ramp() {
        a[(r, r + 1)] = 1.0;
        a[(V, r)] = 1.0 / m;
    }
    if let Some(r) = exo.base_ramp() {
        a[(r, r + 1)] = 1.0;
        a[(U, r + 1)] = -1.0;
        a[(V, r + 1)] = osc.damping / m;
    }
    a
}

/// ∫₀^τ e^{Aᵀs} Q e^{As} ds by Van Loan's block exponential (1978), row-major.
fn van_loan(a: &DMatrix<f64>, q: &DMatrix<f64>, tau: f64) -> Vec<f64> {
    let n = a.nrows();
    let mut c = DMatrix::zeros(2 * n, 2 * n);
    c.view_mut((0, 0), (n, n)).copy_from(&(-a.transpose()));
    c.view_mut((0, n), (n, n)).copy_from(q);
    c.view_mut((n, n), (n, n)).copy_from(a);
    let e = (c * tau).exp();
    let f12 = e.view((0, n), (n, n)).into_owned();
    let f22 = e.view((n, n), (n, n)).into_owned();
    let g = f22.transpose() * f12;
    let g = (&g + g.transpose()) * 0.5;
    (0..n * n).map(|i| g[(i / n, i % n)]).collect()
}

/// Closed-form transition matrix of the free oscillator m ü + d u̇ + k u = 0 over τ:
/// Φ = e^{−ατ} [[C + αS, S], [−ω² S, C − αS]] with α = d/2m, ω² = k/m, μ² = α² − ω²,
/// C = cosh μτ, S = sinh(μτ)/μ (cos and sin/ω_d when underdamped), valid in every regime
/// including critical damping. Undamped, it is corrected to det Φ = 1 to the last bit.
pub(crate) fn free_transition(osc: &Oscillator, tau: f64) -> [[f64; 2]; 2] {
    let alpha = osc.damping / (2.0 * osc.mass);
    let w2 = osc.stiffness / osc.mass;
    let mu2 = alpha * alpha - w2;
    let x2 = mu2 * tau * tau;
    let (c, s) = if x2.abs() < 1e-6 {
        // Series of cosh(x) and sinh(x)/x in x² = μ²τ², exact to rounding here.
        (
            1.0 + x2 / 2.0 * (1.0 + x2 / 12.0),
            tau * (1.0 + x2 / 6.0 * (1.0 + x2 / 20.0)),
        )
    } else if mu2 < 0.0 {
        let wd = (-mu2).sqrt();
        ((wd * tau).cos(), (wd * tau).sin() / wd)
    } else {
        let mu = mu2.sqrt();
        ((mu * tau).cosh(), (mu * tau).sinh() / mu)
    };
    if alpha == 0.0 {
        return symplectic(c, s, w2.sqrt());
    }
    let e = (-alpha * tau).exp();
    [
        [e * (c + alpha * s), e * s],
        [-e * w2 * s, e * (c - alpha * s)],
    ]
}

/// [[c, s], [−ω² s, c]] with (c, ωs) moved onto the unit circle by one Newton step on the
/// smaller of the two (its finer grid reaches c² + (ωs)² = 1 to ~1e-20), the residual
/// evaluated with fused multiply-adds.
fn symplectic(c: f64, s: f64, w: f64) -> [[f64; 2]; 2] {
    let (mut c, mut ws) = (c, w * s);
    let fix_sine = ws.abs() <= c.abs() && ws.abs() > 1e-5 || c.abs() <= 1e-5;
    if fix_sine {
        let r = ws.mul_add(ws, c.mul_add(c, -1.0));
        ws -= r / (2.0 * ws);
    } else {
        let r = c.mul_add(c, ws.mul_add(ws, -1.0));
        c -= r / (2.0 * c);
    }
    [[c, ws / w], [-w * ws, c]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn osc(d: f64) -> Oscillator {
        Oscillator {
            mass: 2.0,
            damping: d,
            stiffness: 3.0,
            coulomb: 0.0,
        }
    }

    #[test]
    fn closed_form_matches_matrix_exponential_in_every_regime() {
        // under-, critically and over-damped, and nearly critical
        for d in [
            0.0,
            0.3,
            2.0 * (6.0f64).sqrt(),
            2.0 * (6.0f64).sqrt() * (1.0 + 1e-9),
            9.0,
        ] {
            let o = osc(d);
            let e = (generator(&o, 0.0, &Exo::default()) * 0.7).exp();
            let phi = free_transition(&o, 0.7);
            for r in 0..2 {
                for c in 0..2 {
                    assert!((phi[r][c] - e[(r, c)]).abs() < 1e-14, "d={d} r={r} c={c}");
                }
            }
        }
    }

    #[test]
    fn undamped_transition_is_area_preserving() {
        let phi = free_transition(&osc(0.0), 0.01);
        let det = phi[0][0] * phi[1][1] - phi[0][1] * phi[1][0];
        assert!((det - 1.0).abs() < 4.0 * f64::EPSILON);
    }

    /// The lean step, and for a kernel with the work form alone the lossless one, equal the
    /// whole step to the bit.
    #[test]
    fn a_lean_step_equals_the_whole_one_bit_for_bit() {
        let force = Exo {
            force: vec![10.0],
            ..Exo::default()
        };
        let base = Exo {
            base: vec![10.0],
            ..Exo::default()
        };
        let bits = |w: [f64; 6], i: StepIntegrals| {
            (
                w.map(f64::to_bits),
                [i.work, i.vsq, i.work_base].map(|x| x.map(f64::to_bits)),
            )
        };
        for (exo, d) in [(&force, 0.0), (&force, 0.3), (&base, 0.3)] {
            let p = Propagator::new(&osc(d), 0.0, exo, 2e-3 * std::f64::consts::PI, true);
            let lean = Unrolled::<1, 6>::new(&p, true);
            assert!(
                lean.lean,
                "{exo:?}, d = {d}: no coefficient on the constant"
            );
            assert!(!Unrolled::<1, 6>::new(&p, false).lean, "a step keeps F0");
            let whole = Unrolled {
                lean: false,
                ..lean.clone()
            };
            let lossless = <[f64; 6] as Augmented>::lossless(&lean);
            assert_eq!(
                lossless,
                d == 0.0 && exo.base.is_empty(),
                "{exo:?}, d = {d}"
            );
            let mut a = [0.3, -1.2, 1.0, 0.0, 0.7, -0.4];
            let (mut b, mut c) = (a, a);
            for n in 0..2000 {
                let (ua, ub) = (a[U], b[U]);
                let (ia, ib) = (
                    lean.apply::<false>(&mut a, ua),
                    whole.apply::<false>(&mut b, ub),
                );
                assert_eq!(bits(a, ia), bits(b, ib), "{exo:?}, d = {d}, step {n}");
                if lossless {
                    let uc = c[U];
                    let ic = lean.apply::<true>(&mut c, uc);
                    assert_eq!(bits(c, ic), bits(b, ib), "lossless, step {n}");
                }
            }
        }
    }
}
