//! What `spindle map` writes, and how shards are merged into it.
//!
//! Every job becomes text first ([`JobOutput`]: its `map.csv` and `boundaries.csv` rows, its
//! representative contours, how its arms ended), and the set is assembled from that text alone
//! ([`map_set`]): the figures and the summary read their numbers back from the rows (which
//! carry every number at full, round-trip precision). A shard's set holds its jobs' text, so
//! [`merge`] rebuilds exactly the set one run writes. Nothing in the set depends on timing or
//! on the number of threads, and its run id is derived from its content, so one map is the
//! same bytes however, and wherever, it was computed.

use super::branch::{OBSERVABLE_COLUMNS, cell};
use super::files::{FileSet, ReadError, read_set, sha256};
use super::plot::{self, Marker, MarkerKind, Panel, Series};
use super::{contour_csv, to_value};
use crate::continuation::PointKind;
use crate::map::classify::{Class, Classification};
use crate::map::locate::Boundary;
use crate::map::{ArmKind, Job, JobResult, MapPoint, MapSettings, representatives};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The experimental range of spindles, `0.87 < nu < 1` (the paper's Fig. `fig_pd`).
pub const EXPERIMENT: (f64, f64) = (0.87, 1.0);

/// The columns of `map.csv` before the observables.
const PLACE_COLUMNS: [&str; 6] = ["branch", "nu0", "arm", "index", "kind", "arclength"];
/// The columns of `boundaries.csv` before the observables.
const BOUNDARY_PLACE: [&str; 8] = [
    "branch",
    "nu0",
    "arm",
    "boundary",
    "after",
    "located",
    "width",
    "arclength",
];
/// The classification's columns, after the observables.
const CLASS_COLUMNS: [&str; 13] = [
    "dtension_dnu",
    "dpressure_dnu",
    "d2tension_dnu2",
    "d2pressure_dnu2",
    "c1_ss_equator",
    "c1_pole",
    "tip_radius",
    "tip_tilt",
    "convex",
    "dimpled",
    "spindle",
    "tether",
    "class",
];

/// The files of a map set, its index last (contours are added under `contours/`).
pub const FILES: [&str; 6] = [
    "map.csv",
    "boundaries.csv",
    "energy.svg",
    "pressure_tension.svg",
    "shapes.svg",
    "map.json",
];

fn header(place: &[&str]) -> String {
    place
        .iter()
        .chain(OBSERVABLE_COLUMNS.iter())
        .chain(CLASS_COLUMNS.iter())
        .copied()
        .collect::<Vec<_>>()
        .join(",")
}

/// One job's share of a map, as text.
#[derive(Clone, Debug, PartialEq)]
pub struct JobOutput {
    /// The job's index in the map.
    pub index: usize,
    /// Its rows of `map.csv`.
    pub map_rows: Vec<String>,
    /// Its rows of `boundaries.csv`.
    pub boundary_rows: Vec<String>,
    /// Its representative contours: `(file name under contours/, CSV text)`.
    pub contours: Vec<(String, String)>,
    /// Its entry in the index: the job, how its arms ended, or why it failed.
    pub entry: Value,
}

/// The row cells of a point's shape and class, after its place.
fn shape_cells(m: &MapPoint) -> Vec<String> {
    let mut observables = to_value(&m.shape.observables);
    // The located extremes of c1 (between samples), where the solve reports the samples'.
    observables["c1_min"] = json!(m.class.c1_min);
    observables["c1_max"] = json!(m.class.c1_max);
    let c: &Classification = &m.class;
    let class = json!({
        "dtension_dnu": m.slopes.map(|s| s.0),
        "dpressure_dnu": m.slopes.map(|s| s.1),
        "d2tension_dnu2": m.curvatures.map(|s| s.0),
        "d2pressure_dnu2": m.curvatures.map(|s| s.1),
        "c1_ss_equator": c.c1_ss_equator,
        "c1_pole": c.c1_pole,
        "tip_radius": c.tip_radius,
        "tip_tilt": c.tip_tilt,
        "convex": c.convex,
        "dimpled": c.dimpled,
        "spindle": c.spindle,
        "tether": c.tether,
        "class": c.class.key(),
    });
    OBSERVABLE_COLUMNS
        .iter()
        .map(|k| observables.get(*k).map(cell).unwrap_or_default())
        .chain(
            CLASS_COLUMNS
                .iter()
                .map(|k| class.get(*k).map(cell).unwrap_or_default()),
        )
        .collect()
}

/// A point's kind as in `branch.csv`, a fold with its quantity (`fold_height`).
fn kind_key(kind: PointKind) -> String {
    match kind {
        PointKind::Fold(q) => format!("fold_{}", q.key()),
        other => super::branch::kind_name(other).to_string(),
    }
}

/// The `nu0` cell of a row: the job's, or for the family the shape's own reduced volume.
fn nu0_cell(job: Job, m: &MapPoint) -> String {
    cell(&json!(
        job.nu0().unwrap_or(m.shape.observables.reduced_volume)
    ))
}

/// The text of a finished job.
pub fn job_output(index: usize, result: &JobResult) -> JobOutput {
    let job = result.job;
    let mut map_rows = Vec::new();
    let mut boundary_rows = Vec::new();
    let mut contours = Vec::new();
    let mut arms = Vec::new();
    for arm in &result.arms {
        for (i, m) in arm.points.iter().enumerate() {
            let mut row = vec![
                index.to_string(),
                nu0_cell(job, m),
                arm.kind.key().to_string(),
                i.to_string(),
                kind_key(m.kind),
                cell(&json!(m.arclength)),
            ];
            row.extend(shape_cells(m));
            map_rows.push(row.join(","));
        }
        for b in &arm.boundaries {
            boundary_rows.push(boundary_row(index, job, arm.kind, b));
        }
        for (class, m) in representatives(arm) {
            contours.push((
                format!("{index:03}-{}-{}.csv", arm.kind.key(), class.key()),
                contour_csv(&m.shape),
            ));
        }
        contours.sort();
        arms.push(json!({
            "arm": arm.kind.key(),
            "points": arm.points.len(),
            "stop": arm.end.stop,
            "message": arm.end.message,
        }));
    }
    let entry = json!({
        "index": index,
        "job": match job { Job::Family => json!("family"), Job::Branch(nu) => json!({ "nu0": nu }) },
        "arms": arms,
        "failure": result.failure,
    });
    JobOutput {
        index,
        map_rows,
        boundary_rows,
        contours,
        entry,
    }
}

fn boundary_row(index: usize, job: Job, arm: ArmKind, b: &Boundary) -> String {
    let m = &b.point;
    let mut row = vec![
        index.to_string(),
        nu0_cell(job, m),
        arm.key().to_string(),
        b.kind.key(),
        cell(&json!(b.after)),
        b.located.to_string(),
        cell(&json!(b.width)),
        cell(&json!(m.arclength)),
    ];
    row.extend(shape_cells(m));
    row.join(",")
}

/// A row of a CSV by column name.
struct Row<'a> {
    cells: BTreeMap<&'a str, &'a str>,
}

