//! The free prolate family from one walk, each shape against independent computations: the
//! pressure against `-6 dE/dnu` (at zero force `dE = -(P/6) dnu`), the tension against the
//! dilation identity, and energy, length and height against a direct solve at a tolerance of
//! `1e-12`.
//!
//! The dilation identity: scaling a shape by `1 + e` leaves the bending energy unchanged for
//! `C0 = 0`, and changes area and volume by `2e A` and `3e V`; at a stationary shape without
//! pole force the first variation `2 Sigma A + 3 P V` vanishes, so with `A = 4 pi`,
//! `V = (4 pi / 3) nu`: `Sigma = -P nu / 2`.

use super::Check;
use crate::branch::BranchReport;
use crate::observables::Observables;

/// The reduced volumes checked, as `prolate-<nu>` cases.
pub const CASES: [f64; 9] = [0.9999, 0.99, 0.95, 0.90, 0.85, 0.80, 0.75, 0.70, 0.65];

/// The free vesicle at `nu`, solved at a tolerance of `1e-12` from spindle's start.
fn solved(nu: f64) -> Option<Observables> {
    super::solved(&format!(
        "[fixed]\nreduced_volume = {nu}\nforce = 0\n[solver]\ntolerance = 1e-12\n"
    ))
}

/// The case name of `nu` (`prolate-0.90`, `prolate-0.9999`).
pub fn case(nu: f64) -> String {
    let digits = if (nu * 100.0).fract().abs() < 1e-9 {
        2
    } else {
        4
    };
    format!("prolate-{nu:.digits$}")
}

/// Every case's five checks.
pub fn checks(family: &BranchReport) -> Vec<Check> {
    let mut checks = Vec::new();
    for nu in CASES {
        let case = case(nu);
        let walked = family
            .at_stop(nu)
            .next()
            .map(|p| p.shape.observables.clone());
        let get = |f: fn(&Observables) -> f64| walked.as_ref().map_or(f64::NAN, f);
        let direct = solved(nu);
        let reference = |f: fn(&Observables) -> f64| direct.as_ref().map_or(f64::NAN, f);
        // -6 dE/dnu by central differences. Near the sphere the deformation grows like
        // sqrt(1 - nu), so the third derivative of E grows like (1 - nu)^(-3/2): the step
        // shrinks with 1 - nu to keep the truncation error below 1e-6 of P.
        let d = 1e-4f64.min(0.01 * (1.0 - nu));
        let slope = match (solved(nu - d), solved(nu + d)) {
            (Some(lo), Some(hi)) => -6.0 * (hi.energy - lo.energy) / (2.0 * d),
            _ => f64::NAN,
        };
        let pressure = get(|o| o.pressure);
        checks.push(Check::new(
            (&case, "pressure"),
            pressure,
            (
                slope,
                "-6 dE/dnu (central differences of solves at nu +- min(1e-4, (1 - nu)/100))",
            ),
            1e-6 * (1.0 + pressure.abs()),
        ));
        let tension = get(|o| o.tension);
        checks.push(Check::new(
            (&case, "tension"),
            tension,
            (-pressure * nu / 2.0, "the dilation identity -P nu / 2"),
            1e-8 * (1.0 + tension.abs()),
        ));
        for (name, f) in [
            (
                "energy",
                (|o: &Observables| o.energy) as fn(&Observables) -> f64,
            ),
            ("length", |o| o.length),
            ("height", |o| o.height),
        ] {
            let r = reference(f);
            checks.push(Check::new(
                (&case, name),
                get(f),
                (r, "a direct solve at tolerance 1e-12"),
                1e-8 * (1.0 + r.abs()),
            ));
        }
    }
    checks
}

#[cfg(test)]
mod tests {
    #[test]
    fn case_names() {
        assert_eq!(super::case(0.9), "prolate-0.90");
        assert_eq!(super::case(0.65), "prolate-0.65");
        assert_eq!(super::case(0.9999), "prolate-0.9999");
        assert_eq!(super::case(0.99), "prolate-0.99");
    }
}
