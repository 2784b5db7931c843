//! Figures as SVG text (plotters' SVG backend: no system libraries, text left to the viewer):
//! a shape's meridian to scale, a quantity along a branch with its folds and stops, and
//! several shapes side by side.

use crate::observables::Shape;
use plotters::prelude::*;

/// One line of a line plot.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// The points, in order.
    pub points: Vec<(f64, f64)>,
    /// Its colour, by index into [`PALETTE`].
    pub colour: usize,
    /// Line width in pixels (2 unless set).
    pub width: u32,
    /// Drawn dashed.
    pub dashed: bool,
}

impl Series {
    /// A line labelled `label` through `points`, in colour `colour` of [`PALETTE`].
    pub fn new(label: &str, points: Vec<(f64, f64)>, colour: usize) -> Self {
        Self {
            label: label.to_string(),
            points,
            colour,
            width: 2,
            dashed: false,
        }
    }

    /// The same line `width` pixels wide.
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// The same line dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// What a marker stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerKind {
    /// A fold (open circle).
    Fold,
    /// A stop or a labelled point (filled triangle).
    Stop,
    /// A marked point of a class (filled circle, in the colour given).
    Dot(usize),
}

/// A marked point with its label.
#[derive(Clone, Debug)]
pub struct Marker {
    /// The label written beside it.
    pub label: String,
    /// Where.
    pub at: (f64, f64),
    /// How it is drawn.
    pub kind: MarkerKind,
}

/// Line colours, in order.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(0, 0, 0),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The range of `values` with a margin of 5 % (or a unit interval around a single value).
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * (1.0 + lo.abs()) {
        return (lo - 0.5, hi + 0.5);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Turns a plotters error into text (the SVG backend writes to a string; only degenerate
/// ranges fail).
fn text<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// An SVG whose drawing failed: the reason, as text.
fn failed(title: &str, why: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"600\" height=\"80\"><text x=\"10\" y=\"40\">{}: {}</text></svg>\n",
        escape(title),
        escape(why)
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The meridian `(r, z)` of a shape and its mirror image `(-r, z)`, to scale, with the axis
/// dashed and the poles marked.
pub fn shape_svg(shape: &Shape, title: &str) -> String {
    draw_shape(shape, title).unwrap_or_else(|e| failed(title, &e))
}

/// The closed outline of a shape in the `(x, z)` plane: the meridian from the north pole to
/// the south pole, then its mirror image back.
fn outline(shape: &Shape) -> Vec<(f64, f64)> {
    let meridian: Vec<(f64, f64)> = shape.contour.iter().map(|p| (p.r, p.z)).collect();
    outline_of(&meridian, shape.observables.height)
}

/// The closed outline of a meridian `(r, z)` (north pole to south pole, the south pole at
/// `z = 0`, the north pole at `height`) and its mirror image.
pub fn outline_of(meridian: &[(f64, f64)], height: f64) -> Vec<(f64, f64)> {
    let mut points = vec![(0.0, height)];
    points.extend(meridian.iter().copied());
    points.push((0.0, 0.0));
    points.extend(meridian.iter().rev().map(|&(r, z)| (-r, z)));
    points.push((0.0, height));
    points
}

fn draw_shape(shape: &Shape, title: &str) -> Result<String, String> {
    let points = outline(shape);
    let (x0, x1) = padded(points.iter().map(|p| p.0));
    let (z0, z1) = padded(points.iter().map(|p| p.1));
    // Equal scales: the plot area is sized to the shape's aspect.
    let width = 420u32;
    let aspect = ((z1 - z0) / (x1 - x0)).clamp(0.2, 5.0);
    let height = ((width as f64 - 70.0) * aspect + 90.0).round() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(text)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 14))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(x0..x1, z0..z1)
            .map_err(text)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("r")
            .y_desc("z")
            .draw()
            .map_err(text)?;
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, z0), (0.0, z1)],
                6,
                4,
                BLACK.mix(0.5).stroke_width(1),
            ))
            .map_err(text)?;
        chart
            .draw_series(LineSeries::new(points, colour(0).stroke_width(2)))
            .map_err(text)?;
        let h = shape.observables.height;
        for (label, z) in [("N", h), ("S", 0.0)] {
            chart
                .draw_series([Circle::new((0.0, z), 4, colour(1).filled())])
                .map_err(text)?;
            chart
                .draw_series([Text::new(label, (0.0, z), ("sans-serif", 12))])
                .map_err(text)?;
        }
        root.present().map_err(text)?;
    }
    Ok(svg)
}

