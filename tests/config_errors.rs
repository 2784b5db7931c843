//! Every way a config can be wrong gets an error naming the field (and line) and the fix.

use spindle::config::{ConfigError, parse};

/// Parses `text` and returns the error's display text, insisting on an error.
fn error(text: &str) -> (String, Option<(usize, String)>) {
    match parse(text, "case.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => {
            let located = match &e {
                ConfigError::Invalid { line, field, .. } => Some((*line, field.clone())),
                _ => None,
            };
            (e.to_string(), located)
        }
    }
}

const OK_FIXED: &str = "[fixed]\nreduced_volume = 0.9\nforce = 0\n";

#[test]
fn syntax_and_unknown_keys() {
    for (text, needle) in [
        ("[fixed\nforce = 0\n", "case.toml:1:"),
        ("[fixd]\nforce = 0\n", "fixd"),
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 0\nvolume = 1\n",
            "volume",
        ),
        ("[solver]\ntolerence = 1e-10\n", "tolerence"),
        (
            "[fixed]\nreduced_volume = \"0.9\"\nforce = 0\n",
            "case.toml:2:18:",
        ),
        ("[solver]\nsegments = 2.5\n", "segments"),
    ] {
        let (message, _) = error(text);
        assert!(message.contains(needle), "{needle} not in: {message}");
    }
}

#[test]
fn fixed_quantities() {
    let cases = [
        ("[fixed]\n", 1, "fixed", "exactly two"),
        ("", 1, "fixed", "exactly two"),
        ("[fixed]\nforce = 0\n", 1, "fixed", "exactly two"),
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 0\nheight = 3\n",
            1,
            "fixed",
            "3 quantities",
        ),
        (
            "[fixed]\nreduced_volume = 0\nforce = 0\n",
            2,
            "fixed.reduced_volume",
            "(0, 1]",
        ),
        (
            "[fixed]\nforce = 0\nreduced_volume = -0.5\n",
            3,
            "fixed.reduced_volume",
            "(0, 1]",
        ),
        (
            "[fixed]\nreduced_volume = 1.01\nforce = 0\n",
            2,
            "fixed.reduced_volume",
            "(0, 1]",
        ),
        (
            "[fixed]\nreduced_volume = nan\nforce = 0\n",
            2,
            "fixed.reduced_volume",
            "finite",
        ),
        (
            "[fixed]\nreduced_volume = 0.9\nforce = inf\n",
            3,
            "fixed.force",
            "finite",
        ),
        (
            "[fixed]\nlength = -3\npressure = 1\n",
            2,
            "fixed.length",
            "positive",
        ),
        (
            "[fixed]\nreduced_volume = 0.9\nheight = 0\n",
            3,
            "fixed.height",
            "positive",
        ),
        (
            "[fixed]\nreduced_volume = 1\nforce = 0\n",
            2,
            "fixed",
            "degenerate",
        ),
        (
            "[fixed]\nreduced_volume = 1\nlength = 3.5\n",
            2,
            "fixed",
            "only the unit sphere",
        ),
        (
            "[fixed]\nreduced_volume = 1\nforce = 2\n",
            2,
            "fixed",
            "only the unit sphere",
        ),
    ];
    for (text, line, field, needle) in cases {
        let (message, located) = error(text);
        assert_eq!(located, Some((line, field.to_string())), "{message}");
        assert!(message.contains(needle), "{needle} not in: {message}");
    }
}

#[test]
fn shape_guess_and_solver() {
    let cases = [
        (
            "[shape]\nsymmetry = \"up\"\n",
            "shape.symmetry",
            "\"mirror\" or \"none\"",
        ),
        (
            "[guess]\nprofile = \"cube\"\n",
            "guess.profile",
            "\"spheroid\"",
        ),
        (
            "[guess]\nprofile = \"previous\"\n",
            "guess.profile",
            "guess.from",
        ),
        (
            "[guess]\nfrom = \"no/such/dir\"\n",
            "guess.from",
            "summary.json",
        ),
        (
            "[guess]\npole_slope_south = 1\n",
            "guess.pole_slope_south",
            "symmetry = \"none\"",
        ),
        ("[guess]\nlength = -1\n", "guess.length", "positive"),
        (
            "[solver]\ntolerance = 0\n",
            "solver.tolerance",
            "[1e-13, 1e-3]",
        ),
        (
            "[solver]\ntolerance = 0.1\n",
            "solver.tolerance",
            "[1e-13, 1e-3]",
        ),
        ("[solver]\nsegments = 0\n", "solver.segments", "1..=128"),
        (
            "[solver]\nmax_iterations = 0\n",
            "solver.max_iterations",
            "1..=10000",
        ),
        ("[solver]\nseries_order = 4\n", "solver.series_order", "odd"),
        (
            "[solver]\nseries_order = 9\n",
            "solver.series_order",
            "1, 3, 5",
        ),
        (
            "[solver]\nseries_order = 1\n",
            "solver.series_order",
            "pole_offset",
        ),
        (
            "[solver]\npole_offset = 0.5\n",
            "solver.pole_offset",
            "at most 0.0442",
        ),
        (
            "[solver]\nintegrator_tolerance = 1e-15\n",
            "solver.integrator_tolerance",
            "below 1e-14",
        ),
        (
            "[solver]\ntolerance = 1e-10\nintegrator_tolerance = 1e-9\n",
            "solver.integrator_tolerance",
            "at most the tolerance",
        ),
        (
            "[solver]\nintegrator_tolerance = 0.0\n",
            "solver.integrator_tolerance",
            "a tenth of solver.tolerance",
        ),
    ];
    for (tail, field, needle) in cases {
        let text = format!("{OK_FIXED}{tail}");
        let (message, located) = error(&text);
        let (line, got) = located.unwrap_or_else(|| panic!("not located: {message}"));
        assert_eq!(got, field, "{message}");
        assert!(line >= 4, "{message}");
        assert!(message.contains(needle), "{needle} not in: {message}");
    }
}

