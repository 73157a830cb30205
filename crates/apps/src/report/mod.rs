//! Small, dependency-free writers for the studies' outputs: numeric tables as CSV or OpenSim
//! `.sto`, SVG line plots, SVG orthographic projections of 3-D polylines, PNG rasters of the
//! same line plots, and HTML report sections that `sinew reproduce` joins into `index.html`.
//!
//! Everything renders to a `String` (or bytes) first, so tests can inspect it; the `write_*`
//! helpers put it in a file and name the file in their errors. Non-finite samples are never
//! written as `NaN` into SVG coordinates: a polyline is split at them.
//!
//! ```
//! use apps::report::{LinePlot, Series, Table};
//! let table = Table::new(vec!["t".into(), "x".into()], vec![vec![0.0, 1.0], vec![0.1, 2.0]])?;
//! assert!(table.to_csv().starts_with("t,x\n0,1\n"));
//! let mut plot = LinePlot::new("x(t)", "t (s)", "x (m)");
//! plot.series.push(Series::line("x", vec![0.0, 0.1], vec![1.0, 2.0]));
//! assert!(plot.to_svg().contains("<svg"));
//! # Ok::<(), apps::report::ReportError>(())
//! ```

mod png;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use png::encode_rgb_png;

/// Errors of the report writers.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be written.
    #[error("cannot write `{path}`: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        message: String,
    },
    /// An output would replace one of the tool's input files (nothing written).
    #[error("`{path}`: refusing to overwrite an input file (nothing written)")]
    OverwriteInput {
        /// The file.
        path: PathBuf,
    },
    /// A table value is NaN or infinite (it would reach an output file).
    #[error(
        "table column `{column}` at {first_column} = {first_value} (row {row}): {value} is not finite"
    )]
    NonFinite {
        /// The column.
        column: String,
        /// The name of the first column (time or the sweep variable).
        first_column: String,
        /// That row's value in the first column.
        first_value: f64,
        /// Row index.
        row: usize,
        /// The value.
        value: f64,
    },
    /// A CSV file about to be written has a NaN or infinite field.
    #[error("`{path}` line {line}, column `{column}`: `{field}` is not finite (nothing written)")]
    NonFiniteField {
        /// The file.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// The column's header name.
        column: String,
        /// The field text.
        field: String,
    },
    /// A table row has the wrong number of values.
    #[error("table row {row} has {got} values, expected {expected} (one per column)")]
    RowLength {
        /// Row index.
        row: usize,
        /// Values in it.
        got: usize,
        /// Number of columns.
        expected: usize,
    },
}

/// Writes `contents` to `path` atomically (a temporary file in the same directory, renamed
/// over `path` when complete), creating parent directories.
///
/// A `.csv` file is refused if a field is NaN or infinite, so no hand-formatted table can
/// carry one into an output.
///
/// # Errors
/// [`ReportError::Io`] naming the file; [`ReportError::NonFiniteField`] naming the file, line
/// and column.
pub fn write_file(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), ReportError> {
    write_file_protecting(path, contents, &[])
}

