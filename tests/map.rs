//! The spindle map: classification of known shapes, boundaries that lie on their branch, and
//! output that does not depend on threads or on sharding.

mod common;

use common::{config, root, solved, spindle};
use spindle::map::classify::{Class, classify};
use spindle::map::locate::{BoundaryKind, Indicator};
use spindle::map::{ArmKind, Job, MapSettings, run_job};
use std::path::Path;

fn classified(name: &str) -> spindle::map::classify::Classification {
    let run = config(name);
    let report = solved(&run).0;
    let shape = report.converged_shape().expect("converged");
    classify(shape, 0.0, run.solver.tolerance, 0.1)
}

#[test]
fn table1_rows_c_d_e_are_a_spindle_a_convex_prolate_and_not_convex() {
    // Row c: convex, pulled (force 5.26), the curvature largest at the equator.
    let c = classified("table1-c");
    assert_eq!(c.class, Class::Spindle, "{c:?}");
    assert!(c.convex && c.c1_max < 0.0 && c.c1_ss_equator > 0.0, "{c:?}");
    // Row d, the free prolate at nu = 0.9: convex, flattest at the equator, no force.
    let d = classified("table1-d");
    assert_eq!(d.class, Class::Convex, "{d:?}");
    assert!(
        (d.c1_ss_equator + 3.0786).abs() < 1e-3,
        "{}",
        d.c1_ss_equator
    );
    // The exact c1_ss (from the shape equation) against a centred difference of the samples'
    // c1 at the equator: the same to the difference's O(h^2).
    let run = config("table1-d");
    let report = solved(&run).0;
    let contour = &report.converged_shape().unwrap().contour;
    let half = report.converged_shape().unwrap().observables.length / 2.0;
    let m = (0..contour.len())
        .min_by(|&i, &j| {
            (contour[i].s - half)
                .abs()
                .total_cmp(&(contour[j].s - half).abs())
        })
        .unwrap();
    let (p0, p1, p2) = (contour[m - 1], contour[m], contour[m + 1]);
    let (h1, h2) = (p1.s - p0.s, p2.s - p1.s);
    let difference = 2.0 * (h1 * p2.c1 - (h1 + h2) * p1.c1 + h2 * p0.c1) / (h1 * h2 * (h1 + h2));
    assert!(
        (difference - d.c1_ss_equator).abs() < 0.02,
        "{difference} {}",
        d.c1_ss_equator
    );
    // Row e: pushed (force -1.02), its poles concave (c1 = 4.5 there, the largest) and a
    // waist besides: four lobes, so neither convex, nor dimpled at the poles only.
    let e = classified("table1-e");
    assert!(!e.convex && !e.spindle && !e.tether && !e.dimpled, "{e:?}");
    assert!(
        e.c1_pole > 4.0 && e.c1_max == e.c1_pole.max(e.c1_max),
        "{e:?}"
    );
    assert_eq!(e.class, Class::Other, "{e:?}");
    // Row a, the tether (neck radius 0.0185): a tether at radius 0.1, not at 0.01.
    let run = config("table1-a");
    let report = solved(&run).0;
    let shape = report.converged_shape().unwrap();
    let a = classify(shape, 0.0, run.solver.tolerance, 0.1);
    assert_eq!(a.class, Class::Tether, "{a:?}");
    let tip = a.tip_radius.unwrap();
    assert!(tip > 0.0185 && tip < 0.03, "{tip}");
    assert_eq!(
        classify(shape, 0.0, run.solver.tolerance, 0.01).class,
        Class::Other
    );
}