impl<'a> Row<'a> {
    fn parse(header: &'a [&'a str], line: &'a str) -> Self {
        Row {
            cells: header.iter().copied().zip(line.split(',')).collect(),
        }
    }
    fn text(&self, key: &str) -> &'a str {
        self.cells.get(key).copied().unwrap_or("")
    }
    fn number(&self, key: &str) -> Option<f64> {
        self.text(key).parse().ok()
    }
    fn flag(&self, key: &str) -> bool {
        self.text(key) == "true"
    }
}

/// The map's config as the index records it (shards of one map share it): its settings, its
/// number of jobs and the version that computed it.
pub fn config_of(settings: &MapSettings) -> Value {
    json!({
        "map": to_value(settings),
        "jobs": settings.jobs().len(),
        "spindle_version": env!("CARGO_PKG_VERSION"),
    })
}

/// The set of a map of `config` ([`config_of`]), or of shard `k` of `n` for
/// `shard = Some((k, n))` with `n > 1`, from its jobs' text, in job order.
pub fn map_set(config: &Value, shard: Option<(usize, usize)>, outputs: &[JobOutput]) -> FileSet {
    let mut outputs: Vec<&JobOutput> = outputs.iter().collect();
    outputs.sort_by_key(|o| o.index);
    let map_header = header(&PLACE_COLUMNS);
    let boundary_header = header(&BOUNDARY_PLACE);
    let mut map_csv = map_header.clone() + "\n";
    let mut boundaries_csv = boundary_header.clone() + "\n";
    for o in &outputs {
        for r in &o.map_rows {
            let _ = writeln!(map_csv, "{r}");
        }
        for r in &o.boundary_rows {
            let _ = writeln!(boundaries_csv, "{r}");
        }
    }
    let map_names: Vec<&str> = map_header.split(',').collect();
    let boundary_names: Vec<&str> = boundary_header.split(',').collect();
    let rows: Vec<Row> = map_csv
        .lines()
        .skip(1)
        .map(|l| Row::parse(&map_names, l))
        .collect();
    let boundaries: Vec<Row> = boundaries_csv
        .lines()
        .skip(1)
        .map(|l| Row::parse(&boundary_names, l))
        .collect();
    let summary = summary(&rows, &boundaries);
    let mut files = vec![
        ("map.csv".to_string(), map_csv.clone()),
        ("boundaries.csv".to_string(), boundaries_csv.clone()),
        ("energy.svg".to_string(), energy_svg(&rows, &boundaries)),
        (
            "pressure_tension.svg".to_string(),
            pressure_tension_svg(&rows, &boundaries, &summary),
        ),
        ("shapes.svg".to_string(), shapes_svg(&outputs)),
    ];
    for o in &outputs {
        for (name, text) in &o.contours {
            files.push((format!("contours/{name}"), text.clone()));
        }
    }
    let digest = sha256(config.to_string().as_bytes())[..16].to_string();
    let shard = shard.filter(|(_, n)| *n > 1);
    let object = json!({
        "config": config.clone(),
        "config_digest": digest,
        "shard": shard.map(|(k, n)| json!({ "index": k, "count": n })),
        "jobs": outputs.iter().map(|o| o.entry.clone()).collect::<Vec<_>>(),
        "summary": summary,
    });
    let mut set = FileSet {
        files,
        index: "map.json".to_string(),
        object,
        run_id: None,
    };
    // The run id from the content: the same map is the same bytes.
    let mut all = set.object.to_string();
    for (name, text) in &set.files {
        all.push_str(name);
        all.push_str(&sha256(text.as_bytes()));
    }
    set.run_id = Some(sha256(all.as_bytes())[..16].to_string());
    set
}