/// As [`write_file`], also refusing to replace any of `inputs` (the files the tool read).
///
/// # Errors
/// As [`write_file`], and [`ReportError::OverwriteInput`] when `path` is one of `inputs`.
pub fn write_file_protecting(
    path: &Path,
    contents: impl AsRef<[u8]>,
    inputs: &[&Path],
) -> Result<(), ReportError> {
    use musculoskeletal::motion::{self, MotionError};
    let bytes = contents.as_ref();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        check_csv_finite(path, bytes)?;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(|e| ReportError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    motion::refuse_overwriting_input(path, inputs.iter().copied())
        .and_then(|()| motion::write_atomic(path, bytes))
        .map_err(|e| match e {
            MotionError::OverwriteInput { path } => ReportError::OverwriteInput { path },
            MotionError::Io { source, .. } => ReportError::Io {
                path: path.to_path_buf(),
                message: source.to_string(),
            },
            other => ReportError::Io {
                path: path.to_path_buf(),
                message: other.to_string(),
            },
        })
}

/// Refuses a CSV text whose fields include `NaN` or an infinity (as Rust formats them).
fn check_csv_finite(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let text = String::from_utf8_lossy(bytes);
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .map(|h| h.split(',').collect())
        .unwrap_or_default();
    for (i, line) in lines.enumerate() {
        for (j, field) in line.split(',').enumerate() {
            let f = field.trim().trim_start_matches(['+', '-']);
            if f.eq_ignore_ascii_case("nan") || f.eq_ignore_ascii_case("inf") {
                return Err(ReportError::NonFiniteField {
                    path: path.to_path_buf(),
                    line: i + 2,
                    column: header
                        .get(j)
                        .map_or_else(|| format!("#{}", j + 1), |h| (*h).to_string()),
                    field: field.to_string(),
                });
            }
        }
    }
    Ok(())
}

/// A numeric table: named columns, rows of values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, each with one value per column.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// A table, checked for row lengths and finite values (no NaN reaches an output file).
    ///
    /// # Errors
    /// [`ReportError::RowLength`] for a row of the wrong length; [`ReportError::NonFinite`]
    /// naming the column and the row's first value (its time) for a NaN or infinity.
    pub fn new(columns: Vec<String>, rows: Vec<Vec<f64>>) -> Result<Self, ReportError> {
        for (i, r) in rows.iter().enumerate() {
            if r.len() != columns.len() {
                return Err(ReportError::RowLength {
                    row: i,
                    got: r.len(),
                    expected: columns.len(),
                });
            }
            if let Some(j) = r.iter().position(|v| !v.is_finite()) {
                return Err(ReportError::NonFinite {
                    column: columns[j].clone(),
                    first_column: columns[0].clone(),
                    first_value: r[0],
                    row: i,
                    value: r[j],
                });
            }
        }
        Ok(Self { columns, rows })
    }

    /// The values of the column named `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// Comma-separated values with a header line; numbers in Rust's shortest round-trip
    /// form ([`Table::new`] refuses NaN and infinities).
    pub fn to_csv(&self) -> String {
        let mut s = self.columns.join(",");
        s.push('\n');
        for r in &self.rows {
            for (i, v) in r.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                let _ = write!(s, "{v}");
            }
            s.push('\n');
        }
        s
    }

    /// OpenSim storage (`.sto`, version 1, tab-separated) named `name`; `in_degrees` sets
    /// the header flag (the values are written as given).
    pub fn to_sto(&self, name: &str, in_degrees: bool) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "{name}");
        let _ = writeln!(s, "version=1");
        let _ = writeln!(s, "nRows={}", self.rows.len());
        let _ = writeln!(s, "nColumns={}", self.columns.len());
        let _ = writeln!(s, "inDegrees={}", if in_degrees { "yes" } else { "no" });
        let _ = writeln!(s, "endheader");
        s.push_str(&self.columns.join("\t"));
        s.push('\n');
        for r in &self.rows {
            for (i, v) in r.iter().enumerate() {
                if i > 0 {
                    s.push('\t');
                }
                let _ = write!(s, "{v:.12e}");
            }
            s.push('\n');
        }
        s
    }

    /// An HTML `<table>` with values printed by `format` (e.g. `|v| format!("{v:.3}")`).
    pub fn to_html(&self, format: impl Fn(f64) -> String) -> String {
        let mut s = String::from("<table>\n<tr>");
        for c in &self.columns {
            let _ = write!(s, "<th>{}</th>", escape(c));
        }
        s.push_str("</tr>\n");
        for r in &self.rows {
            s.push_str("<tr>");
            for v in r {
                let _ = write!(s, "<td>{}</td>", escape(&format(*v)));
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</table>\n");
        s
    }
}

/// HTML-escapes text.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A text table (string cells) for comparison tables in HTML.
pub fn html_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table>\n<tr>");
    for c in header {
        let _ = write!(s, "<th>{}</th>", escape(c));
    }
    s.push_str("</tr>\n");
    for r in rows {
        s.push_str("<tr>");
        for v in r {
            let _ = write!(s, "<td>{}</td>", escape(v));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</table>\n");
    s
}

/// Line style of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stroke {
    /// Solid line.
    Solid,
    /// Dashed line (e.g. a peer program's result).
    Dashed,
    /// Markers only.
    Markers,
}

/// One curve of a [`LinePlot`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Stroke.
    pub stroke: Stroke,
    /// Colour index into the palette (`None`: the series index).
    pub colour: Option<usize>,
}

