//! A lean Dormand–Prince 8(5,3) stepper for `SVector<f64, N>` states: Hairer's DOP853
//! (E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed.,
//! Springer 1993, section II.10; the Fortran code DOP853), without dense output and without the
//! stiffness test, as spindle runs it.
//!
//! **Why it exists.** spindle used to drive `ode_solvers`' `Dop853` (0.6.2). For the 57
//! components of a shot with its variational equations about half of that integrator's
//! instructions were its own overhead, not the right-hand side: nalgebra temporaries (every
//! `k * a + ...` builds a vector), memcpy/memset of whole stages, a `Vec` of 12 stages per shot
//! and the sparse output it pushes at every accepted step, whether wanted or not. A callgrind
//! profile of a default solve measured about 33k instructions per variational step, of which
//! `extended_rhs` was about a fifth (issue 8, item 3). Here the 12 stages are locals on the
//! stack, each built from the ones before it (one fixed array of them was zeroed at every call:
//! 6 kB, a memset of 1.1k instructions, for a shot with its sensitivities; as locals the default
//! solve went from 0.811M instructions to 0.765M and a plain shot from 63.6k to 61.3k, bit for
//! bit), each stage is one pass over the components, the new state and both error norms are
//! one more pass, nothing is allocated and nothing is stored unless the caller's observer
//! keeps it.
//!
//! **What it shares with `ode_solvers`.** The algorithm, step for step: the tableau (the
//! coefficients are the same decimal literals as `ode_solvers::butcher_tableau::dopri853`, so
//! the same `f64`s), the blended 5th/3rd-order error estimate
//! `err = |h| err5 / sqrt(N (err5^2 + 0.01 err3^2))` with the scale
//! `atol + rtol max(|y_i|, |y_new_i|)`, Hairer's initial-step guess (`hinit`), the step-size
//! controller (exponent 1/8, safety factor 0.9, `fac1 = 0.333`, `fac2 = 6.0`, `beta = 0`, no
//! growth right after a rejection, `h <= h_max`), the stretch of the last step when it would
//! fall within 1 % of the end (with [`HAIRER_STRETCH`]; spindle's shots stretch further,
//! [`Control::stretch`]), the step-count limit (counted over attempted steps), the
//! step-size underflow test `0.1 |h| <= eps |x|`, and the count of right-hand-side
//! evaluations (2 for the initial-step guess, 1 at the start, 11 per attempted step, 1 per
//! accepted step). Even the order of every floating-point sum is `ode_solvers`': its
//! `y + k_1 (h a_1) + k_2 (h a_2) + ...` is summed left to right here too, and only terms whose
//! coefficient is exactly zero are left out, which changes nothing while the stages are finite
//! (`x + 0 k = x`; where a stage is infinite `ode_solvers` gets `0 * inf = NaN`, here the term
//! is absent — either way that step's error is not finite and it is rejected). So with
//! Hairer's stretch the accepted steps and the end state agree with `ode_solvers` to the last
//! bit; the tests in `integrate::tests` check that.
//!
//! The equations must be autonomous (the independent variable does not appear), as spindle's
//! are; the stage abscissae `c_i` are therefore not needed.

// The coefficients are Hairer's (and `ode_solvers`') decimal literals verbatim, digits beyond
// f64 included: the same text gives the same f64s, which the step-for-step comparison needs.
#![allow(clippy::excessive_precision)]

use nalgebra::SVector;

/// Step-size control of one integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step size.
    pub h_max: f64,
    /// First step to try; 0 lets Hairer's guess choose it.
    pub initial_step: f64,
    /// Largest number of attempted steps (accepted and rejected).
    pub max_steps: u32,
    /// How many leading components enter the error norm and the initial-step guess
    /// (`usize::MAX`: all, as Hairer's code). A shot with its variational equations controls
    /// the state alone and carries the sensitivities on its steps (`integrate::shoot_variational`).
    pub controlled: usize,
    /// A step that would end within `stretch` times itself of the end is stretched to land on
    /// it (Hairer's code: [`HAIRER_STRETCH`]; spindle's shots: `integrate::LAST_STEP_STRETCH`),
    /// so the last step may exceed `h_max` by up to this factor, as Hairer's by 1 % (spindle's
    /// shots set `h_max` to their span, which no step exceeds). Taken as 1 if below 1 or NaN:
    /// a step is always cut to the end it would pass. (A test of `h_max` here cost the plain
    /// shot 1.2k of its 62k instructions, though it never fires in spindle.)
    pub stretch: f64,
}