/// The rows of one arm of one branch, in order.
fn arm_rows<'r, 'a>(rows: &'r [Row<'a>]) -> BTreeMap<(usize, &'a str), Vec<&'r Row<'a>>> {
    let mut arms: BTreeMap<(usize, &str), Vec<&Row>> = BTreeMap::new();
    for r in rows {
        let branch = r.text("branch").parse().unwrap_or(usize::MAX);
        arms.entry((branch, r.text("arm"))).or_default().push(r);
    }
    arms
}

/// Whether an onset is one of the paper's markers: `Sigma(nu)` convex and `P(nu)` concave
/// there (the signs of the arm's nearest point).
fn is_marked(rows: &[Row], b: &Row) -> bool {
    concavity(rows, b).is_some_and(|(t, p)| t > 0.0 && p < 0.0)
}

/// `(d2Sigma/dnu2, d2P/dnu2)` at the point of `b`'s arm nearest to it.
fn concavity(rows: &[Row], b: &Row) -> Option<(f64, f64)> {
    let s = b.number("arclength")?;
    let nearest = rows
        .iter()
        .filter(|r| r.text("branch") == b.text("branch") && r.text("arm") == b.text("arm"))
        .min_by(|x, y| {
            let d = |r: &Row| (r.number("arclength").unwrap_or(f64::INFINITY) - s).abs();
            d(x).total_cmp(&d(y))
        })?;
    Some((
        nearest.number("d2tension_dnu2")?,
        nearest.number("d2pressure_dnu2")?,
    ))
}