impl Series {
    /// A solid line.
    pub fn line(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            stroke: Stroke::Solid,
            colour: None,
        }
    }

    /// The same series with another stroke.
    #[must_use]
    pub fn with_stroke(mut self, stroke: Stroke) -> Self {
        self.stroke = stroke;
        self
    }

    /// The same series with a palette colour.
    #[must_use]
    pub fn with_colour(mut self, colour: usize) -> Self {
        self.colour = Some(colour);
        self
    }
}

/// Colour palette (Tableau 10).
pub const PALETTE: [&str; 10] = [
    "#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
    "#9c755f", "#bab0ac",
];

/// Palette colour as RGB.
fn palette_rgb(i: usize) -> [u8; 3] {
    let h = PALETTE[i % PALETTE.len()];
    let p = |k: usize| u8::from_str_radix(&h[k..k + 2], 16).unwrap_or(0);
    [p(1), p(3), p(5)]
}

/// A 2-D line plot with axes, ticks, labels and a legend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinePlot {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Size in pixels (width, height).
    pub size: (u32, u32),
}

/// "Nice" tick values covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|k| k as f64 * step).collect()
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_owned()
    }
}

/// Data bounds of finite points, padded; (x0, x1, y0, y1).
fn bounds<'a>(points: impl Iterator<Item = (&'a f64, &'a f64)>) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
    }
    if !x0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 <= 0.0 {
        x0 -= 0.5;
        x1 += 0.5;
    }
    let pad = 0.05 * (y1 - y0).max(1e-12 * y1.abs().max(1e-300));
    if y1 - y0 <= 0.0 {
        (
            x0,
            x1,
            y0 - y0.abs().max(1.0) * 0.05,
            y1 + y1.abs().max(1.0) * 0.05,
        )
    } else {
        (x0, x1, y0 - pad, y1 + pad)
    }
}

