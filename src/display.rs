//! How numbers and pieces of input appear in messages: [`show`] writes a number as a person
//! would (`1e-20`, not twenty zeros; `0`, not `-0`), and [`excerpt`] shortens a quoted piece
//! of input so that a message stays a line even when the input is megabytes.

/// The most characters of input a message quotes.
pub const EXCERPT_CHARS: usize = 48;

/// `x` for a message: plain decimals between `1e-4` and `1e7`, else the shortest exponent
/// form, and zero without its sign.
pub fn show(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else if !x.is_finite() || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `text` cut to [`EXCERPT_CHARS`] characters, with `...` and the full length when cut.
pub fn excerpt(text: &str) -> String {
    let n = text.chars().count();
    if n <= EXCERPT_CHARS {
        text.to_string()
    } else {
        let head: String = text.chars().take(EXCERPT_CHARS).collect();
        format!("{head}... ({n} characters)")
    }
}

/// `message` with every quoted piece (between backticks or double quotes) cut by
/// [`excerpt`], and the whole cut to a few lines.
pub fn shorten_quotes(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(1024));
    let mut rest = message;
    while let Some(open) = rest.find(['`', '"']) {
        let quote = rest[open..].chars().next().expect("found");
        out.push_str(&rest[..=open]);
        let after = &rest[open + 1..];
        match after.find(quote) {
            Some(close) => {
                out.push_str(&excerpt(&after[..close]));
                out.push(quote);
                rest = &after[close + 1..];
            }
            None => {
                out.push_str(&excerpt(after));
                rest = "";
            }
        }
    }
    out.push_str(rest);
    const MAX: usize = 600;
    if out.chars().count() > MAX {
        let cut: String = out.chars().take(MAX).collect();
        format!("{cut}...")
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_written() {
        assert_eq!(show(1e-20), "1e-20");
        assert_eq!(show(-0.0), "0");
        assert_eq!(show(0.9), "0.9");
        assert_eq!(show(1e308), "1e308");
        assert_eq!(show(-2614.0), "-2614");
        assert_eq!(show(12345678.0), "1.2345678e7");
    }

    #[test]
    fn long_quotes_are_cut() {
        let key = "k".repeat(100_000);
        let m = shorten_quotes(&format!("unknown field `{key}`, expected one of `a`, `b`"));
        assert!(m.len() < 200, "{m}");
        assert!(
            m.contains("(100000 characters)") && m.ends_with("`a`, `b`"),
            "{m}"
        );
        assert_eq!(shorten_quotes("plain \"ok\""), "plain \"ok\"");
        assert!(shorten_quotes(&format!("open `{key}")).len() < 100);
    }
}