/// A spindle's onset: where `c1_ss` at the equator changes sign on a convex, pulled shape.
/// (Located, with `c1_ss` turning positive: an unlocated crossing's shape is a bracket's end,
/// not the onset.)
fn is_onset(b: &Row) -> bool {
    b.text("boundary") == "equator_concavity"
        && b.flag("located")
        && b.number("after").is_some_and(|a| a > 0.0)
        && b.flag("convex")
        && b.number("force").is_some_and(|f| f > 0.0)
}

/// The boundary kinds that can end a stretch of spindles: the class changes only where one
/// of its conditions (or an earlier class's) changes sign.
const SPINDLE_ENDS: [&str; 6] = [
    "convex",
    "equator_concavity",
    "force_sign",
    "pole_curvature",
    "tether",
    "self_contact",
];

/// The reduced volumes of a stretch property along one arm: those of its computed `points`
/// where `holds`, and where each stretch ends between two computed points: of the located
/// boundaries of `kinds` between them, the one nearest the point that holds (beyond it the
/// property changed). So a stretch's ends are where they were located, not the first and
/// last computed points inside it (which move with the step sizes).
fn stretch_nu(
    points: &[&Row],
    boundaries: &[&Row],
    kinds: &[&str],
    holds: impl Fn(&Row) -> bool,
) -> Vec<f64> {
    let nu = |r: &Row| r.number("reduced_volume");
    let mut out: Vec<f64> = points
        .iter()
        .filter(|r| holds(r))
        .filter_map(|r| nu(r))
        .collect();
    let mut samples: Vec<(f64, bool)> = points
        .iter()
        .filter_map(|r| Some((r.number("arclength")?, holds(r))))
        .collect();
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let ends: Vec<(f64, &Row)> = boundaries
        .iter()
        .filter(|b| b.flag("located") && kinds.contains(&b.text("boundary")))
        .filter_map(|b| Some((b.number("arclength")?, *b)))
        .collect();
    for pair in samples.windows(2) {
        let ((s, p), (t, q)) = (pair[0], pair[1]);
        if p == q {
            continue;
        }
        let inside = if p { s } else { t };
        let end = ends
            .iter()
            .filter(|(a, _)| s < *a && *a < t)
            .min_by(|x, y| (x.0 - inside).abs().total_cmp(&(y.0 - inside).abs()));
        if let Some(v) = end.and_then(|(_, b)| nu(b)) {
            out.push(v);
        }
    }
    out
}

/// The located boundaries of one arm.
fn arm_boundaries<'r, 'a>(boundaries: &'r [Row<'a>], branch: usize, arm: &str) -> Vec<&'r Row<'a>> {
    boundaries
        .iter()
        .filter(|b| b.text("branch").parse() == Ok(branch) && b.text("arm") == arm)
        .collect()
}

