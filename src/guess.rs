//! Newton starting points: the scalars from the config's `[guess]` or from defaults, and the
//! shooting nodes from a spheroid or from single shooting.
//!
//! * **Spheroid profile** (default): the spheroid of area `4 pi` that matches the run's fixed
//!   length, else its guessed length, else its fixed reduced volume, else its fixed height, else
//!   the unit sphere. The nodes carry its exact `psi`, `psi_s` and `r`, and the `gamma` that
//!   makes the `psi` equation hold on the spheroid for the guessed `P` and `eta` (solved for
//!   pointwise, see [`Spheroid::state_at`]). The pole slope defaults to its pole curvature
//!   `c/b^2`, the length to its meridian.
//! * **Shooting profile** (`profile = "shooting"`): integrate from the pole series with the
//!   guessed scalars, segment after segment; the segment ends are the nodes. This is the right
//!   start when the guess comes from a nearby solution (a continuation step, or another
//!   solver's multipliers). If a shot fails, the remaining nodes come from the spheroid.
//!
//! Defaults for unset multipliers: `eta = 0`; `Sigma = -6`, `P = 12` when both are free (the
//! values at which the `l = 2` mode of the sphere turns neutral, where the free prolate branch
//! starts, see [`crate::conventions`]), unless a pole force puts the shape under a larger
//! tension: a tether pulled by `eta` has `Sigma = eta^2 / 2`, which is then the start, with
//! `P` from the sphere relation; when one is fixed, the other from the sphere relation
//! `P = -2 Sigma + 2 C0 - C0^2`. (From the spheroid at `nu = 0.90`, fixed forces from -1 to
//! 15 converge; others need a start from a nearby run, `guess.from`, until continuation
//! lands.)

use crate::model::idx;
use crate::run::{Family, Guess, PreviousShape, Profile, Run, Sample};
use crate::scene::{Quantity, Scene};
use crate::shooting::{ChainSpec, Layout, Point};
use std::f64::consts::PI;

/// A spheroid with semi-axes `b` (equatorial) and `c` (polar).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spheroid {
    /// Equatorial semi-axis.
    pub b: f64,
    /// Polar semi-axis.
    pub c: f64,
}

impl Spheroid {
    /// The spheroid of area `4 pi` with aspect ratio `c / b = aspect`.
    pub fn with_aspect(aspect: f64) -> Self {
        let unit = Spheroid { b: 1.0, c: aspect };
        let b = (4.0 * PI / unit.area()).sqrt();
        Spheroid { b, c: aspect * b }
    }

    /// Surface area.
    pub fn area(&self) -> f64 {
        let (b, c) = (self.b, self.c);
        if (c - b).abs() < 1e-9 * b {
            return 4.0 * PI * b * b;
        }
        if c > b {
            let e = (1.0 - (b / c).powi(2)).sqrt();
            2.0 * PI * b * b * (1.0 + c / (b * e) * e.asin())
        } else {
            let e = (1.0 - (c / b).powi(2)).sqrt();
            2.0 * PI * b * b * (1.0 + (c / b).powi(2) * e.atanh() / e)
        }
    }

    /// Reduced volume (area `4 pi` assumed).
    pub fn reduced_volume(&self) -> f64 {
        self.b * self.b * self.c
    }

    /// Height (pole to pole).
    pub fn height(&self) -> f64 {
        2.0 * self.c
    }

    /// `|d(r, z)/d theta|`, from one `sin_cos` (a square root, not `hypot`: both terms are of
    /// order one).
    fn speed(&self, theta: f64) -> f64 {
        let (st, ct) = theta.sin_cos();
        ((self.b * ct).powi(2) + (self.c * st).powi(2)).sqrt()
    }