/// Hairer's stretch of the last step ([`Control::stretch`]): a step that would fall within
/// 1 % of the end is stretched to it, as DOP853 and `ode_solvers` do.
pub const HAIRER_STRETCH: f64 = 1.01;

/// Safety factor of the step-size controller.
const SAFETY: f64 = 0.9;
/// Smallest step-size ratio, `h_new >= FAC1 h`.
const FAC1: f64 = 0.333;
/// Largest step-size ratio, `h_new <= FAC2 h`.
const FAC2: f64 = 6.0;
/// Exponent of the error in the controller, `1/8 - 0.2 beta` with `beta = 0`.
const ALPHA: f64 = 0.125;

/// Why an integration stopped before its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// `max_steps` steps were attempted.
    TooManySteps {
        /// The limit that was reached.
        n_step: u32,
    },
    /// The step size fell below the resolution of the independent variable.
    StepSizeUnderflow,
}

/// How an integration ended.
#[derive(Clone, Copy, Debug)]
pub struct Outcome<const N: usize> {
    /// The independent variable at the last accepted step (the start if none was).
    pub x: f64,
    /// The state there.
    pub y: SVector<f64, N>,
    /// `Some` if the integration gave up; `None` if it reached the end or the observer
    /// stopped it.
    pub failure: Option<Failure>,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Accepted steps.
    pub accepted: u32,
    /// Rejected steps (those before the first accepted step are not counted, as in
    /// `ode_solvers`).
    pub rejected: u32,
    /// The step the controller would take next (its size; 0 before any accepted step): the
    /// larger of the step it proposed before the last one was cut or stretched to land on the
    /// end and of its proposal after it. A shot that goes on from here (the next segment of a
    /// chain) starts with it, so a step is never held back by the cut of the segment before.
    pub next_step: f64,
}

/// Row `i` of the Runge–Kutta matrix as `(j - 1, a_ij)` for the non-zero `a_ij`: stage `i`
/// (1-based) reads the stages `j < i`, passed as `k[j - 1]`.
type Row<const M: usize> = [(usize, f64); M];

const A2: Row<1> = [(0, 5.26001519587677318785587544488E-2)];
const A3: Row<2> = [
    (0, 1.97250569845378994544595329183E-2),
    (1, 5.91751709536136983633785987549E-2),
];
const A4: Row<2> = [
    (0, 2.95875854768068491816892993775E-2),
    (2, 8.87627564304205475450678981324E-2),
];
const A5: Row<3> = [
    (0, 2.41365134159266685502369798665E-1),
    (2, -8.84549479328286085344864962717E-1),
    (3, 9.24834003261792003115737966543E-1),
];
const A6: Row<3> = [
    (0, 3.7037037037037037037037037037E-2),
    (3, 1.70828608729473871279604482173E-1),
    (4, 1.25467687566822425016691814123E-1),
];
const A7: Row<4> = [
    (0, 3.7109375E-2),
    (3, 1.70252211019544039314978060272E-1),
    (4, 6.02165389804559606850219397283E-2),
    (5, -1.7578125E-2),
];
const A8: Row<5> = [
    (0, 3.70920001185047927108779319836E-2),
    (3, 1.70383925712239993810214054705E-1),
    (4, 1.07262030446373284651809199168E-1),
    (5, -1.53194377486244017527936158236E-2),
    (6, 8.27378916381402288758473766002E-3),
];
const A9: Row<6> = [
    (0, 6.24110958716075717114429577812E-1),
    (3, -3.36089262944694129406857109825E0),
    (4, -8.68219346841726006818189891453E-1),
    (5, 2.75920996994467083049415600797E1),
    (6, 2.01540675504778934086186788979E1),
    (7, -4.34898841810699588477366255144E1),
];
const A10: Row<7> = [
    (0, 4.77662536438264365890433908527E-1),
    (3, -2.48811461997166764192642586468E0),
    (4, -5.90290826836842996371446475743E-1),
    (5, 2.12300514481811942347288949897E1),
    (6, 1.52792336328824235832596922938E1),
    (7, -3.32882109689848629194453265587E1),
    (8, -2.03312017085086261358222928593E-2),
];
const A11: Row<8> = [
    (0, -9.3714243008598732571704021658E-1),
    (3, 5.18637242884406370830023853209E0),
    (4, 1.09143734899672957818500254654E0),
    (5, -8.14978701074692612513997267357E0),
    (6, -1.85200656599969598641566180701E1),
    (7, 2.27394870993505042818970056734E1),
    (8, 2.49360555267965238987089396762E0),
    (9, -3.0467644718982195003823669022E0),
];
const A12: Row<9> = [
    (0, 2.27331014751653820792359768449E0),
    (3, -1.05344954667372501984066689879E1),
    (4, -2.00087205822486249909675718444E0),
    (5, -1.79589318631187989172765950534E1),
    (6, 2.79488845294199600508499808837E1),
    (7, -2.85899827713502369474065508674E0),
    (8, -8.87285693353062954433549289258E0),
    (9, 1.23605671757943030647266201528E1),
    (10, 6.43392746015763530355970484046E-1),
];