/// The numbers the paper's Section IV states, from the rows (see `validation/map`).
fn summary(rows: &[Row], boundaries: &[Row]) -> Value {
    let nu = |r: &Row| r.number("reduced_volume");
    let spindle = |r: &Row| r.text("class") == "spindle";
    let arms = arm_rows(rows);
    let spindles_where = |on: &dyn Fn(&Row) -> bool| -> Vec<f64> {
        arms.iter()
            .flat_map(|((branch, arm), points)| {
                let ends = arm_boundaries(boundaries, *branch, arm);
                stretch_nu(points, &ends, &SPINDLE_ENDS, |r| spindle(r) && on(r))
            })
            .collect()
    };
    let spindles = spindles_where(&|_| true);
    let range = |v: &[f64]| -> Value {
        if v.is_empty() {
            Value::Null
        } else {
            json!([
                v.iter().copied().fold(f64::INFINITY, f64::min),
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            ])
        }
    };
    let onsets: Vec<&Row> = boundaries
        .iter()
        .filter(|b| is_onset(b) && b.text("arm") == "inflate")
        .collect();
    // The paper's markers: onsets where Sigma(nu) is convex and P(nu) concave.
    let marked: Vec<&&Row> = onsets.iter().filter(|b| is_marked(rows, b)).collect();
    let marked_branches: Vec<&str> = marked.iter().map(|b| b.text("branch")).collect();
    let marked_spindles = spindles_where(&|r| marked_branches.contains(&r.text("branch")));
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let tensions: Vec<f64> = onsets.iter().filter_map(|b| b.number("tension")).collect();
    let marked_tensions: Vec<f64> = marked.iter().filter_map(|b| b.number("tension")).collect();
    let mean_tension = mean(&tensions);
    // The free family's convexity: where max c1 crosses zero on it.
    let family_convex: Vec<f64> = boundaries
        .iter()
        .filter(|b| b.text("arm") == "family" && b.text("boundary") == "convex")
        .filter_map(nu)
        .collect();
    // Where the concavity at the onset changes: the unmarked onset just below the lowest
    // marked one (in nu0), and that marked one.
    let onset_nu0: Vec<(f64, bool)> = onsets
        .iter()
        .filter_map(|b| Some((b.number("nu0")?, is_marked(rows, b))))
        .collect();
    let first_marked = onset_nu0
        .iter()
        .filter(|o| o.1)
        .map(|o| o.0)
        .reduce(f64::min);
    let last_unmarked = first_marked.and_then(|m| {
        onset_nu0
            .iter()
            .filter(|o| !o.1 && o.0 < m)
            .map(|o| o.0)
            .reduce(f64::max)
    });
    let mut branches = Vec::new();
    for ((branch, arm), points) in &arms {
        let (branch, arm) = (*branch, *arm);
        if arm != "inflate" {
            continue;
        }
        let on_branch = |kind: &str| -> Vec<&Row> {
            boundaries
                .iter()
                .filter(|b| {
                    b.text("branch").parse() == Ok(branch)
                        && b.text("arm") == arm
                        && b.text("boundary") == kind
                })
                .collect()
        };
        let convex = stretch_nu(points, &on_branch("convex"), &["convex"], |r| {
            r.flag("convex")
        });
        let onset = on_branch("equator_concavity")
            .into_iter()
            .find(|b| is_onset(b));
        let signs = onset.and_then(|b| concavity(rows, b));
        let nus =
            |kind: &str| -> Vec<f64> { on_branch(kind).iter().filter_map(|b| nu(b)).collect() };
        branches.push(json!({
            "branch": branch,
            "nu0": points.first().and_then(|r| r.number("nu0")),
            "convex_nu": range(&convex),
            "spindle_onset": onset.map(|b| json!({
                "reduced_volume": nu(b), "tension": b.number("tension"), "pressure": b.number("pressure"),
                "force": b.number("force"), "energy": b.number("energy"),
                "d2tension_dnu2": signs.map(|s| s.0), "d2pressure_dnu2": signs.map(|s| s.1),
            })),
            "tension_inflections_nu": nus("tension_inflection"),
            "pressure_inflections_nu": nus("pressure_inflection"),
            "tether_nu": nus("tether"),
        }));
    }
    json!({
        "spindle_nu": range(&spindles),
        "spindle_onsets": tensions.len(),
        "mean_tension_at_onsets": mean_tension,
        "spindle_nu_marked_branches": range(&marked_spindles),
        "marked_onsets_nu0": marked.iter().filter_map(|b| b.number("nu0")).collect::<Vec<_>>(),
        "mean_tension_at_marked_onsets": mean(&marked_tensions),
        "free_family_convex_boundary_nu": family_convex,
        "onset_concavity_changes_between_nu0": [last_unmarked, first_marked],
        "branches": branches,
    })
}