    /// Arclength from the north pole to the point at angle `theta` (`0..=pi`): the point is
    /// `(r, z) = (b sin theta, c cos theta)`, its speed `b sqrt(1 - m sin^2 theta)` with
    /// `m = 1 - (c / b)^2`, so the arclength is `b E(theta | m)`, the incomplete integral of
    /// the second kind ([`crate::elliptic::second_kind`]; `m < 0` on a prolate spheroid).
    fn arclength(&self, theta: f64) -> f64 {
        let m = 1.0 - (self.c / self.b).powi(2);
        self.b * crate::elliptic::second_kind(theta, m)
    }

    /// The angles `theta` at which the arclength from the north pole is each of `s`
    /// (increasing), each by Newton from the one before: the first step along the tangent,
    /// `(s_i - s_(i-1)) / speed`, the next ones with the arclength in closed form
    /// ([`Self::arclength`]). Newton stops after a step below `1e-8`: its convergence is
    /// quadratic, so the angle is then within about `1e-16` (the square of the step, times the
    /// speed's relative rate), and its arclength is the target's to that order, without
    /// another evaluation to confirm it. (Each iteration took a Gauss–Legendre sum of the
    /// speed, 16 `sin_cos` over a long move and 4 over a short one, 18k instructions of the
    /// default solve for its two angles: in the closed form the solve went from 0.739M to
    /// 0.727M.)
    fn angles(&self, s: &[f64]) -> Vec<f64> {
        let (mut theta, mut at) = (0.0, 0.0);
        s.iter()
            .map(|&target| {
                debug_assert!(target >= at, "arclengths must increase");
                theta += (target - at) / self.speed(theta);
                for _ in 0..30 {
                    let step = (self.arclength(theta) - target) / self.speed(theta);
                    theta -= step;
                    if step.abs() < 1e-8 {
                        break;
                    }
                }
                at = target;
                theta
            })
            .collect()
    }

    /// Meridional length: half the perimeter of the ellipse with semi-axes `b`, `c`, by the
    /// Gauss–Kummer arithmetic-geometric mean: the perimeter is
    /// `2 pi (a0^2 - sum_n 2^(n-1) c_n^2) / M(a0, b0)` with `c_0^2 = a0^2 - b0^2` and
    /// `c_(n+1) = (a_n - b_n) / 2`, converging quadratically (five or six means). A start
    /// matched to a fixed length evaluates it at every bisection step; the trapezoid rule it
    /// replaces took 128 square roots each time.
    pub fn length(&self) -> f64 {
        let (mut a, mut g) = (self.b.max(self.c), self.b.min(self.c));
        let mut sum = 0.5 * (a * a - g * g);
        let mut weight = 0.5;
        for _ in 0..40 {
            if a - g <= 1e-15 * a {
                break;
            }
            let c = 0.5 * (a - g);
            (a, g) = (0.5 * (a + g), (a * g).sqrt());
            weight *= 2.0;
            sum += weight * c * c;
        }
        let a0 = self.b.max(self.c);
        PI * (a0 * a0 - sum) / a
    }

    /// Pole curvature `c / b^2`.
    pub fn pole_slope(&self) -> f64 {
        self.c / (self.b * self.b)
    }

    /// The area-`4 pi` spheroid whose `measure` equals `target`, by the Illinois method
    /// ([`crate::root::bracket`]) in the log of the aspect ratio over `[lowest, highest]`,
    /// where `measure` must increase with it; the sphere if no aspect there fits. It stops
    /// when the bracket is within a few rounding errors of its ends: 9 to 25 evaluations of
    /// the measure over the six scenes `matching_hits_the_target` checks against sixty
    /// bisections, which took 12k instructions of the default solve's start.
    pub fn matching(
        measure: impl Fn(&Spheroid) -> f64,
        target: f64,
        lowest: f64,
        highest: f64,
    ) -> Self {
        let f = |la: f64| measure(&Spheroid::with_aspect(la.exp())) - target;
        let root = increasing_root(f, lowest.ln(), highest.ln());
        Spheroid::with_aspect(root.unwrap_or(0.0).exp())
    }