// The 8th-order weights (b_2..b_5 are zero).
const B1: f64 = 5.42937341165687622380535766363E-2;
const B6: f64 = 4.45031289275240888144113950566E0;
const B7: f64 = 1.89151789931450038304281599044E0;
const B8: f64 = -5.8012039600105847814672114227E0;
const B9: f64 = 3.1116436695781989440891606237E-1;
const B10: f64 = -1.52160949662516078556178806805E-1;
const B11: f64 = 2.01365400804030348374776537501E-1;
const B12: f64 = 4.47106157277725905176885569043E-2;

// The 3rd-order error estimate `b - bhh` (on stages 1, 9, 12).
const BHH1: f64 = 0.244094488188976377952755905512E+00;
const BHH2: f64 = 0.733846688281611857341361741547E+00;
const BHH3: f64 = 0.220588235294117647058823529412E-01;

// The 5th-order error estimate (e_2..e_5 are zero).
const E1: f64 = 0.1312004499419488073250102996E-01;
const E6: f64 = -0.1225156446376204440720569753E+01;
const E7: f64 = -0.4957589496572501915214079952E+00;
const E8: f64 = 0.1664377182454986536961530415E+01;
const E9: f64 = -0.3503288487499736816886487290E+00;
const E10: f64 = 0.3341791187130174790297318841E+00;
const E11: f64 = 0.8192320648511571246570742613E-01;
const E12: f64 = -0.2235530786388629525884427845E-01;

/// The components of a state as an array (no bounds checks in the loops below).
#[inline(always)]
fn arr<const N: usize>(v: &SVector<f64, N>) -> &[f64; N] {
    &v.data.0[0]
}

/// `y + k_j1 (h a_1) + k_j2 (h a_2) + ...`, summed left to right (as `ode_solvers` does): one
/// pass over the components per term, so each component's sum runs in the same order.
#[inline(always)]
fn stage_point<const N: usize, const M: usize>(
    y: &SVector<f64, N>,
    k: &[&SVector<f64, N>],
    h: f64,
    row: &Row<M>,
) -> SVector<f64, N> {
    let mut out = *y;
    for &(j, a) in row {
        let ha = h * a;
        for (o, kj) in out.data.0[0].iter_mut().zip(arr(k[j])) {
            *o += kj * ha;
        }
    }
    out
}

/// `sign(a, b)` of Fortran: `|a|` with the sign of `b` (negative for `b = 0`, as in
/// `ode_solvers`).
fn sign(a: f64, b: f64) -> f64 {
    if b > 0.0 { a.abs() } else { -a.abs() }
}