/// Consecutive runs of rows where `keep` holds, as lines of `(x, y)`.
fn stretches(
    points: &[&Row],
    keep: impl Fn(&Row) -> bool,
    xy: impl Fn(&Row) -> Option<(f64, f64)>,
) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for r in points {
        match (keep(r), xy(r)) {
            (true, Some(p)) => current.push(p),
            _ => {
                if current.len() > 1 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        out.push(current);
    }
    out
}

/// Energy against `nu`: the free family dashed, each branch thin, its convex stretches thick
/// and its spindles on them red, the spindle onsets as dots, the experimental range shaded.
fn energy_svg(rows: &[Row], boundaries: &[Row]) -> String {
    let xy = |r: &Row| Some((r.number("reduced_volume")?, r.number("energy")?));
    let mut series = Vec::new();
    for ((_, arm), points) in arm_rows(rows) {
        let all: Vec<(f64, f64)> = points.iter().filter_map(|r| xy(r)).collect();
        if arm == "family" {
            series.push(Series::new("free prolate family", all, 3).dashed());
            continue;
        }
        series.push(Series::new("", all, 3).width(1));
        for s in stretches(&points, |r| r.flag("convex"), xy) {
            series.push(Series::new("", s, 4).width(3));
        }
        for s in stretches(&points, |r| r.text("class") == "spindle", xy) {
            series.push(Series::new("", s, 1).width(2));
        }
    }
    for (colour, label) in [(4, "convex (c1 < 0 everywhere)"), (1, "spindle")] {
        if let Some(s) = series.iter_mut().find(|s| s.colour == colour) {
            s.label = label.into();
        }
    }
    let markers = onset_markers(rows, boundaries, xy);
    let panel = Panel {
        title: "Bending energy along the fixed-area, fixed-length branches".into(),
        x_label: "reduced volume nu".into(),
        y_label: "E_b / (8 pi kappa)".into(),
        series,
        markers,
        bands: vec![(EXPERIMENT.0, EXPERIMENT.1, "spindles in experiment".into())],
        levels: Vec::new(),
    };
    plot::panels_svg(&[panel])
}

/// The spindle onsets: the paper's markers filled, the others open.
fn onset_markers(
    rows: &[Row],
    boundaries: &[Row],
    xy: impl Fn(&Row) -> Option<(f64, f64)>,
) -> Vec<Marker> {
    boundaries
        .iter()
        .filter(|b| is_onset(b))
        .filter_map(|b| {
            Some(Marker {
                label: String::new(),
                at: xy(b)?,
                kind: if is_marked(rows, b) {
                    MarkerKind::Dot(1)
                } else {
                    MarkerKind::Fold
                },
            })
        })
        .collect()
}

/// `P/2` and `Sigma` against `nu` on the convex stretches, the spindle onsets marked, the mean
/// tension at them dashed.
fn pressure_tension_svg(rows: &[Row], boundaries: &[Row], summary: &Value) -> String {
    let panel =
        |title: &str, y_label: &str, y: &dyn Fn(&Row) -> Option<f64>, level: Option<f64>| {
            let xy = |r: &Row| Some((r.number("reduced_volume")?, y(r)?));
            let mut series = Vec::new();
            for ((_, arm), points) in arm_rows(rows) {
                if arm == "family" {
                    continue;
                }
                for s in stretches(&points, |r| r.flag("convex"), xy) {
                    series.push(Series::new("", s, 4));
                }
            }
            Panel {
                title: title.into(),
                x_label: "reduced volume nu".into(),
                y_label: y_label.into(),
                series,
                markers: onset_markers(rows, boundaries, xy),
                bands: vec![(EXPERIMENT.0, EXPERIMENT.1, "experiment".into())],
                levels: level
                    .map(|t| vec![(t, format!("mean tension at the filled onsets {t:.3}"))])
                    .unwrap_or_default(),
            }
        };
    let mean = summary["mean_tension_at_marked_onsets"].as_f64();
    plot::panels_svg(&[
        panel(
            "Pressure on the convex stretches",
            "P / 2",
            &|r: &Row| Some(r.number("pressure")? / 2.0),
            None,
        ),
        panel(
            "Tension on the convex stretches",
            "Sigma",
            &|r: &Row| r.number("tension"),
            mean,
        ),
    ])
}

/// Up to three representative contours per class, spread over the branches.
fn shapes_svg(outputs: &[&JobOutput]) -> String {
    let mut by_class: BTreeMap<Class, Vec<(&str, &str)>> = BTreeMap::new();
    for o in outputs {
        for (name, text) in &o.contours {
            let class = name
                .trim_end_matches(".csv")
                .rsplit('-')
                .next()
                .and_then(Class::from_key);
            if let Some(c) = class {
                by_class
                    .entry(c)
                    .or_default()
                    .push((name.as_str(), text.as_str()));
            }
        }
    }
    let mut outlines = Vec::new();
    for (class, files) in by_class {
        let n = files.len();
        let picks: Vec<usize> = match n {
            0 => Vec::new(),
            1..=3 => (0..n).collect(),
            _ => vec![0, n / 2, n - 1],
        };
        for i in picks {
            let (name, text) = files[i];
            let mut lines = text.lines();
            let columns: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
            let (ri, zi) = (
                columns.iter().position(|c| *c == "r"),
                columns.iter().position(|c| *c == "z"),
            );
            let (Some(ri), Some(zi)) = (ri, zi) else {
                continue;
            };
            let meridian: Vec<(f64, f64)> = lines
                .filter_map(|l| {
                    let cells: Vec<&str> = l.split(',').collect();
                    Some((cells.get(ri)?.parse().ok()?, cells.get(zi)?.parse().ok()?))
                })
                .collect();
            let height = meridian.first().map_or(0.0, |p| p.1);
            outlines.push((
                format!("{} ({})", class.key(), name.trim_end_matches(".csv")),
                plot::outline_of(&meridian, height),
            ));
        }
    }
    plot::outlines_svg(
        "Representative shapes of each class (branch-arm-class)",
        &outlines,
        4,
    )
}

/// Why shards cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A directory's set could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The sets do not make one map.
    #[error("{0}")]
    Mismatch(String),
}