impl LinePlot {
    /// An empty plot of 640 × 400 px.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            size: (640, 400),
        }
    }

    fn frame(&self) -> (f64, f64, f64, f64, f64, f64, f64, f64) {
        let (w, h) = (f64::from(self.size.0), f64::from(self.size.1));
        let (x0, x1, y0, y1) = bounds(self.series.iter().flat_map(|s| s.x.iter().zip(&s.y)));
        // plot area
        let (l, r, t, b) = (70.0, w - 150.0, 30.0, h - 50.0);
        (x0, x1, y0, y1, l, r, t, b)
    }

    /// The plot as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        let (w, h) = self.size;
        let (x0, x1, y0, y1, l, r, t, b) = self.frame();
        let sx = |x: f64| l + (x - x0) / (x1 - x0) * (r - l);
        let sy = |y: f64| b - (y - y0) / (y1 - y0) * (b - t);
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="18" text-anchor="middle" font-size="13">{}</text>"#,
            (l + r) / 2.0,
            escape(&self.title)
        );
        for tx in ticks(x0, x1) {
            let xp = sx(tx);
            let _ = writeln!(
                s,
                r##"<line x1="{xp:.1}" y1="{t:.1}" x2="{xp:.1}" y2="{b:.1}" stroke="#e5e5e5"/><text x="{xp:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                b + 14.0,
                fmt_tick(tx)
            );
        }
        for ty in ticks(y0, y1) {
            let yp = sy(ty);
            let _ = writeln!(
                s,
                r##"<line x1="{l:.1}" y1="{yp:.1}" x2="{r:.1}" y2="{yp:.1}" stroke="#e5e5e5"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                l - 4.0,
                yp + 4.0,
                fmt_tick(ty)
            );
        }
        let _ = writeln!(
            s,
            r##"<rect x="{l}" y="{t}" width="{}" height="{}" fill="none" stroke="#333"/>"##,
            r - l,
            b - t
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (l + r) / 2.0,
            f64::from(h) - 12.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="16" y="{}" text-anchor="middle" transform="rotate(-90 16 {})">{}</text>"#,
            (t + b) / 2.0,
            (t + b) / 2.0,
            escape(&self.y_label)
        );
        for (k, se) in self.series.iter().enumerate() {
            let colour = PALETTE[se.colour.unwrap_or(k) % PALETTE.len()];
            let dash = if se.stroke == Stroke::Dashed {
                r#" stroke-dasharray="5,3""#
            } else {
                ""
            };
            if se.stroke == Stroke::Markers {
                for (x, y) in se.x.iter().zip(&se.y) {
                    if x.is_finite() && y.is_finite() {
                        let _ = writeln!(
                            s,
                            r#"<circle cx="{:.2}" cy="{:.2}" r="2.5" fill="{colour}"/>"#,
                            sx(*x),
                            sy(*y)
                        );
                    }
                }
            } else {
                let mut pts = String::new();
                let flush = |pts: &mut String, s: &mut String| {
                    if !pts.is_empty() {
                        let _ = writeln!(
                            s,
                            r#"<polyline fill="none" stroke="{colour}" stroke-width="1.5"{dash} points="{pts}"/>"#
                        );
                        pts.clear();
                    }
                };
                for (x, y) in se.x.iter().zip(&se.y) {
                    if x.is_finite() && y.is_finite() {
                        let _ = write!(pts, "{:.2},{:.2} ", sx(*x), sy(*y));
                    } else {
                        flush(&mut pts, &mut s);
                    }
                }
                flush(&mut pts, &mut s);
            }
            let ly = t + 14.0 * k as f64 + 6.0;
            let _ = writeln!(
                s,
                r#"<line x1="{:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{colour}" stroke-width="2"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
                r + 10.0,
                r + 30.0,
                r + 35.0,
                ly + 4.0,
                escape(&se.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }

    /// The plot rasterised (axes, grid, curves; no text) as an RGB PNG: a preview for
    /// viewers without SVG. Dashed and marker series are drawn as thin solid lines.
    pub fn to_png(&self) -> Vec<u8> {
        let (w, h) = (self.size.0 as usize, self.size.1 as usize);
        let mut img = vec![255u8; w * h * 3];
        let (x0, x1, y0, y1, l, r, t, b) = self.frame();
        let sx = |x: f64| l + (x - x0) / (x1 - x0) * (r - l);
        let sy = |y: f64| b - (y - y0) / (y1 - y0) * (b - t);
        let put = |img: &mut [u8], x: f64, y: f64, c: [u8; 3]| {
            let (xi, yi) = (x.round(), y.round());
            if xi >= 0.0 && yi >= 0.0 && (xi as usize) < w && (yi as usize) < h {
                let i = (yi as usize * w + xi as usize) * 3;
                img[i..i + 3].copy_from_slice(&c);
            }
        };
        let line = |img: &mut [u8], a: (f64, f64), bb: (f64, f64), c: [u8; 3]| {
            let n = ((bb.0 - a.0).abs().max((bb.1 - a.1).abs()).ceil() as usize).clamp(1, 10_000);
            for k in 0..=n {
                let f = k as f64 / n as f64;
                put(img, a.0 + (bb.0 - a.0) * f, a.1 + (bb.1 - a.1) * f, c);
            }
        };
        let grid = [229, 229, 229];
        for tx in ticks(x0, x1) {
            line(&mut img, (sx(tx), t), (sx(tx), b), grid);
        }
        for ty in ticks(y0, y1) {
            line(&mut img, (l, sy(ty)), (r, sy(ty)), grid);
        }
        let dark = [51, 51, 51];
        for (a, bb) in [
            ((l, t), (r, t)),
            ((r, t), (r, b)),
            ((r, b), (l, b)),
            ((l, b), (l, t)),
        ] {
            line(&mut img, a, bb, dark);
        }
        for (k, se) in self.series.iter().enumerate() {
            let c = palette_rgb(se.colour.unwrap_or(k));
            let mut prev: Option<(f64, f64)> = None;
            for (x, y) in se.x.iter().zip(&se.y) {
                if x.is_finite() && y.is_finite() {
                    let p = (sx(*x), sy(*y));
                    if let Some(q) = prev {
                        line(&mut img, q, p, c);
                        line(&mut img, (q.0, q.1 + 1.0), (p.0, p.1 + 1.0), c);
                    }
                    prev = Some(p);
                } else {
                    prev = None;
                }
            }
            let ly = t + 14.0 * k as f64 + 6.0;
            line(&mut img, (r + 10.0, ly), (r + 30.0, ly), c);
        }
        encode_rgb_png(self.size.0, self.size.1, &img)
    }

    /// Writes `<dir>/<stem>.svg` and `<dir>/<stem>.png`; returns the SVG file name.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn write(&self, dir: &Path, stem: &str) -> Result<String, ReportError> {
        let svg = format!("{stem}.svg");
        write_file(&dir.join(&svg), self.to_svg())?;
        write_file(&dir.join(format!("{stem}.png")), self.to_png())?;
        Ok(svg)
    }
}

