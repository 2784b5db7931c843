//! Property tests (issue 7, item 7): random scenes and settings, random config text, and
//! damaged `guess.from` directories. Bounded: a few dozen cases each, a few seconds in all.
//!
//! What must hold for every input: no panic; a converged solve holds its fixed values and the
//! area `4 pi`, has only finite observables, and writes a contour with `contour_points` rows; a
//! failed one says why and writes nothing; every refusal is a short message in the config's
//! terms.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use serde_json::Value;
use spindle::config;
use spindle::observables::{Observables, all_finite};
use spindle::output;
use spindle::scene::Quantity;
use spindle::solve::solve;
use std::f64::consts::PI;
use std::path::Path;

/// `cases` cases from a fixed seed, so that CI runs the same cases every time
/// (`PROPTEST_RNG_SEED=n` explores others; `PROPTEST_CASES=n` runs more).
fn bounded(cases: u32) -> Config {
    let defaults = Config::default();
    Config {
        cases: std::env::var("PROPTEST_CASES").map_or(cases, |_| defaults.cases),
        failure_persistence: None,
        max_shrink_iters: 32,
        rng_seed: match defaults.rng_seed {
            RngSeed::Random => RngSeed::Fixed(20_261_217),
            seed => seed,
        },
        ..defaults
    }
}

fn observed(o: &Observables, q: Quantity) -> f64 {
    match q {
        Quantity::ReducedVolume => o.reduced_volume,
        Quantity::Force => o.force,
        Quantity::Length => o.length,
        Quantity::Height => o.height,
        Quantity::Pressure => o.pressure,
        Quantity::Tension => o.tension,
    }
}

/// The messages of refusals: short, and in the config's terms.
fn plain(message: &str) -> Result<(), TestCaseError> {
    prop_assert!(!message.is_empty());
    prop_assert!(
        message.len() < 1500,
        "{} bytes: {message:.300}",
        message.len()
    );
    for internal in ["Raw", "f64", "$__toml", "struct ", "panicked"] {
        prop_assert!(!message.contains(internal), "{internal} in {message}");
    }
    Ok(())
}

/// `message` with the temporary directory `dir` written `DIR`: its random name may spell
/// anything `plain` looks for (`/tmp/.tmpXilf64` failed it once).
fn outside(message: &str, dir: &Path) -> String {
    message.replace(&*dir.to_string_lossy(), "DIR")
}

/// A random scene: the reduced volume and one other quantity (or tension and pressure), a
/// spontaneous curvature, a symmetry, and solver settings.
fn scene_text() -> impl Strategy<Value = String> {
    let second = prop_oneof![
        (-4.0f64..4.0).prop_map(|f| format!("force = {f}")),
        (-15.0f64..15.0).prop_map(|p| format!("pressure = {p}")),
        (0.0f64..15.0).prop_map(|t| format!("tension = {t}")),
        (2.9f64..4.5).prop_map(|l| format!("length = {l}")),
        (1.0f64..3.0).prop_map(|h| format!("height = {h}")),
    ];
    let fixed = prop_oneof![
        4 => (0.62f64..0.995, second).prop_map(|(nu, s)| format!("reduced_volume = {nu}\n{s}")),
        1 => (0.5f64..8.0, -12.0f64..4.0).prop_map(|(t, p)| format!("tension = {t}\npressure = {p}")),
    ];
    let symmetry = prop_oneof![4 => Just("mirror"), 1 => Just("none")];
    let segments = prop_oneof![
        Just(String::new()),
        (2usize..20).prop_map(|n| format!("segments = {n}\n"))
    ];
    (
        fixed,
        -1.2f64..1.2,
        symmetry,
        -11.0f64..-6.0,
        prop_oneof![Just(3usize), Just(5), Just(7)],
        segments,
    )
        .prop_map(|(fixed, c0, symmetry, log_tol, order, segments)| {
            format!(
                "[membrane]\nspontaneous_curvature = {c0}\n[fixed]\n{fixed}\n[shape]\nsymmetry = \"{symmetry}\"\n[solver]\ntolerance = {:e}\nseries_order = {order}\nmax_iterations = 30\n{segments}",
                10f64.powf(log_tol)
            )
        })
}

