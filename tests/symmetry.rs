//! `symmetry = "none"`: the whole contour with series at both poles, matched at mid-arclength.
//! It reproduces the mirror-symmetric shapes and also finds up-down asymmetric ones.

mod common;
use common::{config, parse, solved};
use spindle::scene::Symmetry;

#[test]
fn none_reproduces_mirror_shapes() {
    for name in ["prolate-0.90", "table1-c", "fixed-height"] {
        let mirror = config(name);
        let mut none = mirror.clone();
        none.scene =
            spindle::scene::Scene::new(mirror.scene.fixed(), mirror.scene.c0, Symmetry::None)
                .unwrap();
        let (_, a) = solved(&mirror);
        let (_, b) = solved(&none);
        for (what, x, y) in [
            ("nu", a.reduced_volume, b.reduced_volume),
            ("energy", a.energy, b.energy),
            ("height", a.height, b.height),
            ("tension", a.tension, b.tension),
            ("force", a.force, b.force),
        ] {
            assert!(
                (x - y).abs() < 1e-8 * (1.0 + x.abs()),
                "{name} {what}: {x} vs {y}"
            );
        }
        let south = b.pole_slope_south.expect("none has a south slope");
        assert!((south - b.pole_slope).abs() < 1e-8 * (1.0 + south.abs()));
    }
}

#[test]
fn an_up_down_asymmetric_shape() {
    let (report, o) = solved(&config("asymmetric"));
    let south = o.pole_slope_south.unwrap();
    assert!(
        (o.pole_slope - south).abs() > 1.0,
        "{} vs {south}",
        o.pole_slope
    );
    assert!(o.hamiltonian_max < 1e-9);
    // Not mirror symmetric: psi at mid-arclength is not pi/2.
    let contour = &report.shape.as_ref().unwrap().contour;
    let mid = contour
        .iter()
        .min_by(|p, q| {
            (p.s - o.length / 2.0)
                .abs()
                .total_cmp(&(q.s - o.length / 2.0).abs())
        })
        .unwrap();
    assert!(
        (mid.psi - std::f64::consts::FRAC_PI_2).abs() > 0.1,
        "psi(L/2) = {}",
        mid.psi
    );
    // And its energy lies above the symmetric shape's of the same nu and C0.
    let symmetric = solved(&parse(
        "[membrane]\nspontaneous_curvature = 1.5\n[fixed]\nreduced_volume = 0.9\nforce = 0\n",
    ))
    .1;
    assert!(o.energy > symmetric.energy);
}

/// Re-integrates the written contour between consecutive rows: every row must follow from the
/// one before by the shape equations, also across the matching point at L/2 (where a
/// mismatched pair of chains would show a jump).
fn assert_contour_is_one_solution(name: &str) {
    let run = config(name);
    let (report, o) = solved(&run);
    let contour = &report.shape.as_ref().unwrap().contour;
    let params = spindle::model::Parameters {
        eta: o.eta,
        sigma: o.tension,
        pressure: o.pressure,
        c0: run.scene.c0,
    };
    let settings = spindle::integrate::IntegratorSettings::with_tolerance(1e-13);
    let mut worst: f64 = 0.0;
    for w in contour.windows(2) {
        let mut y = spindle::model::State::zeros();
        y[0] = w[0].psi;
        y[1] = w[0].psi_s;
        y[2] = w[0].gamma;
        y[3] = w[0].r;
        let end = spindle::integrate::shoot(&params, y, w[0].s, w[1].s, &settings)
            .unwrap()
            .end;
        for (c, value) in [w[1].psi, w[1].psi_s, w[1].gamma, w[1].r]
            .into_iter()
            .enumerate()
        {
            worst = worst.max((end[c] - value).abs() / (1.0 + value.abs()));
        }
    }
    assert!(worst < 1e-8, "{name}: largest jump between rows {worst:e}");
}

#[test]
fn written_contours_are_continuous_solutions() {
    for name in ["asymmetric", "table1-c", "prolate-0.90"] {
        assert_contour_is_one_solution(name);
    }
}