/// A named 3-D polyline (e.g. a muscle path), in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Polyline3 {
    /// Legend entry.
    pub name: String,
    /// Points.
    pub points: Vec<[f64; 3]>,
    /// Palette index.
    pub colour: usize,
}

/// Orthographic views of 3-D polylines around a sphere (e.g. muscle paths over the globe):
/// one panel per view, each a projection onto two world axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Projection3 {
    /// Title.
    pub title: String,
    /// Polylines.
    pub polylines: Vec<Polyline3>,
    /// Circle drawn in every panel (centre, radius), e.g. the globe outline.
    pub sphere: Option<([f64; 3], f64)>,
    /// Views: (panel title, horizontal axis index, sign, vertical axis index, sign).
    pub views: Vec<(String, usize, f64, usize, f64)>,
    /// Panel size (px).
    pub panel: u32,
}

impl Projection3 {
    /// Front (y up, z right… as given), top and side views of the polylines.
    pub fn new(title: impl Into<String>, views: Vec<(String, usize, f64, usize, f64)>) -> Self {
        Self {
            title: title.into(),
            polylines: Vec::new(),
            sphere: None,
            views,
            panel: 300,
        }
    }

    /// The views side by side as an SVG document (common scale in all panels).
    pub fn to_svg(&self) -> String {
        let p = f64::from(self.panel);
        let nv = self.views.len().max(1);
        let legend = 110.0;
        let (w, h) = (p * nv as f64 + legend, p + 40.0);
        let mut ext: f64 = self.sphere.map_or(0.0, |(c, r)| {
            r + c.iter().fold(0.0_f64, |a, v| a.max(v.abs()))
        });
        for pl in &self.polylines {
            for q in &pl.points {
                for v in q {
                    if v.is_finite() {
                        ext = ext.max(v.abs());
                    }
                }
            }
        }
        let ext = if ext > 0.0 { ext * 1.05 } else { 1.0 };
        let scale = (p / 2.0 - 10.0) / ext;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(
            s,
            r#"<rect width="{w}" height="{h}" fill="white"/><text x="{}" y="16" text-anchor="middle" font-size="13">{}</text>"#,
            w / 2.0,
            escape(&self.title)
        );
        for (k, (name, ha, hs, va, vs)) in self.views.iter().enumerate() {
            let cx = p * k as f64 + p / 2.0;
            let cy = 30.0 + p / 2.0;
            let _ = writeln!(
                s,
                r##"<rect x="{:.1}" y="30" width="{p}" height="{p}" fill="none" stroke="#ccc"/><text x="{cx:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                p * k as f64,
                30.0 + p + 8.0,
                escape(name)
            );
            let proj = |q: &[f64; 3]| (cx + hs * q[*ha] * scale, cy - vs * q[*va] * scale);
            if let Some((c, r)) = self.sphere {
                let (x, y) = proj(&c);
                let _ = writeln!(
                    s,
                    r##"<circle cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="#f4f4f4" stroke="#999"/>"##,
                    r * scale
                );
            }
            for pl in &self.polylines {
                let pts: String = pl
                    .points
                    .iter()
                    .filter(|q| q.iter().all(|v| v.is_finite()))
                    .map(|q| {
                        let (x, y) = proj(q);
                        format!("{x:.2},{y:.2} ")
                    })
                    .collect();
                let _ = writeln!(
                    s,
                    r#"<polyline fill="none" stroke="{}" stroke-width="1.5" points="{pts}"/>"#,
                    PALETTE[pl.colour % PALETTE.len()]
                );
            }
        }
        let mut names: Vec<(&str, usize)> = Vec::new();
        for pl in &self.polylines {
            if !names.iter().any(|(n, _)| *n == pl.name) {
                names.push((&pl.name, pl.colour));
            }
        }
        for (k, (n, c)) in names.iter().enumerate() {
            let y = 40.0 + 14.0 * k as f64;
            let x = p * nv as f64 + 10.0;
            let _ = writeln!(
                s,
                r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" stroke="{}" stroke-width="2"/><text x="{}" y="{}">{}</text>"#,
                x + 20.0,
                PALETTE[c % PALETTE.len()],
                x + 25.0,
                y + 4.0,
                escape(n)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

/// A section of the HTML report: a heading, then blocks of HTML in order.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HtmlSection {
    /// Anchor id.
    pub id: String,
    /// Heading.
    pub title: String,
    /// HTML blocks (paragraphs, tables, figures).
    pub blocks: Vec<String>,
}

impl HtmlSection {
    /// An empty section.
    pub fn new(id: impl Into<String>, title: impl Into<String>) -> Self {
        Self {
            id: id.into(),
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    /// Adds a paragraph of plain text (escaped).
    pub fn paragraph(&mut self, text: &str) {
        self.blocks.push(format!("<p>{}</p>\n", escape(text)));
    }

    /// Adds a sub-heading.
    pub fn heading(&mut self, text: &str) {
        self.blocks.push(format!("<h3>{}</h3>\n", escape(text)));
    }

    /// Adds raw HTML (e.g. a table from [`Table::to_html`] or [`html_table`]).
    pub fn raw(&mut self, html: String) {
        self.blocks.push(html);
    }

    /// Adds a figure referring to `src` (relative to the report's directory).
    pub fn figure(&mut self, src: &str, caption: &str) {
        self.blocks.push(format!(
            "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
            escape(src),
            escape(caption),
            escape(caption)
        ));
    }

    /// The section as an HTML fragment (`<section id=…>`).
    pub fn to_html(&self) -> String {
        let mut s = format!(
            "<section id=\"{}\">\n<h2>{}</h2>\n",
            escape(&self.id),
            escape(&self.title)
        );
        for b in &self.blocks {
            s.push_str(b);
        }
        s.push_str("</section>\n");
        s
    }

    /// The same section with every figure and link path prefixed by `prefix` (to embed a
    /// study's section, written relative to its own directory, in a parent index).
    pub fn with_prefix(&self, prefix: &str) -> Self {
        let mut out = self.clone();
        for b in &mut out.blocks {
            *b = b
                .replace("src=\"", &format!("src=\"{prefix}"))
                .replace("href=\"", &format!("href=\"{prefix}"));
        }
        out
    }
}

/// A complete HTML page from sections (minimal inline style).
pub fn html_page(title: &str, sections: &[HtmlSection]) -> String {
    let mut s = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{}</title>\n<style>body{{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}}table{{border-collapse:collapse;margin:0.5em 0}}td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}}figure{{margin:1em 0}}img{{max-width:100%}}</style></head><body>\n<h1>{}</h1>\n",
        escape(title),
        escape(title)
    );
    for sec in sections {
        s.push_str(&sec.to_html());
    }
    s.push_str("</body></html>\n");
    s
}

#[cfg(test)]
mod csv_guard_tests {
    #[test]
    fn csv_with_a_nan_field_is_refused_and_not_written() {
        let dir = std::env::temp_dir().join(format!("sinew-csv-nan-{}", std::process::id()));
        let path = dir.join("t.csv");
        let e = super::write_file(&path, "t,x\n0,1.5\n0.1,NaN\n").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("line 3") && msg.contains("`x`") && msg.contains("t.csv"),
            "{msg}"
        );
        assert!(!path.exists());
        let e = super::write_file(&path, "t,x\n0,-inf\n").unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
        // words that merely contain "inf" or "nan" are fields like any other
        super::write_file(&path, "name,info\ninfo,-0.5e-3\nnano,1\n").unwrap();
        assert!(path.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_input_is_never_replaced_even_under_another_spelling() {
        let dir = std::env::temp_dir().join(format!("sinew-protect-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let input = dir.join("model.json");
        std::fs::write(&input, "{}").unwrap();
        // the same file reached through `sub/..`
        let out = dir.join("sub").join("..").join("model.json");
        let e = super::write_file_protecting(&out, "new", &[input.as_path()]).unwrap_err();
        assert!(
            matches!(e, super::ReportError::OverwriteInput { .. }),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "{}");
        // another name in the same directory is written
        super::write_file_protecting(&dir.join("out.json"), "new", &[input.as_path()]).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("out.json")).unwrap(),
            "new"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