/// A shard's set read back: its map settings' digest, its shard, its jobs' text.
struct Shard {
    digest: String,
    config: Value,
    shard: Option<(usize, usize)>,
    outputs: Vec<JobOutput>,
}

fn read_shard(dir: &Path) -> Result<Shard, MergeError> {
    let set = read_set(dir, "map.json")?;
    let bad = |m: String| MergeError::Mismatch(format!("{}: {m}", dir.display()));
    let text = |name: &str| -> Result<String, MergeError> {
        let bytes = set
            .files
            .get(name)
            .ok_or_else(|| bad(format!("lists no {name}")))?;
        String::from_utf8(bytes.clone()).map_err(|_| bad(format!("{name} is not UTF-8")))
    };
    let index = &set.index;
    let digest = index["config_digest"]
        .as_str()
        .ok_or_else(|| bad("map.json has no config_digest: not a map".into()))?
        .to_string();
    let shard = match &index["shard"] {
        Value::Null => None,
        s => Some((
            s["index"].as_u64().ok_or_else(|| bad("bad shard".into()))? as usize,
            s["count"].as_u64().ok_or_else(|| bad("bad shard".into()))? as usize,
        )),
    };
    let mut outputs: BTreeMap<usize, JobOutput> = BTreeMap::new();
    for entry in index["jobs"]
        .as_array()
        .ok_or_else(|| bad("map.json lists no jobs".into()))?
    {
        let i = entry["index"]
            .as_u64()
            .ok_or_else(|| bad("a job without an index".into()))? as usize;
        outputs.insert(
            i,
            JobOutput {
                index: i,
                map_rows: Vec::new(),
                boundary_rows: Vec::new(),
                contours: Vec::new(),
                entry: entry.clone(),
            },
        );
    }
    let mut place =
        |csv: &str, rows: fn(&mut JobOutput) -> &mut Vec<String>| -> Result<(), MergeError> {
            for line in csv.lines().skip(1) {
                let branch: usize = line
                    .split(',')
                    .next()
                    .and_then(|b| b.parse().ok())
                    .ok_or_else(|| {
                        bad(format!(
                            "a row without its branch: {}",
                            crate::display::excerpt(line)
                        ))
                    })?;
                let o = outputs.get_mut(&branch).ok_or_else(|| {
                    bad(format!(
                        "a row of branch {branch}, which the index does not list"
                    ))
                })?;
                rows(o).push(line.to_string());
            }
            Ok(())
        };
    place(&text("map.csv")?, |o| &mut o.map_rows)?;
    place(&text("boundaries.csv")?, |o| &mut o.boundary_rows)?;
    for (name, bytes) in &set.files {
        let Some(file) = name.strip_prefix("contours/") else {
            continue;
        };
        let branch: usize = file
            .split('-')
            .next()
            .and_then(|b| b.parse().ok())
            .ok_or_else(|| bad(format!("{name}: not a map contour")))?;
        let o = outputs.get_mut(&branch).ok_or_else(|| {
            bad(format!(
                "{name}: of branch {branch}, which the index does not list"
            ))
        })?;
        o.contours.push((
            file.to_string(),
            String::from_utf8(bytes.clone()).map_err(|_| bad(format!("{name} is not UTF-8")))?,
        ));
    }
    for o in outputs.values_mut() {
        o.contours.sort();
    }
    Ok(Shard {
        digest,
        config: index["config"].clone(),
        shard,
        outputs: outputs.into_values().collect(),
    })
}