proptest! {
    #![proptest_config(bounded(100))]

    #[test]
    fn random_scenes_hold_their_fixed_values_or_say_why_not(text in scene_text()) {
        let run = match config::parse(&text, "random.toml") {
            Ok(run) => run,
            // Refused (a length no shape has, say): a short message, nothing solved.
            Err(e) => return plain(&e.to_string()),
        };
        let report = solve(&run);
        let json = output::summary(&report, &run);
        let text_json = json.to_string();
        prop_assert!(!text_json.contains("NaN") && !text_json.contains("inf"));
        for r in json["residual_history"].as_array().unwrap() {
            prop_assert!(r.as_f64().is_some_and(f64::is_finite), "{r} in the residual history");
        }
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let Some(shape) = report.converged_shape() else {
            // Not converged: a hint, and no files.
            plain(report.hint.as_deref().unwrap_or(""))?;
            prop_assert!(output::write(&out, &report, &run).is_err());
            prop_assert!(!out.exists());
            return Ok(());
        };
        prop_assert!(all_finite(shape));
        let o = &shape.observables;
        prop_assert!((o.area - 4.0 * PI).abs() <= 1e-6 * 4.0 * PI, "area {}", o.area);
        for &(q, value) in run.scene.fixed() {
            let got = observed(o, q);
            prop_assert!(
                (got - value).abs() <= 1e-6 * (1.0 + value.abs()),
                "{} = {value} fixed, {got} found", q.key()
            );
        }
        output::write(&out, &report, &run).unwrap();
        let csv = std::fs::read_to_string(out.join("contour.csv")).unwrap();
        prop_assert!(!csv.contains("NaN") && !csv.contains("inf"));
        prop_assert_eq!(csv.lines().count() - 1, shape.closed_contour_len());
        let summary: Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        prop_assert_eq!(summary["contour_points"].as_u64(), Some(shape.closed_contour_len() as u64));
        prop_assert_eq!(summary["files"]["contour.csv"]["rows"].as_u64(), Some(shape.closed_contour_len() as u64));
        // And it is a start a later run accepts.
        prop_assert!(output::read_previous(&out).is_ok());
    }
}

/// Pieces of config text, sensible and not.
fn line() -> impl Strategy<Value = String> {
    let table = prop_oneof![
        Just("fixed"),
        Just("membrane"),
        Just("shape"),
        Just("guess"),
        Just("solver"),
        Just("branch"),
        Just("output"),
        Just("fixed.inner"),
        Just("[fixed]"),
        Just(""),
    ];
    let key = prop_oneof![
        Just("reduced_volume"),
        Just("force"),
        Just("length"),
        Just("height"),
        Just("pressure"),
        Just("tension"),
        Just("spontaneous_curvature"),
        Just("symmetry"),
        Just("family"),
        Just("pole_slope"),
        Just("from"),
        Just("profile"),
        Just("continue_from"),
        Just("tolerance"),
        Just("segments"),
        Just("series_order"),
        Just("pole_offset"),
        Just("max_iterations"),
        Just("parameter"),
        Just("to"),
        Just("steps"),
        Just("\"quoted key\""),
        Just("a.b.c"),
        Just("x"),
    ];
    let value = prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:e}")),
        (-2.0f64..2.0).prop_map(|x| x.to_string()),
        any::<i64>().prop_map(|i| i.to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("1e-300".to_string()),
        Just("true".to_string()),
        Just("1979-05-27T07:32:00Z".to_string()),
        Just("07:32:00".to_string()),
        Just("[1, 2, 3]".to_string()),
        Just("[]".to_string()),
        Just("{ pressure = 1.0 }".to_string()),
        Just("{ a = { b = 1 } }".to_string()),
        Just("\"none\"".to_string()),
        Just("\"\"".to_string()),
        Just("\"/dev/zero\"".to_string()),
        "\"[a-z /.]{0,12}\"".prop_map(|s| s),
    ];
    prop_oneof![
        2 => table.prop_map(|t| format!("[{t}]")),
        6 => (key, value).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => "\\PC{0,30}".prop_map(|s| s),
        1 => Just("[[fixed]]".to_string()),
    ]
}

proptest! {
    #![proptest_config(bounded(2000))]

    #[test]
    fn config_text_never_panics_and_every_refusal_is_plain(lines in prop::collection::vec(line(), 0..14)) {
        let text = lines.join("\n");
        // Parsing only: a valid config is solved by the test above.
        if let Err(e) = config::parse(&text, "fuzz.toml") {
            plain(&e.to_string())?;
        }
    }
}

