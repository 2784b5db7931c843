//! Reading a contour CSV: a header naming the columns `r`, `z` and optionally `s` (any
//! order, other columns ignored), then one row of numbers per point.

use super::CheckError;

/// The fewest points a contour may have: the local fits ([`super::fit`]) need a window of
/// [`super::fit::WINDOW`] points, and a shape needs several of them.
pub const MIN_POINTS: usize = 12;

/// The columns of a contour as read, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct RawContour {
    /// Arclength, if the file has an `s` column.
    pub s: Option<Vec<f64>>,
    /// Distance from the axis.
    pub r: Vec<f64>,
    /// Height.
    pub z: Vec<f64>,
}

/// Parses the CSV `text`. Errors name the line (1-based) and what is wrong there.
pub fn parse(text: &str) -> Result<RawContour, CheckError> {
    // A byte-order mark (spreadsheets write one) is not part of the header.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(CheckError::Malformed {
            line: 1,
            message: "the file is empty: expected a header naming the columns r and z".into(),
        });
    };
    let names: Vec<String> = header
        .split(',')
        .map(|c| c.trim().trim_matches('"').to_ascii_lowercase())
        .collect();
    let column = |name: &str| names.iter().position(|c| c == name);
    let (Some(ir), Some(iz)) = (column("r"), column("z")) else {
        return Err(CheckError::Malformed {
            line: 1,
            message: format!(
                "the header \"{}\" does not name both columns r and z (a header line such as \"s,r,z\" or \"r,z\" is required)",
                header.trim()
            ),
        });
    };
    let is = column("s");
    let mut raw = RawContour {
        s: is.map(|_| Vec::new()),
        r: Vec::new(),
        z: Vec::new(),
    };
    for (i, line) in lines {
        let number = i + 1;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(CheckError::Malformed {
                line: number,
                message: format!(
                    "{} fields where the header has {}",
                    fields.len(),
                    names.len()
                ),
            });
        }
        let value = |k: usize, name: &str| -> Result<f64, CheckError> {
            let v: f64 = fields[k].parse().map_err(|_| CheckError::Malformed {
                line: number,
                message: format!("{name} = \"{}\" is not a number", fields[k]),
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(CheckError::NotFinite {
                    line: number,
                    column: name.to_string(),
                })
            }
        };
        raw.r.push(value(ir, "r")?);
        raw.z.push(value(iz, "z")?);
        if let (Some(k), Some(s)) = (is, raw.s.as_mut()) {
            s.push(value(k, "s")?);
        }
    }
    if raw.r.len() < MIN_POINTS {
        return Err(CheckError::TooFewPoints {
            count: raw.r.len(),
            min: MIN_POINTS,
        });
    }
    Ok(raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_order_mark_before_the_header_is_ignored() {
        let rows: String = (0..MIN_POINTS).map(|i| format!("{i},1\n")).collect();
        let plain = format!("r,z\n{rows}");
        let marked = format!("\u{feff}{plain}");
        let plain = plain.as_str();
        assert_eq!(parse(&marked).unwrap(), parse(plain).unwrap());
    }

    fn rows(n: usize) -> String {
        (0..n)
            .map(|k| format!("{},{},7\n", k as f64, 0.5 * k as f64))
            .collect()
    }

    #[test]
    fn columns_are_found_by_name_and_others_ignored() {
        let text = format!("z , R,extra\n{}", rows(12));
        let raw = parse(&text).expect("valid");
        assert_eq!(raw.s, None);
        assert_eq!(raw.r[3], 1.5);
        assert_eq!(raw.z[3], 3.0);
    }

    #[test]
    fn each_malformation_is_its_own_error() {
        assert!(matches!(
            parse(""),
            Err(CheckError::Malformed { line: 1, .. })
        ));
        let no_z = format!("r,y,w\n{}", rows(12));
        assert!(matches!(
            parse(&no_z),
            Err(CheckError::Malformed { line: 1, .. })
        ));
        let short = format!("r,z,w\n{}", rows(5));
        assert!(matches!(
            parse(&short),
            Err(CheckError::TooFewPoints { count: 5, .. })
        ));
        let nan = format!("r,z,w\n{}nan,1,2\n", rows(12));
        assert!(matches!(
            parse(&nan),
            Err(CheckError::NotFinite { line: 14, .. })
        ));
        let word = format!("r,z,w\n{}a,1,2\n", rows(12));
        assert!(matches!(
            parse(&word),
            Err(CheckError::Malformed { line: 14, .. })
        ));
        let ragged = format!("r,z,w\n{}1,2\n", rows(12));
        assert!(matches!(
            parse(&ragged),
            Err(CheckError::Malformed { line: 14, .. })
        ));
    }
}
