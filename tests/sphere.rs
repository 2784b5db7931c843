//! The exact sphere: fixed tension and pressure give the unit sphere to round-off, with and
//! without spontaneous curvature; nu = 1 with zero force is refused as degenerate.

mod common;
use common::{config, parse, solved};
use spindle::config::ConfigError;

#[test]
fn unit_sphere_from_tension_and_pressure() {
    // configs/sphere.toml starts Newton from a wrong slope and length.
    let (report, o) = solved(&config("sphere"));
    assert!(report.iterations > 0, "the start is not the answer");
    let exact = [
        ("energy", o.energy, 1.0),
        ("nu", o.reduced_volume, 1.0),
        ("length", o.length, std::f64::consts::PI),
        ("height", o.height, 2.0),
        ("pole slope", o.pole_slope, 1.0),
        ("area", o.area / (4.0 * std::f64::consts::PI), 1.0),
        ("force", o.force, 0.0),
    ];
    for (name, value, expected) in exact {
        assert!(
            (value - expected).abs() < 2e-12,
            "{name}: {value} vs {expected}"
        );
    }
    assert!(o.hamiltonian_max < 1e-12);
}

#[test]
fn sphere_with_spontaneous_curvature() {
    // With C0 the unit sphere is stationary for P = -2 Sigma + 2 C0 - C0^2; its energy is
    // (1/8) int r (2 - C0)^2 ds = (2 - C0)^2 / 4.
    let c0: f64 = 0.5;
    let sigma = 2.0;
    let pressure = -2.0 * sigma + 2.0 * c0 - c0 * c0;
    let run = parse(&format!(
        "[membrane]\nspontaneous_curvature = {c0}\n[fixed]\ntension = {sigma}\npressure = {pressure}\n[guess]\npole_slope = 1.2\nlength = 3.0\n[solver]\ntolerance = 1e-12\n"
    ));
    let (_, o) = solved(&run);
    assert!((o.reduced_volume - 1.0).abs() < 2e-12);
    assert!(
        (o.energy - (2.0 - c0).powi(2) / 4.0).abs() < 2e-12,
        "{}",
        o.energy
    );
}

#[test]
fn unit_reduced_volume_with_zero_force_is_degenerate() {
    let err =
        spindle::config::parse("[fixed]\nreduced_volume = 1.0\nforce = 0.0\n", "t").unwrap_err();
    match err {
        ConfigError::Invalid { message, .. } => {
            assert!(message.contains("degenerate"), "{message}");
            assert!(message.contains("tension or pressure"), "{message}");
        }
        other => panic!("{other}"),
    }
}