/// Joins the sets in `dirs` (the shards of one map, each once) into the set one run of the
/// whole map writes.
pub fn merge(dirs: &[&Path]) -> Result<FileSet, MergeError> {
    let shards: Vec<Shard> = dirs
        .iter()
        .map(|d| read_shard(d))
        .collect::<Result<_, _>>()?;
    let first = shards
        .first()
        .ok_or_else(|| MergeError::Mismatch("no directories to merge".into()))?;
    for (s, d) in shards.iter().zip(dirs) {
        if s.digest != first.digest {
            return Err(MergeError::Mismatch(format!(
                "{} holds a shard of another map (its config differs from {}'s): merge the shards of one config",
                d.display(),
                dirs[0].display()
            )));
        }
    }
    let count = first.shard.map_or(1, |s| s.1);
    let mut seen = vec![false; count];
    for (s, d) in shards.iter().zip(dirs) {
        let (k, n) = s.shard.unwrap_or((1, 1));
        if n != count || k == 0 || k > n {
            return Err(MergeError::Mismatch(format!(
                "{} is shard {k}/{n}, but {} is one of {count}",
                d.display(),
                dirs[0].display()
            )));
        }
        if std::mem::replace(&mut seen[k - 1], true) {
            return Err(MergeError::Mismatch(format!(
                "shard {k}/{n} is given twice ({})",
                d.display()
            )));
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(MergeError::Mismatch(format!(
            "shard {}/{count} is missing: give every shard's directory",
            k + 1
        )));
    }
    let config = first.config.clone();
    let outputs: Vec<JobOutput> = shards.into_iter().flat_map(|s| s.outputs).collect();
    let expected = config["jobs"].as_u64().unwrap_or(0) as usize;
    if outputs.len() != expected {
        return Err(MergeError::Mismatch(format!(
            "the shards hold {} jobs, the map has {expected}",
            outputs.len()
        )));
    }
    Ok(map_set(&config, None, &outputs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stretch_ends_at_its_located_boundaries_not_at_its_last_computed_points() {
        let header = [
            "arclength",
            "reduced_volume",
            "convex",
            "boundary",
            "located",
        ];
        let points = [
            "0.0,0.80,false,,",
            "1.0,0.81,true,,",
            "2.0,0.83,true,,",
            "3.0,0.85,false,,",
        ];
        let boundaries = [
            "0.6,0.805,,convex,true",
            "2.5,0.842,,convex,true",
            // Not located, or of another kind, or inside the stretch: not an end.
            "2.7,0.846,,convex,false",
            "2.6,0.844,,tension_inflection,true",
            "1.5,0.82,,convex,true",
            // Two between the same points: the nearer the convex one ends the stretch.
            "0.3,0.802,,convex,true",
        ];
        let points: Vec<Row> = points.iter().map(|l| Row::parse(&header, l)).collect();
        let boundaries: Vec<Row> = boundaries.iter().map(|l| Row::parse(&header, l)).collect();
        let (p, b): (Vec<&Row>, Vec<&Row>) = (points.iter().collect(), boundaries.iter().collect());
        let mut nu = stretch_nu(&p, &b, &["convex"], |r| r.flag("convex"));
        nu.sort_by(f64::total_cmp);
        assert_eq!(nu, vec![0.805, 0.81, 0.83, 0.842]);
    }
}