/// One chart of a figure: lines, markers, a title and axis labels.
#[derive(Clone, Debug)]
pub struct Panel {
    /// The chart's title.
    pub title: String,
    /// The x axis label.
    pub x_label: String,
    /// The y axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// The marked points.
    pub markers: Vec<Marker>,
    /// Shaded ranges of x, each labelled.
    pub bands: Vec<(f64, f64, String)>,
    /// Horizontal dashed lines at these y, each labelled.
    pub levels: Vec<(f64, String)>,
}

/// A line plot of `series` with `markers`, labelled axes and a legend.
pub fn line_svg(
    title: &str,
    (x_label, y_label): (&str, &str),
    series: &[Series],
    markers: &[Marker],
) -> String {
    let panel = Panel {
        title: title.to_string(),
        x_label: x_label.to_string(),
        y_label: y_label.to_string(),
        series: series.to_vec(),
        markers: markers.to_vec(),
        bands: Vec::new(),
        levels: Vec::new(),
    };
    panels_svg(&[panel])
}

/// Line plots side by side.
pub fn panels_svg(panels: &[Panel]) -> String {
    draw_panels(panels).unwrap_or_else(|e| failed("figure", &e))
}

fn draw_panels(panels: &[Panel]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let width = 720 * panels.len().max(1) as u32;
        let root = SVGBackend::with_string(&mut svg, (width, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(text)?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_lines(area, panel)?;
        }
        root.present().map_err(text)?;
    }
    Ok(svg)
}

fn draw_lines(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &Panel,
) -> Result<(), String> {
    let Panel {
        title,
        x_label,
        y_label,
        series,
        markers,
        bands,
        levels,
    } = panel;
    let all = || {
        series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(markers.iter().map(|m| m.at))
    };
    let (x0, x1) = padded(all().map(|p| p.0));
    let (y0, y1) = padded(all().map(|p| p.1));
    {
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(text)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .light_line_style(BLACK.mix(0.05))
            .draw()
            .map_err(text)?;
        for (lo, hi, label) in bands {
            chart
                .draw_series([Rectangle::new(
                    [(lo.max(x0), y0), (hi.min(x1), y1)],
                    BLACK.mix(0.07).filled(),
                )])
                .map_err(text)?;
            chart
                .draw_series([Text::new(
                    format!(" {label}"),
                    (lo.max(x0), y1 - 0.03 * (y1 - y0)),
                    ("sans-serif", 12),
                )])
                .map_err(text)?;
        }
        for (y, label) in levels {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x0, *y), (x1, *y)],
                    6,
                    4,
                    BLACK.mix(0.6).stroke_width(1),
                ))
                .map_err(text)?;
            chart
                .draw_series([Text::new(format!(" {label}"), (x0, *y), ("sans-serif", 12))])
                .map_err(text)?;
        }
        for s in series {
            let c = colour(s.colour);
            let style = c.stroke_width(s.width);
            let points = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite());
            let drawn = if s.dashed {
                chart.draw_series(DashedLineSeries::new(points, 6, 4, style))
            } else {
                chart.draw_series(LineSeries::new(points, style))
            }
            .map_err(text)?;
            if !s.label.is_empty() {
                let width = s.width;
                drawn.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(width))
                });
            }
        }
        for m in markers {
            match m.kind {
                MarkerKind::Fold => chart
                    .draw_series([Circle::new(m.at, 5, BLACK.stroke_width(2))])
                    .map_err(text)?,
                MarkerKind::Stop => chart
                    .draw_series([TriangleMarker::new(m.at, 6, BLACK.filled())])
                    .map_err(text)?,
                MarkerKind::Dot(c) => chart
                    .draw_series([Circle::new(m.at, 4, colour(c).filled())])
                    .map_err(text)?,
            };
            if m.label.is_empty() {
                continue;
            }
            chart
                .draw_series([Text::new(format!(" {}", m.label), m.at, ("sans-serif", 12))])
                .map_err(text)?;
        }
        if series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK.mix(0.3))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(text)?;
        }
    }
    Ok(())
}