#[test]
fn a_valid_config_with_every_section_parses() {
    let run = parse(
        "[membrane]\nspontaneous_curvature = 0.5\n[fixed]\nheight = 3\nreduced_volume = 0.8\n[shape]\nsymmetry = \"none\"\n[guess]\npole_slope = 1\npole_slope_south = 2\neta = 1\ntension = 2\npressure = 3\nlength = 4\nprofile = \"shooting\"\n[solver]\ntolerance = 1e-9\nsegments = 6\nmax_iterations = 20\nseries_order = 5\npole_offset = 0.01\nintegrator_tolerance = 1e-11\n",
        "full.toml",
    )
    .unwrap();
    assert_eq!(run.solver.segments, Some(6));
    assert_eq!(run.solver.integrator().rtol, 1e-11);
    assert_eq!(run.guess.pole_slope_south, Some(2.0));
    assert_eq!(run.scene.c0, 0.5);
}

#[test]
fn offsets_and_lengths_that_cannot_work() {
    for (text, field, needle) in [
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 0\n[solver]\nsegments = 8\npole_offset = 0.1\n",
            "solver.pole_offset",
            "fewer segments",
        ),
        (
            "[fixed]\nlength = 2.5\npressure = 1\n",
            "fixed.length",
            "2 sqrt 2",
        ),
        (
            "[fixed]\nlength = 3.6\nheight = 3.6\n",
            "fixed",
            "lower height or raise length",
        ),
        (
            "[fixed]\nreduced_volume = 1\ntension = 2\n",
            "fixed",
            "pressure = -4",
        ),
    ] {
        let (message, located) = error(text);
        assert_eq!(
            located.map(|(_, f)| f),
            Some(field.to_string()),
            "{message}"
        );
        assert!(message.contains(needle), "{message}");
    }
}

#[test]
fn a_quantity_given_twice_is_refused_by_the_library() {
    use spindle::scene::{Quantity, Scene, SceneError, Symmetry};
    let e = Scene::new(
        &[(Quantity::Force, 0.0), (Quantity::Force, 1.0)],
        0.0,
        Symmetry::Mirror,
    )
    .unwrap_err();
    assert_eq!(e, SceneError::Duplicate(Quantity::Force));
}

#[test]
fn guesses_that_would_be_ignored_or_cannot_be_right() {
    for (text, line, field, needle) in [
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 0\n[guess]\neta = 3\n",
            5,
            "guess.eta",
            "fixed.force = 0 already fixes it",
        ),
        (
            "[fixed]\nreduced_volume = 0.9\ntension = 3\n[guess]\ntension = 100\n",
            5,
            "guess.tension",
            "remove guess.tension",
        ),
        (
            "[fixed]\nlength = 3.6\npressure = 1\n[guess]\npressure = 2\n",
            5,
            "guess.pressure",
            "fixed.pressure",
        ),
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 0\n[guess]\nlength = 2.0\n",
            5,
            "guess.length",
            "2 sqrt 2",
        ),
    ] {
        let (message, located) = error(text);
        assert_eq!(located, Some((line, field.to_string())), "{message}");
        assert!(message.contains(needle), "{message}");
    }
}

#[test]
fn type_errors_name_the_line_and_say_how_to_write_numbers() {
    let (message, _) = error("[fixed]\nreduced_volume = \"0.9\"\nforce = 0\n");
    assert!(message.starts_with("case.toml:2:"), "{message}");
    assert!(message.contains("without quotes"), "{message}");
    let (message, _) = error("[fixed]\nreduced_volume = 0.9\n");
    assert!(message.contains("1 quantity ("), "{message}");
}