/// Hairer's guess of the first step (`hinit` of DOP853; two evaluations of `f`).
fn initial_step<const N: usize>(
    f: &impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
    y: &SVector<f64, N>,
    posneg: f64,
    control: &Control,
) -> f64 {
    let f0 = f(y);
    let m = control.controlled.clamp(1, N);
    let (mut d0, mut d1) = (0.0, 0.0);
    for i in 0..m {
        let sci = control.atol + y[i].abs() * control.rtol;
        d0 += (y[i] / sci) * (y[i] / sci);
        d1 += (f0[i] / sci) * (f0[i] / sci);
    }
    let mut h0 = if d0 < 1e-10 || d1 < 1e-10 {
        1e-6
    } else {
        0.01 * (d0 / d1).sqrt()
    };
    h0 = sign(h0.min(control.h_max), posneg);
    let y1 = SVector::<f64, N>::from_fn(|i, _| y[i] + f0[i] * h0);
    let f1 = f(&y1);
    let mut d2: f64 = 0.0;
    for i in 0..m {
        let sci = control.atol + y[i].abs() * control.rtol;
        d2 += ((f1[i] - f0[i]) / sci) * ((f1[i] - f0[i]) / sci);
    }
    d2 = d2.sqrt() / h0;
    let h1 = if d1.sqrt().max(d2.abs()) <= 1e-15 {
        1e-6_f64.max(h0.abs() * 1e-3)
    } else {
        (0.01 / d1.sqrt().max(d2)).powf(0.125)
    };
    sign((100.0 * h0.abs()).min(h1.min(control.h_max)), posneg)
}