/// A converged set to damage (solved once, copied for each case).
fn written(dir: &Path) {
    static SET: std::sync::OnceLock<Vec<(String, Vec<u8>)>> = std::sync::OnceLock::new();
    let files = SET.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let run = config::parse("[fixed]\nreduced_volume = 0.9\nforce = 0\n", "t").unwrap();
        output::write(tmp.path(), &solve(&run), &run).unwrap();
        ["summary.json", "contour.csv", "shape.svg"]
            .map(|n| (n.to_string(), std::fs::read(tmp.path().join(n)).unwrap()))
            .to_vec()
    });
    std::fs::create_dir_all(dir).unwrap();
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
}

/// Rewrites the manifest entry of `name` to match its bytes, so that the damage reaches the
/// parser behind the checksum.
fn reindex(dir: &Path, name: &str) {
    let bytes = std::fs::read(dir.join(name)).unwrap();
    let path = dir.join("summary.json");
    let mut summary: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    summary["files"][name]["bytes"] = Value::from(bytes.len());
    summary["files"][name]["sha256"] = Value::from(spindle::output::files::sha256(&bytes));
    std::fs::write(&path, serde_json::to_vec(&summary).unwrap()).unwrap();
}

#[derive(Clone, Debug)]
enum Damage {
    /// Bytes of the summary overwritten.
    Summary(Vec<(usize, u8)>),
    /// The summary cut short.
    Truncated(usize),
    /// A summary scalar replaced.
    Scalar(&'static str, f64),
    /// Bytes of the contour overwritten, its manifest entry made to match.
    Contour(Vec<(usize, u8)>),
}

fn damage() -> impl Strategy<Value = Damage> {
    let edits = || prop::collection::vec((any::<usize>(), any::<u8>()), 1..6);
    let key = prop_oneof![
        Just("length"),
        Just("pole_slope"),
        Just("eta"),
        Just("tension"),
        Just("pressure"),
        Just("pole_slope_south"),
    ];
    let value = prop_oneof![
        any::<f64>(),
        Just(-1.0),
        Just(0.0),
        Just(1e300),
        Just(2.0),
        Just(-1e7)
    ];
    prop_oneof![
        edits().prop_map(Damage::Summary),
        any::<usize>().prop_map(Damage::Truncated),
        (key, value).prop_map(|(k, v)| Damage::Scalar(k, v)),
        edits().prop_map(Damage::Contour),
    ]
}

fn overwrite(path: &Path, edits: &[(usize, u8)]) {
    let mut bytes = std::fs::read(path).unwrap();
    for &(at, b) in edits {
        let n = bytes.len();
        bytes[at % n] = b;
    }
    std::fs::write(path, bytes).unwrap();
}

proptest! {
    #![proptest_config(bounded(300))]

    #[test]
    fn a_damaged_start_is_read_whole_and_sound_or_refused(hurt in damage()) {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("prior");
        written(&dir);
        match &hurt {
            Damage::Summary(edits) => overwrite(&dir.join("summary.json"), edits),
            Damage::Truncated(at) => {
                let path = dir.join("summary.json");
                let bytes = std::fs::read(&path).unwrap();
                std::fs::write(&path, &bytes[..at % bytes.len()]).unwrap();
            }
            Damage::Scalar(key, value) => {
                let path = dir.join("summary.json");
                let mut v: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
                v[*key] = serde_json::json!(value);
                std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
            }
            Damage::Contour(edits) => {
                overwrite(&dir.join("contour.csv"), edits);
                reindex(&dir, "contour.csv");
            }
        }
        match output::read_previous(&dir) {
            Ok(shape) => {
                prop_assert!(shape.length > 2.0 * 2f64.sqrt());
                for x in [shape.pole_slope, shape.eta, shape.tension, shape.pressure, shape.c0] {
                    prop_assert!(x.is_finite());
                }
                prop_assert!(shape.samples.len() >= 4);
                prop_assert!(shape.samples.windows(2).all(|w| w[0].s < w[1].s));
                prop_assert!(shape.samples.iter().all(|p| p.r >= 0.0 && p.s <= shape.length * (1.0 + 1e-12)));
            }
            Err(e) => plain(&outside(&e.to_string(), tmp.path()))?,
        }
        // Through a config: accepted, or an input error naming guess.from.
        let text = format!(
            "[fixed]\nreduced_volume = 0.9\nforce = 0\n[guess]\nfrom = \"{}\"\n",
            dir.display()
        );
        if let Err(e) = config::parse(&text, "from.toml") {
            let message = e.to_string();
            prop_assert!(message.contains("guess.from"), "{message}");
            plain(&outside(&message, tmp.path()))?;
        }
    }
}