    /// The dynamic state `(psi, psi_s, gamma, r)` at arclength `s` from the north pole, away
    /// from the poles. `gamma` is the value that makes the `psi` equation hold on the spheroid
    /// ([`crate::model::gamma_on_profile`]); it vanishes at the equator, as the mirror
    /// condition wants.
    pub fn state_at(&self, s: f64, params: &crate::model::Parameters) -> [f64; idx::DYNAMIC] {
        self.states_at(&[s], params)[0]
    }

    /// [`Self::state_at`] at each of the increasing arclengths `s`.
    pub fn states_at(
        &self,
        s: &[f64],
        params: &crate::model::Parameters,
    ) -> Vec<[f64; idx::DYNAMIC]> {
        self.angles(s)
            .into_iter()
            .map(|theta| self.state_at_angle(theta, params))
            .collect()
    }

    /// The dynamic state at the point of angle `theta`.
    fn state_at_angle(&self, theta: f64, params: &crate::model::Parameters) -> [f64; idx::DYNAMIC] {
        let (b, c) = (self.b, self.c);
        let (st, ct) = theta.sin_cos();
        // `speed(theta)`, from the sine and cosine at hand.
        let v = (b * ct).hypot(c * st);
        let psi = (c * st).atan2(b * ct);
        let psi_s = b * c / v.powi(3);
        let psi_ss = -3.0 * b * c * (c * c - b * b) * st * ct / v.powi(6);
        let r = b * st;
        let gamma = crate::model::gamma_on_profile(psi, psi_s, psi_ss, r, params);
        [psi, psi_s, gamma, r]
    }
}

