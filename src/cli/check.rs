//! `spindle check`: another solver's contour in, the verdict out (exit 0 stationary, 1 not,
//! 2 unusable input).

use super::{CheckArgs, deliver, exit};
use anyhow::Context;
use serde_json::{Value, json};
use spindle::check::{self, CheckReport, CheckSettings, DISTANCE_TOLERANCE, RESIDUAL_TOLERANCE};
use spindle::display::show;
use spindle::output;
use spindle::scene::Quantity;
use std::process::ExitCode;

pub fn run(args: &CheckArgs) -> anyhow::Result<ExitCode> {
    let text = std::fs::read_to_string(&args.contour)
        .with_context(|| format!("cannot read {}", args.contour.display()))?;
    let settings = CheckSettings {
        scale: args.scale,
        c0: args.c0,
    };
    let report = check::check(&text, &settings)
        .with_context(|| format!("{} cannot be checked", args.contour.display()))?;
    let out = if args.json {
        serde_json::to_string(&json_of(&report)).context("serialising the check")? + "\n"
    } else {
        text_of(&report, &args.contour.display().to_string())
    };
    let code = if report.stationary {
        exit::OK
    } else {
        exit::NUMERICS
    };
    deliver(&out, code, false)
}

fn json_of(report: &CheckReport) -> Value {
    let mut object = output_value(&report.contour);
    let map = object.as_object_mut().expect("an object");
    let (resolve, distance, differences) = match &report.resolve {
        Ok(r) => (
            output::summary(&r.report, &r.run),
            r.distance.map_or(Value::Null, |d| json!(d)),
            Value::Object(
                r.differences
                    .iter()
                    .map(|(k, v)| ((*k).to_string(), json!(v)))
                    .collect(),
            ),
        ),
        Err(e) => (json!({ "error": e }), Value::Null, Value::Null),
    };
    if let Ok(r) = &report.resolve {
        map.insert("resolved_at".into(), json!(r.fixed));
    }
    map.insert("distance".into(), distance);
    map.insert("stationary".into(), json!(report.stationary));
    map.insert("reasons".into(), json!(report.reasons));
    map.insert(
        "criterion".into(),
        json!({
            "distance_tolerance": DISTANCE_TOLERANCE,
            "shape_residual_relative_tolerance": RESIDUAL_TOLERANCE,
        }),
    );
    map.insert("differences".into(), differences);
    map.insert("resolve".into(), resolve);
    map.insert("spindle_version".into(), json!(env!("CARGO_PKG_VERSION")));
    object
}

fn output_value<T: serde::Serialize>(value: &T) -> Value {
    serde_json::to_value(value).unwrap_or(Value::Null)
}

fn text_of(report: &CheckReport, path: &str) -> String {
    use std::fmt::Write;
    let o = &report.contour;
    let mut s = String::new();
    let scale = if o.scale_source == "given" {
        format!("lengths divided by --scale {}", o.scale)
    } else {
        format!(
            "scaled to l_c = sqrt(A/4 pi) detected from its area: lengths divided by {:.12}",
            o.scale
        )
    };
    let order = if o.reversed {
        "south pole first, turned"
    } else {
        "north pole first"
    };
    let _ = writeln!(
        s,
        "spindle check {path}: {} points, {order}, {scale}",
        o.points
    );
    if o.poles_added > 0 {
        let _ = writeln!(
            s,
            "  {} end(s) off the axis joined to it by a parabola",
            o.poles_added
        );
    }
    if o.repeats_dropped > 0 {
        let _ = writeln!(
            s,
            "  {} sample(s) repeating the one before dropped",
            o.repeats_dropped
        );
    }
    let _ = writeln!(s, "the contour alone:");
    let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.12}"));
    let rows = [
        ("area", o.area),
        ("volume", o.volume),
        ("reduced volume", o.reduced_volume),
        ("length", o.length),
        ("height", o.height),
        ("energy E/(8 pi k)", o.energy),
        ("pressure P", o.pressure),
        ("tension Sigma", o.tension),
        ("force (equator)", o.force),
    ];
    for (name, value) in rows {
        let _ = writeln!(s, "  {name:<24} {value:>18.12}");
    }
    let _ = writeln!(
        s,
        "  {:<24} {:>18}",
        "force (north pole fit)",
        opt(o.force_pole_north)
    );
    let _ = writeln!(
        s,
        "  {:<24} {:>18}",
        "force (south pole fit)",
        opt(o.force_pole_south)
    );
    let _ = writeln!(
        s,
        "  {:<24} {:>18.3e}",
        "max |Hamiltonian|", o.hamiltonian_max
    );
    let _ = writeln!(
        s,
        "  {:<24} {:>18.3e}  ({:.2e} of its largest term)",
        "max |shape residual|", o.shape_residual_max, o.shape_residual_relative
    );
    let _ = writeln!(s, "  {:<24} {:>18.3e}", "min gap", o.min_gap);
    match &report.resolve {
        Err(e) => {
            let _ = writeln!(s, "no re-solve: {e}");
        }
        Ok(r) => {
            let symmetry = if o.mirror_symmetric { "mirror" } else { "none" };
            let scene = if r.as_sphere() {
                format!(
                    "as the sphere (reduced volume 1 to {:.1e}, where fixed reduced volume and height are degenerate), at fixed tension {} and pressure {}",
                    (1.0 - o.reduced_volume).abs(),
                    show(r.run.scene.get(Quantity::Tension).unwrap_or(f64::NAN)),
                    show(r.run.scene.get(Quantity::Pressure).unwrap_or(f64::NAN))
                )
            } else {
                "at fixed reduced volume and height".to_string()
            };
            let _ = writeln!(
                s,
                "re-solved {scene} (C0 = {}, symmetry {symmetry}), from the contour: {}",
                r.run.scene.c0,
                if r.report.converged() {
                    format!("converged in {} Newton iterations", r.report.iterations)
                } else {
                    format!("NOT converged ({})", r.report.status.describe())
                }
            );
            if r.as_sphere() {
                let _ = writeln!(
                    s,
                    "  (a sphere is stationary at every tension: the contour's P and Sigma above are one point of P = -2 Sigma + 2 C0 - C0^2, and are not compared)"
                );
            }
            if let (Some(d), Some(shape)) = (r.distance, r.report.converged_shape()) {
                let q = &shape.observables;
                let _ = writeln!(
                    s,
                    "  {:<24} {:>18} {:>18} {:>10}",
                    "", "re-solved", "re-solved - contour", ""
                );
                let value = |k: &str| match k {
                    "area" => q.area,
                    "reduced_volume" => q.reduced_volume,
                    "length" => q.length,
                    "height" => q.height,
                    "energy" => q.energy,
                    "pressure" => q.pressure,
                    "tension" => q.tension,
                    _ => q.force,
                };
                for (k, diff) in &r.differences {
                    let _ = writeln!(s, "  {k:<24} {:>18.12} {diff:>18.3e}", value(k));
                }
                let _ = writeln!(s, "  {:<24} {d:>18.3e}", "distance");
            }
        }
    }
    if report.stationary {
        let _ = writeln!(
            s,
            "stationary: yes (distance <= {DISTANCE_TOLERANCE:.0e}, shape residual <= {RESIDUAL_TOLERANCE:.0e} of its terms)"
        );
    } else {
        let _ = writeln!(s, "stationary: NO: {}", report.reasons.join("; "));
    }
    s
}