/// Several shapes side by side, each to its own scale, labelled.
pub fn shapes_svg(title: &str, shapes: &[(String, &Shape)], columns: usize) -> String {
    let outlines: Vec<(String, Vec<(f64, f64)>)> = shapes
        .iter()
        .map(|(label, shape)| (label.clone(), outline(shape)))
        .collect();
    outlines_svg(title, &outlines, columns)
}

/// Closed outlines `(x, z)` side by side, each to its own scale, labelled.
pub fn outlines_svg(title: &str, outlines: &[(String, Vec<(f64, f64)>)], columns: usize) -> String {
    draw_outlines(title, outlines, columns).unwrap_or_else(|e| failed(title, &e))
}

fn draw_outlines(
    title: &str,
    shapes: &[(String, Vec<(f64, f64)>)],
    columns: usize,
) -> Result<String, String> {
    let columns = columns.max(1);
    let rows = shapes.len().div_ceil(columns).max(1);
    let cell = 220u32;
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (cell * columns as u32, cell * rows as u32 + 30))
                .into_drawing_area();
        root.fill(&WHITE).map_err(text)?;
        let (top, body) = root.split_vertically(30);
        top.draw(&Text::new(title, (10, 8), ("sans-serif", 16)))
            .map_err(text)?;
        let cells = body.split_evenly((rows, columns));
        for ((label, points), area) in shapes.iter().zip(cells.iter()) {
            let points = points.clone();
            // One scale for both axes: the larger extent fills the cell.
            let (x0, x1) = padded(points.iter().map(|p| p.0));
            let (z0, z1) = padded(points.iter().map(|p| p.1));
            let half = 0.5 * (x1 - x0).max(z1 - z0);
            let (xc, zc) = (0.5 * (x0 + x1), 0.5 * (z0 + z1));
            let mut chart = ChartBuilder::on(area)
                .caption(label, ("sans-serif", 13))
                .margin(8)
                .build_cartesian_2d(xc - half..xc + half, zc - half..zc + half)
                .map_err(text)?;
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, zc - half), (0.0, zc + half)],
                    4,
                    3,
                    BLACK.mix(0.4).stroke_width(1),
                ))
                .map_err(text)?;
            chart
                .draw_series(LineSeries::new(points, colour(0).stroke_width(2)))
                .map_err(text)?;
        }
        root.present().map_err(text)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_plot_is_an_svg_with_its_labels() {
        let series = [Series::new(
            "energy",
            vec![(0.0, 1.0), (1.0, 2.0), (2.0, 1.5)],
            0,
        )];
        let markers = [Marker {
            label: "fold".into(),
            at: (1.0, 2.0),
            kind: MarkerKind::Fold,
        }];
        let svg = line_svg("a title", ("x", "y"), &series, &markers);
        assert!(svg.starts_with("<svg"), "{}", &svg[..40.min(svg.len())]);
        for word in ["a title", "energy", "fold"] {
            assert!(svg.contains(word), "{word}");
        }
        // Degenerate data (one point, non-finite values) still gives a figure.
        let odd = [Series::new("", vec![(1.0, f64::NAN), (1.0, 1.0)], 1).dashed()];
        assert!(line_svg("odd", ("x", "y"), &odd, &[]).starts_with("<svg"));
    }
}