/// The root of the increasing `f` on `[lo, hi]` by [`crate::root::bracket::illinois`], to
/// the last few rounding errors of the larger end; `None` if `f` does not change sign there.
fn increasing_root(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> Option<f64> {
    let (f_lo, f_hi) = (f(lo), f(hi));
    if f_lo > 0.0 || f_hi < 0.0 {
        return None;
    }
    let stop = crate::root::bracket::Stop {
        residual: 0.0,
        width: 4.0 * f64::EPSILON * lo.abs().max(hi.abs()),
        evaluations: 60,
    };
    let exact = |x| Ok::<f64, std::convert::Infallible>(f(x));
    let Ok((root, _)) = crate::root::bracket::illinois(exact, (lo, f_lo), (hi, f_hi), stop);
    Some(root)
}

/// The dynamic state of an earlier shape at scaled arclength `t` from the north pole (or, for
/// `south`, from the south pole, mirrored into that pole's frame), by cubic Hermite
/// interpolation between its samples with slopes from the shape equations.
fn previous_node(previous: &PreviousShape, t: f64, south: bool) -> [f64; idx::DYNAMIC] {
    let params = crate::model::Parameters {
        eta: previous.eta,
        sigma: previous.tension,
        pressure: previous.pressure,
        c0: previous.c0,
    };
    let s = if south {
        previous.length * (1.0 - t)
    } else {
        previous.length * t
    };
    let samples = &previous.samples;
    let k = samples
        .partition_point(|p| p.s <= s)
        .clamp(1, samples.len() - 1);
    let state = |p: &Sample| {
        let mut y = crate::model::State::zeros();
        y[idx::PSI] = p.psi;
        y[idx::PSI_S] = p.psi_s;
        y[idx::GAMMA] = p.gamma;
        y[idx::R] = p.r;
        y
    };
    let (p0, p1) = (&samples[k - 1], &samples[k]);
    let (y0, y1) = (state(p0), state(p1));
    let (f0, f1) = (
        crate::model::rhs(&y0, &params),
        crate::model::rhs(&y1, &params),
    );
    let h = p1.s - p0.s;
    let u = ((s - p0.s) / h).clamp(0.0, 1.0);
    let (h00, h10, h01, h11) = (
        (1.0 + 2.0 * u) * (1.0 - u).powi(2),
        u * (1.0 - u).powi(2),
        u * u * (3.0 - 2.0 * u),
        u * u * (u - 1.0),
    );
    let mut y = crate::model::State::zeros();
    for c in 0..idx::DYNAMIC {
        y[c] = h00 * y0[c] + h10 * h * f0[c] + h01 * y1[c] + h11 * h * f1[c];
    }
    if south {
        y = crate::model::reflect(&y);
    }
    std::array::from_fn(|c| y[c])
}

/// A converged shape in memory as a Newton start (for a solve of a nearby scene).
pub fn previous_from_shape(shape: &crate::observables::Shape, c0: f64) -> PreviousShape {
    let o = &shape.observables;
    PreviousShape {
        source: None,
        pole_slope: o.pole_slope,
        pole_slope_south: o.pole_slope_south,
        eta: o.eta,
        tension: o.tension,
        pressure: o.pressure,
        c0,
        length: o.length,
        // The contour as `contour.csv` holds it, so that a shape in memory and one read back
        // from its files start a solve alike.
        samples: shape
            .closed_contour()
            .iter()
            .map(|p| Sample {
                s: p.s,
                psi: p.psi,
                psi_s: p.psi_s,
                gamma: p.gamma,
                r: p.r,
            })
            .collect(),
        linearized: None,
    }
}

/// The length and tension Newton starts from (guess, fixed values, defaults), which set the
/// default number of segments ([`crate::run::auto_segments`]).
///
/// A pole force puts the shape under tension even where the start's `Sigma` is small: a
/// tether pulled by a force `F` has `Sigma = eta^2 / 2` (radius `1 / sqrt(2 Sigma)`,
/// `F = 2 pi kappa sqrt(2 Sigma)`), so the larger of the two is returned.
pub fn start_length_and_tension(run: &Run) -> (f64, f64) {
    StartScalars::of(run).length_and_tension()
}

/// The scalars of a run's starting point (guess, fixed values, defaults) and the spheroid its
/// nodes come from, worked out once: a solve needs the start's length and tension to choose
/// its segments ([`StartScalars::length_and_tension`]) before it has the layout the nodes are
/// laid on ([`starting_point_from`]), and the spheroid's fit and pole slope cost about 40k
/// instructions each time, 1 % of a default solve.
#[derive(Clone, Debug)]
pub struct StartScalars {
    point: Point,
    spheroid: Spheroid,
}

impl StartScalars {
    /// The start's scalars for `run`.
    pub fn of(run: &Run) -> Self {
        let (point, spheroid) = scalars(&run.scene, run.family, &run.guess);
        Self { point, spheroid }
    }

    /// The start's length and tension, as [`start_length_and_tension`].
    pub fn length_and_tension(&self) -> (f64, f64) {
        (self.point.length, shooting_tension(&self.point.params))
    }
}

/// The tension the segments are chosen for ([`crate::run::auto_segments`]): `Sigma`, or a
/// pole force's tether tension if that is larger.
pub fn shooting_tension(params: &crate::model::Parameters) -> f64 {
    params.sigma.max(tether_tension(params.eta))
}

/// The tension of a tether pulled by `eta`, `Sigma = eta^2 / 2`.
fn tether_tension(eta: f64) -> f64 {
    0.5 * eta * eta
}

/// The scalars of the starting point (guess, fixed values, defaults) and the spheroid.
fn scalars(scene: &Scene, family: Family, guess: &Guess) -> (Point, Spheroid) {
    // Length and height grow with the aspect ratio over oblate and prolate spheroids alike;
    // the reduced volume peaks at the sphere, and the family's side is taken.
    let spheroid = if let Some(l) = scene.get(Quantity::Length).or(guess.length) {
        Spheroid::matching(Spheroid::length, l, 0.05, 20.0)
    } else if let Some(nu) = scene.get(Quantity::ReducedVolume) {
        match family {
            Family::Prolate => Spheroid::matching(|s| -s.reduced_volume(), -nu, 1.0, 20.0),
            Family::Oblate => Spheroid::matching(Spheroid::reduced_volume, nu, 0.05, 1.0),
        }
    } else if let Some(h) = scene.get(Quantity::Height) {
        Spheroid::matching(Spheroid::height, h, 0.05, 20.0)
    } else {
        Spheroid::with_aspect(1.0)
    };
    let c0 = scene.c0;
    let sphere_pressure = |sigma: f64| crate::conventions::sphere_pressure(sigma, c0);
    let eta = scene
        .get(Quantity::Force)
        .map(crate::conventions::eta_from_force)
        .or(guess.eta)
        .unwrap_or(0.0);
    let tension = scene.get(Quantity::Tension).or(guess.tension);
    let pressure = scene.get(Quantity::Pressure).or(guess.pressure);
    let (sigma, pressure) = match (tension, pressure) {
        (Some(t), Some(p)) => (t, p),
        (Some(t), None) => (t, sphere_pressure(t)),
        (None, Some(p)) => (crate::conventions::sphere_tension(p, c0), p),
        (None, None) => {
            // Under a pole force the shape is under tension, that of a tether.
            let tether = tether_tension(eta);
            if tether > 6.0 {
                (tether, sphere_pressure(tether))
            } else {
                (-6.0, 12.0)
            }
        }
    };
    let meridian = spheroid.length();
    let length = scene
        .get(Quantity::Length)
        .or(guess.length)
        .unwrap_or(meridian);
    let scale = meridian / length;
    // The spheroid's tip is more pointed than a vesicle's: its mean tilt rate over the first
    // eighth of the meridian is the better pole slope.
    let s1 = meridian / 8.0;
    let slope = guess.pole_slope.unwrap_or_else(|| {
        spheroid.state_at(
            s1,
            &crate::model::Parameters {
                eta: 0.0,
                sigma: 0.0,
                pressure: 0.0,
                c0,
            },
        )[idx::PSI]
            / s1
            * scale
    });
    let point = Point {
        slope,
        slope_south: guess.pole_slope_south.unwrap_or(slope),
        params: crate::model::Parameters {
            eta,
            sigma,
            pressure,
            c0,
        },
        tension_split: 0.0,
        length,
        target_volume: scene.get(Quantity::ReducedVolume),
        target_height: scene.get(Quantity::Height),
        nodes: Vec::new(),
    };
    (point, spheroid)
}

/// The Newton starting point for a run on `layout`.
pub fn starting_point(
    run: &Run,
    layout: &Layout,
    shooting: &crate::shooting::ShootingProblem,
) -> Point {
    starting_point_from(StartScalars::of(run), run, layout, shooting)
}

/// [`starting_point`] from the run's scalars, worked out already.
pub fn starting_point_from(
    scalars: StartScalars,
    run: &Run,
    layout: &Layout,
    shooting: &crate::shooting::ShootingProblem,
) -> Point {
    let guess = &run.guess;
    let StartScalars {
        mut point,
        spheroid,
    } = scalars;
    let breakpoints: Vec<f64> = (0..=layout.segments)
        .map(|i| layout.breakpoint(i))
        .collect();
    // The spheroid is laid along the run's length: node i at the same scaled arclength.
    let scale = spheroid.length() / point.length;
    // Both chains get the same spheroid nodes (each chain measured from its own pole, and the
    // spheroid symmetric): worked out once, at most a few Newton solves for the angle each.
    let spheroid_once = std::cell::OnceCell::new();
    let spheroid_nodes = || -> Vec<[f64; idx::DYNAMIC]> {
        spheroid_once
            .get_or_init(|| -> Vec<[f64; idx::DYNAMIC]> {
                let s: Vec<f64> = (1..layout.segments)
                    .map(|i| breakpoints[i] * point.length * scale)
                    .collect();
                let mut nodes = spheroid.states_at(&s, &point.params);
                for n in &mut nodes {
                    // Lengths shrink by `scale`, curvatures and gamma grow by it.
                    n[idx::PSI_S] *= scale;
                    n[idx::GAMMA] *= scale;
                    n[idx::R] /= scale;
                }
                nodes
            })
            .clone()
    };
    let profile = guess.profile.unwrap_or(if guess.previous.is_some() {
        Profile::Previous
    } else {
        Profile::Spheroid
    });
    let slopes = [point.slope, point.slope_south];
    point.nodes = (0..layout.chains())
        .map(|chain| match profile {
            Profile::Spheroid => spheroid_nodes(),
            Profile::Shooting => {
                let spec = ChainSpec {
                    pole: if chain == 0 { "north" } else { "south" },
                    slope: slopes[chain],
                    params: &point.params,
                    length: point.length,
                    breakpoints: &breakpoints,
                    offset: &shooting.offset,
                    integrator: &shooting.integrator,
                    // No derivatives are taken.
                    eta_free: false,
                    z_derivatives: false,
                };
                let (mut nodes, _failure) = spec.march();
                let fallback = spheroid_nodes();
                nodes.extend_from_slice(&fallback[nodes.len()..]);
                nodes
            }
            Profile::Previous => match &guess.previous {
                Some(previous) => (1..layout.segments)
                    .map(|i| previous_node(previous, breakpoints[i], chain == 1))
                    .collect(),
                None => spheroid_nodes(),
            },
        })
        .collect();
    point
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spheroid_length_is_the_arclength_integral() {
        // The arithmetic-geometric mean against the trapezoid rule on the periodic speed
        // (geometrically convergent; 4096 points), over oblate, spherical and prolate aspects.
        for aspect in [0.05, 0.3, 0.9, 1.0, 1.2, 3.0, 20.0] {
            let s = Spheroid::with_aspect(aspect);
            let n = 4096;
            let h = PI / n as f64;
            let quadrature = (0..n).map(|i| s.speed((i as f64 + 0.5) * h)).sum::<f64>() * h;
            assert!(
                (s.length() - quadrature).abs() < 1e-12 * quadrature,
                "aspect {aspect}: {} against {quadrature}",
                s.length()
            );
        }
        assert!((Spheroid::with_aspect(1.0).length() - PI).abs() < 1e-14);
    }
    use approx::assert_relative_eq;

    #[test]
    fn unit_area_spheroids() {
        for aspect in [0.3, 1.0, 1.7, 5.0] {
            let s = Spheroid::with_aspect(aspect);
            assert_relative_eq!(s.area(), 4.0 * PI, max_relative = 1e-12);
        }
        let sphere = Spheroid::with_aspect(1.0);
        assert_relative_eq!(sphere.length(), PI, max_relative = 1e-12);
        assert_relative_eq!(sphere.reduced_volume(), 1.0, max_relative = 1e-12);
    }

    #[test]
    fn matching_hits_the_target() {
        let s = Spheroid::matching(|s| -s.reduced_volume(), -0.9, 1.0, 20.0);
        assert_relative_eq!(s.reduced_volume(), 0.9, max_relative = 1e-14);
        assert!(s.c > s.b);
        let s = Spheroid::matching(Spheroid::length, 3.5, 0.05, 20.0);
        assert_relative_eq!(s.length(), 3.5, max_relative = 1e-14);
        // Against sixty bisections, over the measures and sides a start matches, with the
        // evaluations counted.
        let bisected = |f: &dyn Fn(f64) -> f64, (mut lo, mut hi): (f64, f64)| {
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if f(mid) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            0.5 * (lo + hi)
        };
        type Measure = fn(&Spheroid) -> f64;
        let cases: [(Measure, f64, f64, f64); 6] = [
            (|s| -s.reduced_volume(), -0.999, 1.0, 20.0),
            (|s| -s.reduced_volume(), -0.5, 1.0, 20.0),
            (Spheroid::reduced_volume, 0.6, 0.05, 1.0),
            (Spheroid::length, 3.2, 0.05, 20.0),
            (Spheroid::length, 8.0, 0.05, 20.0),
            (Spheroid::height, 0.5, 0.05, 20.0),
        ];
        for (measure, target, lo, hi) in cases {
            let calls = std::cell::Cell::new(0);
            let f = |la: f64| {
                calls.set(calls.get() + 1);
                measure(&Spheroid::with_aspect(la.exp())) - target
            };
            let root = increasing_root(f, lo.ln(), hi.ln()).expect("a sign change");
            assert!(calls.get() <= 32, "{target}: {} evaluations", calls.get());
            let reference = bisected(&f, (lo.ln(), hi.ln()));
            assert_relative_eq!(root, reference, epsilon = 1e-14, max_relative = 1e-13);
        }
        assert_eq!(increasing_root(|x| x - 5.0, 0.0, 1.0), None);
        assert_eq!(increasing_root(|x| x, 0.0, 1.0), Some(0.0));
    }

    /// `int_lo^hi f` by 16-point Gauss–Legendre on `panels` equal panels.
    fn gauss_legendre(lo: f64, hi: f64, panels: usize, f: impl Fn(f64) -> f64) -> f64 {
        const X: [f64; 8] = [
            0.095_012_509_837_637_44,
            0.281_603_550_779_258_9,
            0.458_016_777_657_227_4,
            0.617_876_244_402_643_8,
            0.755_404_408_355_003,
            0.865_631_202_387_831_8,
            0.944_575_023_073_232_6,
            0.989_400_934_991_649_9,
        ];
        const W: [f64; 8] = [
            0.189_450_610_455_068_5,
            0.182_603_415_044_923_6,
            0.169_156_519_395_002_5,
            0.149_595_988_816_576_7,
            0.124_628_971_255_533_9,
            0.095_158_511_682_492_78,
            0.062_253_523_938_647_89,
            0.027_152_459_411_754_09,
        ];
        let width = (hi - lo) / panels as f64;
        let mut total = 0.0;
        for p in 0..panels {
            let mid = lo + (p as f64 + 0.5) * width;
            for (x, w) in X.iter().zip(W) {
                total += w * (f(mid - 0.5 * width * x) + f(mid + 0.5 * width * x));
            }
        }
        total * 0.5 * width
    }

    #[test]
    fn the_angles_walked_node_to_node_have_the_arclengths_asked_for() {
        // Prolate, oblate and far from the sphere, on meshes from one node to the cap's 63 and
        // a graded one, past the equator too; each angle's arclength from the pole by
        // Gauss–Legendre on 64 panels of the speed.
        let graded: Vec<f64> = (1..8).map(|i| 3.0 * (i as f64 / 8.0).powi(2)).collect();
        for aspect in [0.4, 1.0, 1.6, 5.0] {
            let spheroid = Spheroid::with_aspect(aspect);
            let half = spheroid.length() / 2.0;
            for count in [1, 7, 63] {
                let s: Vec<f64> = (1..=count)
                    .map(|i| 2.0 * half * i as f64 / (count + 1) as f64)
                    .collect();
                let graded = graded.iter().map(|g| g * half / 3.0);
                for s in [s, graded.collect()] {
                    for (&target, theta) in s.iter().zip(spheroid.angles(&s)) {
                        let fine = gauss_legendre(0.0, theta, 64, |t| spheroid.speed(t));
                        assert_relative_eq!(fine, target, epsilon = 1e-12, max_relative = 1e-12);
                    }
                }
            }
            // The whole meridian is the length.
            assert_relative_eq!(
                spheroid.arclength(PI),
                spheroid.length(),
                max_relative = 1e-14
            );
        }
    }

    #[test]
    fn sphere_profile_is_exact() {
        let s = Spheroid::with_aspect(1.0);
        let sigma = 2.0;
        let params = crate::model::Parameters {
            eta: 0.0,
            sigma,
            pressure: -2.0 * sigma,
            c0: 0.0,
        };
        let y = s.state_at(1.1, &params);
        assert_relative_eq!(y[idx::PSI], 1.1, epsilon = 1e-12);
        assert_relative_eq!(y[idx::PSI_S], 1.0, epsilon = 1e-12);
        assert_relative_eq!(y[idx::R], 1.1f64.sin(), epsilon = 1e-12);
        assert_relative_eq!(y[idx::GAMMA], 0.5 * sigma * 2.2f64.sin(), epsilon = 1e-10);
    }
}