#[test]
fn located_boundaries_lie_where_their_indicator_vanishes() {
    let mut settings = MapSettings::new(vec![0.72, 0.95]);
    settings.solver.tolerance = 1e-10;
    let family = run_job(Job::Family, &settings, &|| false);
    let arm = &family.arms[0];
    assert_eq!(arm.kind, ArmKind::Family);
    // The free prolate loses its convexity (a waist at the equator) at nu = 0.8963.
    let convex: Vec<_> = arm
        .boundaries
        .iter()
        .filter(|b| b.kind == BoundaryKind::Crossing(Indicator::Convex))
        .collect();
    assert_eq!(
        convex.len(),
        1,
        "{:?}",
        arm.boundaries.iter().map(|b| b.kind).collect::<Vec<_>>()
    );
    let b = convex[0];
    assert!(b.located);
    assert!(
        b.point.class.c1_max.abs() < 1e-6,
        "{}",
        b.point.class.c1_max
    );
    let nu = b.point.shape.observables.reduced_volume;
    assert!((nu - 0.8963).abs() < 1e-4, "{nu}");
    // Along the inflated branch from 0.72: the spindle's onset, c1_ss = 0 at the equator,
    // on a convex, pulled shape, and a pressure inflection located to the tangent's accuracy.
    let branch = run_job(Job::Branch(0.72), &settings, &|| false);
    let arm = &branch.arms[0];
    assert_eq!(arm.end.stop, "tether", "{:?}", arm.end);
    let onset = arm
        .boundaries
        .iter()
        .find(|b| {
            b.kind == BoundaryKind::Crossing(Indicator::EquatorConcavity) && b.point.class.convex
        })
        .expect("an onset");
    assert!(onset.located && onset.point.class.c1_ss_equator.abs() < 1e-6);
    assert!(onset.point.shape.observables.force > 0.0);
    let o = &onset.point.shape.observables;
    assert!(
        (o.reduced_volume - 0.7608).abs() < 2e-4,
        "{}",
        o.reduced_volume
    );
    // Fixed area and length hold on a located point.
    assert!((o.length - 4.348541926806145).abs() < 1e-8);
    assert!((o.area - 4.0 * std::f64::consts::PI).abs() < 1e-8);
    // The tether: located where the tip's inflection reaches map.tether_radius.
    let tether = arm
        .boundaries
        .iter()
        .find(|b| b.kind == BoundaryKind::Crossing(Indicator::Tether))
        .expect("the tether's onset");
    assert!(tether.located);
    assert!(
        (tether.point.class.tip_radius.unwrap() - 0.1).abs() < 1e-8,
        "{:?}",
        tether.point.class
    );
    let inflection = arm
        .boundaries
        .iter()
        .find(|b| b.kind == BoundaryKind::PressureInflection)
        .expect("an inflection of P(nu)");
    // Its neighbours' second differences straddle it.
    let s = inflection.point.arclength;
    let before = arm.points.iter().rev().find(|p| p.arclength < s).unwrap();
    let after = arm.points.iter().find(|p| p.arclength > s).unwrap();
    let (b2, a2) = (before.curvatures.unwrap().1, after.curvatures.unwrap().1);
    assert!(
        b2 * a2 < 0.0 || b2.abs().min(a2.abs()) < 1e-2 * b2.abs().max(a2.abs()),
        "{b2} {a2}"
    );
}

const SMALL_MAP: &str = "[map]\nnu0 = [0.72, 0.8, 0.95]\n";