/// Integrates the autonomous system `y' = f(y)` from `(x0, y0)` to `x_end` with DOP853.
///
/// `observer(x, y)` sees every accepted step (not the start) and returns `true` to stop the
/// integration there (`ode_solvers`' `solout`); the integration then ends without a failure,
/// at that step.
///
/// `#[inline]`: each caller instantiates it with its own right-hand side and observer, and
/// whether the compiler inlined it there shifted with unrelated changes elsewhere in the
/// crate (a new module moved the default solve from 0.760M instructions to 0.766M; the hint
/// holds it at 0.760M).
#[inline]
pub fn integrate<const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
    x0: f64,
    x_end: f64,
    y0: SVector<f64, N>,
    control: &Control,
    mut observer: impl FnMut(f64, &SVector<f64, N>) -> bool,
) -> Outcome<N> {
    let posneg = sign(1.0, x_end - x0);
    let controlled = control.controlled.clamp(1, N);
    let h_max = control.h_max.abs();
    // At least 1 (`f64::max` takes 1 over a NaN).
    let stretch = control.stretch.max(1.0);
    let control = Control { h_max, ..*control };
    let mut out = Outcome {
        x: x0,
        y: y0,
        failure: None,
        evaluations: 0,
        accepted: 0,
        rejected: 0,
        next_step: 0.0,
    };
    let mut h = control.initial_step;
    if h == 0.0 {
        h = initial_step(&f, &y0, posneg, &control);
        out.evaluations += 2;
    }
    // The stages are locals, each built from the ones before it: an array of all twelve
    // would be zeroed at every call (6 kB for a shot with its sensitivities).
    let mut k0 = f(&y0);
    out.evaluations += 1;

    // The controller's state: whether the last step was rejected.
    let mut rejected_last = false;
    let (facc1, facc2) = (1.0 / FAC1, 1.0 / FAC2);
    let mut n_step = 0;
    let mut last = false;
    loop {
        if n_step >= control.max_steps {
            out.failure = Some(Failure::TooManySteps { n_step });
            return out;
        }
        if 0.1 * h.abs() <= f64::EPSILON * out.x.abs() {
            out.failure = Some(Failure::StepSizeUnderflow);
            return out;
        }
        let wanted = h;
        if (out.x + stretch * h - x_end) * posneg > 0.0 {
            h = x_end - out.x;
            last = true;
        }
        n_step += 1;

        let y = &out.y;
        let k1 = f(&stage_point(y, &[&k0], h, &A2));
        let k2 = f(&stage_point(y, &[&k0, &k1], h, &A3));
        let k3 = f(&stage_point(y, &[&k0, &k1, &k2], h, &A4));
        let k4 = f(&stage_point(y, &[&k0, &k1, &k2, &k3], h, &A5));
        let k5 = f(&stage_point(y, &[&k0, &k1, &k2, &k3, &k4], h, &A6));
        let k6 = f(&stage_point(y, &[&k0, &k1, &k2, &k3, &k4, &k5], h, &A7));
        let k7 = f(&stage_point(
            y,
            &[&k0, &k1, &k2, &k3, &k4, &k5, &k6],
            h,
            &A8,
        ));
        let ks = [&k0, &k1, &k2, &k3, &k4, &k5, &k6, &k7];
        let k8 = f(&stage_point(y, &ks, h, &A9));
        let ks = [&k0, &k1, &k2, &k3, &k4, &k5, &k6, &k7, &k8];
        let k9 = f(&stage_point(y, &ks, h, &A10));
        let ks = [&k0, &k1, &k2, &k3, &k4, &k5, &k6, &k7, &k8, &k9];
        let k10 = f(&stage_point(y, &ks, h, &A11));
        let ks = [&k0, &k1, &k2, &k3, &k4, &k5, &k6, &k7, &k8, &k9, &k10];
        let k11 = f(&stage_point(y, &ks, h, &A12));
        out.evaluations += 11;

        // The new state and both error norms in one pass.
        let mut y_new = [0.0; N];
        let (mut err5, mut err3) = (0.0, 0.0);
        {
            let y = arr(y);
            let [k0, k5, k6, k7, k8, k9, k10, k11] =
                [&k0, &k5, &k6, &k7, &k8, &k9, &k10, &k11].map(arr);
            for i in 0..N {
                let slope = k0[i] * B1
                    + k5[i] * B6
                    + k6[i] * B7
                    + k7[i] * B8
                    + k8[i] * B9
                    + k9[i] * B10
                    + k10[i] * B11
                    + k11[i] * B12;
                let yi = y[i] + slope * h;
                y_new[i] = yi;
                let sc = control.atol + y[i].abs().max(yi.abs()) * control.rtol;
                let e5 = k0[i] * E1
                    + k5[i] * E6
                    + k6[i] * E7
                    + k7[i] * E8
                    + k8[i] * E9
                    + k9[i] * E10
                    + k10[i] * E11
                    + k11[i] * E12;
                if i < controlled {
                    err5 += (e5 / sc) * (e5 / sc);
                    let e3 = slope - k0[i] * BHH1 - k8[i] * BHH2 - k11[i] * BHH3;
                    err3 += (e3 / sc) * (e3 / sc);
                }
            }
        }
        let y_new = SVector::from(y_new);
        let mut deno = err5 + 0.01 * err3;
        if deno <= 0.0 {
            deno = 1.0;
        }
        let err = h.abs() * err5 * (1.0 / (deno * controlled as f64)).sqrt();

        // The step-size controller (`beta = 0`: no memory of earlier errors).
        let fac11 = err.powf(ALPHA);
        let fac = facc2.max(facc1.min(fac11 / SAFETY));
        let mut h_new = h / fac;
        if err <= 1.0 {
            if h_new.abs() > h_max {
                h_new = posneg * h_max;
            }
            if rejected_last {
                h_new = posneg * h_new.abs().min(h.abs());
            }
            rejected_last = false;

            out.accepted += 1;
            k0 = f(&y_new);
            out.evaluations += 1;
            out.y = y_new;
            out.x += h;
            out.next_step = if last {
                wanted.abs().max(h_new.abs())
            } else {
                h_new.abs()
            };
            if observer(out.x, &out.y) || last {
                return out;
            }
        } else {
            h_new = h / facc1.min(fac11 / SAFETY);
            rejected_last = true;
            last = false;
            if out.accepted >= 1 {
                out.rejected += 1;
            }
        }
        h = h_new;
    }
}