fn files_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let name = p.strip_prefix(dir).unwrap().display().to_string();
            if p.is_dir() {
                stack.push(p);
            } else if !name.starts_with('.') {
                out.push((name, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn one_and_two_threads_and_a_merge_of_shards_write_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("map.toml"), SMALL_MAP).unwrap();
    let run = |args: &[&str]| {
        let out = spindle(args, dir);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    run(&["map", "map.toml", "--out", "one", "--threads", "1"]);
    let text = run(&["map", "map.toml", "--out", "two", "--threads", "2"]);
    assert!(text.contains("spindle map: 4 jobs"), "{text}");
    let one = files_of(&dir.join("one"));
    assert!(
        one.iter().any(|f| f.0 == "map.csv") && one.iter().any(|f| f.0.starts_with("contours"))
    );
    assert_eq!(one, files_of(&dir.join("two")));
    run(&["map", "map.toml", "--out", "s1", "--shard", "1/3"]);
    run(&["map", "map.toml", "--out", "s2", "--shard", "2/3"]);
    run(&["map", "map.toml", "--out", "s3", "--shard", "3/3"]);
    assert_ne!(files_of(&dir.join("s1")), one);
    run(&["merge", "s3", "s1", "s2", "--out", "merged"]);
    assert_eq!(files_of(&dir.join("merged")), one);
    // A missing or doubled shard is refused, naming it.
    let out = spindle(&["merge", "s1", "s2", "--out", "bad"], dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("shard 3/3 is missing"));
    let out = spindle(&["merge", "s1", "s1", "s2", "--out", "bad"], dir);
    assert!(String::from_utf8_lossy(&out.stderr).contains("given twice"));
    assert!(!dir.join("bad").exists());
    // So is a merge into one of its shards, which is left as it was.
    let before = files_of(&dir.join("s1"));
    let out = spindle(&["merge", "s1", "s2", "s3", "--out", "./s1"], dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is one of the shards"));
    assert_eq!(files_of(&dir.join("s1")), before);
}

#[test]
fn map_configs_and_arguments_are_checked() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let cases = [
        ("[map]\nnu0 = [1.2]\n", "map.nu0"),
        (
            "[fixed]\nlength = 4\npressure = 1\n[map]\nnu0 = [0.9]\n",
            "no [fixed]",
        ),
        (
            "[map]\nnu0_range = { from = 0.9, to = 0.5, step = 0.1 }\n",
            "map.nu0_range",
        ),
        ("[map]\nnu0 = [0.9]\ninflate_to = 5\n", "map.inflate_to"),
        ("[map]\n", "map.nu0"),
        (
            "[map]\nnu0_range = { from = 0.5, to = 0.9, step = 1e-300 }\n",
            "at most 1000 branches",
        ),
        ("[solver]\ntolerance = 1e-10\n", "no [map]"),
    ];
    for (text, expected) in cases {
        std::fs::write(dir.join("bad.toml"), text).unwrap();
        let out = spindle(&["map", "bad.toml"], dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {err}");
        assert!(err.contains(expected), "{text}: {err}");
    }
    std::fs::write(dir.join("ok.toml"), SMALL_MAP).unwrap();
    let out = spindle(&["map", "ok.toml", "--shard", "4/3"], dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("K/N"));
    // A [map] is not a solve's.
    let out = spindle(&["solve", "ok.toml"], dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("spindle map"));
    // Shards: disjoint, covering, and empty for a K outside 1..=N.
    let all: Vec<usize> = (1..=3)
        .flat_map(|k| spindle::map::shard(10, k, 3))
        .collect();
    let mut sorted = all.clone();
    sorted.sort();
    assert_eq!((all.len(), sorted), (10, (0..10).collect::<Vec<_>>()));
    assert!(spindle::map::shard(10, 0, 3).is_empty() && spindle::map::shard(10, 4, 3).is_empty());
    // The shipped full map parses.
    let settings = spindle::config::load_map(&root().join("configs/map.toml")).unwrap();
    assert_eq!(settings.nu0.len(), 28);
    assert_eq!(settings.nu0[13], 0.72);
    assert_eq!(*settings.nu0.last().unwrap(), 0.995);
}

#[test]
fn a_pulled_dimple_is_no_tether_and_deflating_arms_are_walked_on_request() {
    // Deflated from nu0 = 0.9, the lobed shapes come under a tensile pole force whose pointed
    // nub sits at the bottom of a dimple (tip inflection radius 0.03 to 0.1): not a tether,
    // since the pole is not the top of its half.
    let mut settings = MapSettings::new(vec![0.9]);
    settings.deflate_by = Some(90.0);
    let result = run_job(Job::Branch(0.9), &settings, &|| false);
    assert_eq!(result.arms.len(), 2);
    let deflate = &result.arms[1];
    assert_eq!(deflate.kind, ArmKind::Deflate);
    assert_eq!(deflate.end.stop, "target", "{:?}", deflate.end);
    let nubs: Vec<_> = deflate
        .points
        .iter()
        .filter(|p| p.shape.observables.force > 1.0 && p.class.tip_radius.is_some_and(|r| r < 0.1))
        .collect();
    assert!(!nubs.is_empty());
    assert!(
        nubs.iter()
            .all(|p| !p.class.tip_descends && !p.class.tether)
    );
    assert!(
        deflate
            .points
            .iter()
            .all(|p| p.class.class != Class::Tether)
    );
    // The dimples' onset, located where c1 at the pole turns concave.
    assert!(deflate.boundaries.iter().any(|b| b.kind
        == BoundaryKind::Crossing(Indicator::PoleCurvature)
        && b.located
        && b.point.class.c1_pole.abs() < 1e-6));
    // No flood of inflections from the noise of dq/dnu: a few turns, each located.
    let inflections: Vec<_> = deflate
        .boundaries
        .iter()
        .filter(|b| {
            matches!(
                b.kind,
                BoundaryKind::TensionInflection | BoundaryKind::PressureInflection
            )
        })
        .collect();
    assert!(
        !inflections.is_empty() && inflections.len() <= 12,
        "{}",
        inflections.len()
    );
    assert!(inflections.iter().all(|b| b.located && b.width < 0.1));
    // The inflating arm's tether: a tip that descends, thinner than 0.1.
    let inflate = &result.arms[0];
    assert_eq!(inflate.end.stop, "tether");
    let last = inflate.points.last().unwrap();
    assert!(
        last.class.tether && last.class.tip_descends,
        "{:?}",
        last.class
    );
}
