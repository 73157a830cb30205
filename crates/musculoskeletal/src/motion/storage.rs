//! OpenSim time-series tables: `.sto` / `.mot` reading in every header dialect, column lookup,
//! degree conversion and an atomic `.sto` writer that OpenSim 4.6 reads back.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::{MotionError, Result};

/// A time-series table as OpenSim's `Storage` / `TimeSeriesTable` holds it: a name, header
/// key–values, the `inDegrees` flag, a time column and `nrow × ncol` finite values stored row by
/// row. Every value is finite and the time column never decreases (checked on construction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Storage {
    name: String,
    header: Vec<(String, String)>,
    in_degrees: bool,
    time_label: String,
    labels: Vec<String>,
    time: Vec<f64>,
    values: Vec<f64>,
    source: Option<PathBuf>,
    warnings: Vec<String>,
}

/// Header keys the writer produces itself (and so does not copy from [`Storage::header`]).
const RESERVED_KEYS: [&str; 13] = [
    "version",
    "nRows",
    "nColumns",
    "nr",
    "nc",
    "inDegrees",
    "DataType",
    "OpenSimVersion",
    "datacolumns",
    "datarows",
    "range",
    "name",
    "endheader",
];

impl Storage {
    /// Builds a table from its parts: `labels` are the data columns (time excluded) and `values`
    /// holds `time.len() × labels.len()` numbers row by row.
    ///
    /// # Errors
    /// [`MotionError::InvalidArgument`] when the sizes disagree, a label is empty or contains
    /// white space, or a value is not finite; [`MotionError::Time`] when time decreases.
    pub fn new(
        name: impl Into<String>,
        labels: Vec<String>,
        time: Vec<f64>,
        values: Vec<f64>,
        in_degrees: bool,
    ) -> Result<Self> {
        let s = Storage {
            name: name.into(),
            header: Vec::new(),
            in_degrees,
            time_label: "time".to_string(),
            labels,
            time,
            values,
            source: None,
            warnings: Vec::new(),
        };
        s.validate()?;
        Ok(s)
    }

    fn validate(&self) -> Result<()> {
        let ncol = self.labels.len();
        if self.values.len() != self.time.len() * ncol {
            return Err(MotionError::InvalidArgument {
                what: format!("table `{}`", self.name),
                message: format!(
                    "{} values for {} rows × {} columns",
                    self.values.len(),
                    self.time.len(),
                    ncol
                ),
            });
        }
        for (j, l) in self.labels.iter().enumerate() {
            if l.is_empty() || l.chars().any(char::is_whitespace) {
                return Err(MotionError::InvalidArgument {
                    what: format!("table `{}` column {}", self.name, j + 1),
                    message: format!("label `{l}` is empty or contains white space"),
                });
            }
        }
        for (i, &t) in self.time.iter().enumerate() {
            if !t.is_finite() {
                return Err(MotionError::InvalidArgument {
                    what: format!("table `{}` time at row {i}", self.name),
                    message: format!("{t} is not finite"),
                });
            }
            if i > 0 && t < self.time[i - 1] {
                return Err(MotionError::Time {
                    path: self.source.clone(),
                    row: i,
                    time: t,
                    previous: self.time[i - 1],
                });
            }
        }
        if let Some(k) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(MotionError::InvalidArgument {
                what: format!(
                    "table `{}` column `{}` row {}",
                    self.name,
                    self.labels[k % ncol.max(1)],
                    k / ncol.max(1)
                ),
                message: format!("{} is not finite", self.values[k]),
            });
        }
        Ok(())
    }

    /// Reads a `.sto` or `.mot` file in any of OpenSim's header dialects: Storage `version=1`
    /// (`nRows=`, `nColumns=`, `inDegrees=`), TimeSeriesTable `version=3` (`DataType=double`,
    /// `OpenSimVersion=`), and the old SIMM header (`name …`, `datacolumns N`, `datarows N`,
    /// `range a b`, optionally after a `# SIMM Motion File Header:` block). Fields may be
    /// separated by tabs or spaces and padded with spaces.
    ///
    /// As in OpenSim, a `.mot` file without a `version` ≥ 1 is in degrees unless it says
    /// otherwise, and `Angles are in degrees.` in a version-0 header sets the flag.
    ///
    /// # Errors
    /// [`MotionError::Io`]; [`MotionError::Syntax`] without `endheader` or column labels;
    /// [`MotionError::ColumnCount`] for a row with fewer or more values than labels;
    /// [`MotionError::BadValue`] for a field that is not a finite number;
    /// [`MotionError::Header`] for an invalid `version`, `inDegrees`, `nRows` or `nColumns`
    /// value (a count that disagrees with the data is a [`Storage::warnings`] entry, as OpenSim
    /// only warns); [`MotionError::Syntax`] when time decreases.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| MotionError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let is_mot = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("mot"));
        Self::parse(&text, path, is_mot)
    }

    /// Parses `.sto`/`.mot` text; `path` is used in error messages and recorded as the source,
    /// `is_mot` selects the SIMM default of degrees for version-0 headers.
    ///
    /// # Errors
    /// As [`Storage::from_file`].
    pub fn parse(text: &str, path: &Path, is_mot: bool) -> Result<Self> {
        let syntax = |line: usize, message: String| MotionError::Syntax {
            path: path.to_path_buf(),
            line,
            message,
        };
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));

        // header: until `endheader`
        let mut name = String::new();
        let mut header: Vec<(String, String)> = Vec::new();
        let mut header_lines: Vec<(String, usize)> = Vec::new();
        let mut version = 0i64;
        let mut in_degrees: Option<bool> = None;
        let mut angles_line: Option<bool> = None;
        let mut first = true;
        let mut ended = false;
        for (ln, raw) in lines.by_ref() {
            let line = raw.trim();
            if line.is_empty() {
                continue;
            }
            let delim = line.find([' ', '\t', '=']).unwrap_or(line.len());
            let key = &line[..delim];
            let rest = line[delim..].trim_start_matches([' ', '\t', '=']).trim();
            if key == "endheader" {
                ended = true;
                break;
            }
            match key {
                "name" => name = rest.to_string(),
                "version" => {
                    version = rest.parse().map_err(|_| MotionError::Header {
                        path: path.to_path_buf(),
                        line: ln,
                        key: key.to_string(),
                        message: format!("`{rest}` is not an integer"),
                    })?;
                }
                "inDegrees" => {
                    in_degrees = Some(match rest.to_ascii_lowercase().as_str() {
                        "yes" | "y" | "true" => true,
                        "no" | "n" | "false" => false,
                        _ => {
                            return Err(MotionError::Header {
                                path: path.to_path_buf(),
                                line: ln,
                                key: key.to_string(),
                                message: format!("`{rest}` is neither yes nor no"),
                            });
                        }
                    });
                }
                "Angles" => {
                    if line == "Angles are in degrees." {
                        angles_line = Some(true);
                    } else if line == "Angles are in radians." {
                        angles_line = Some(false);
                    }
                }
                _ => {}
            }
            let is_key_value = line.contains('=')
                || matches!(
                    key,
                    "datacolumns" | "datarows" | "range" | "otherdata" | "units" | "name"
                );
            if is_key_value && !key.is_empty() {
                header.push((key.to_string(), rest.to_string()));
                header_lines.push((key.to_string(), ln));
            } else if first && !line.starts_with('#') {
                name = line.to_string();
            }
            first = false;
        }
        if !ended {
            return Err(syntax(
                text.lines().count().max(1),
                "no `endheader` line".to_string(),
            ));
        }
        let in_degrees = match in_degrees {
            Some(d) => d,
            None if version < 1 => angles_line.unwrap_or(is_mot),
            None => false,
        };

        // column labels: the first non-blank line after the header
        let (label_line, labels_raw) = loop {
            match lines.next() {
                Some((_, l)) if l.trim().is_empty() => continue,
                Some((ln, l)) => break (ln, l),
                None => return Err(syntax(text.lines().count(), "no column labels".into())),
            }
        };
        let mut all_labels: Vec<String> = split_fields(labels_raw.trim_end())
            .map(|s| s.trim().to_string())
            .collect();
        while all_labels.last().is_some_and(|l| l.is_empty()) {
            all_labels.pop();
        }
        if all_labels.is_empty() {
            return Err(syntax(label_line, "no column labels".into()));
        }
        if let Some(k) = all_labels.iter().position(|l| l.is_empty()) {
            return Err(syntax(label_line, format!("column {} has no label", k + 1)));
        }
        let ncol_all = all_labels.len();
        let time_label = all_labels.remove(0);

        // rows
        let mut time = Vec::new();
        let mut values = Vec::new();
        let mut row_lines = Vec::new();
        for (ln, raw) in lines {
            let line = raw.trim();
            if line.is_empty() {
                continue;
            }
            let mut found = 0usize;
            for (k, field) in line.split_whitespace().enumerate() {
                found += 1;
                if k >= ncol_all {
                    continue;
                }
                let column = if k == 0 {
                    &time_label
                } else {
                    &all_labels[k - 1]
                };
                let v = parse_value(field).map_err(|message| MotionError::BadValue {
                    path: path.to_path_buf(),
                    line: ln,
                    column: column.clone(),
                    text: field.to_string(),
                    message,
                })?;
                if k == 0 {
                    time.push(v);
                } else {
                    values.push(v);
                }
            }
            if found != ncol_all {
                return Err(MotionError::ColumnCount {
                    path: path.to_path_buf(),
                    line: ln,
                    expected: ncol_all,
                    found,
                });
            }
            row_lines.push(ln);
        }

        // header counts should agree with the data; OpenSim only warns (some of its own files
        // say nColumns=40 over 32 columns), so a disagreement is recorded, not fatal
        let mut warnings = Vec::new();
        for (key, ln) in &header_lines {
            let expected = match key.as_str() {
                "nRows" | "nr" | "datarows" => time.len(),
                "nColumns" | "nc" | "datacolumns" => ncol_all,
                _ => continue,
            };
            let value = header
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
                .unwrap_or("");
            let n: usize = value.parse().map_err(|_| MotionError::Header {
                path: path.to_path_buf(),
                line: *ln,
                key: key.clone(),
                message: format!("`{value}` is not a count"),
            })?;
            if n != expected {
                warnings.push(format!(
                    "{}:{ln}: header `{key}` says {n}, the file has {expected}",
                    path.display()
                ));
            }
        }
        // time must not decrease
        for i in 1..time.len() {
            if time[i] < time[i - 1] {
                return Err(MotionError::Syntax {
                    path: path.to_path_buf(),
                    line: row_lines[i],
                    message: format!(
                        "time {} is before the previous time {}",
                        time[i],
                        time[i - 1]
                    ),
                });
            }
        }
        let mut s = Storage {
            name,
            header,
            in_degrees,
            time_label,
            labels: all_labels,
            time,
            values,
            source: Some(path.to_path_buf()),
            warnings,
        };
        s.header.retain(|(k, _)| k != "name");
        Ok(s)
    }

    /// The table's name (first header line, or `name …` in SIMM headers).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sets the name written on the first header line.
    pub fn set_name(&mut self, name: impl Into<String>) {
        self.name = name.into();
    }

    /// Header key–values in file order (`version`, `nRows`, `DataType`, `datacolumns` …).
    pub fn header(&self) -> &[(String, String)] {
        &self.header
    }

    /// The value of a header key, if present.
    pub fn header_value(&self, key: &str) -> Option<&str> {
        self.header
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Whether rotational columns are in degrees (`inDegrees=yes`).
    pub fn in_degrees(&self) -> bool {
        self.in_degrees
    }

    /// Sets the `inDegrees` flag without converting anything.
    pub fn set_in_degrees(&mut self, in_degrees: bool) {
        self.in_degrees = in_degrees;
    }

    /// Problems that OpenSim tolerates and so does the reader, e.g. an `nRows` or `nColumns`
    /// header that disagrees with the data ("file:line: …").
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The file this table was read from, if any.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// Label of the time column (normally `time`).
    pub fn time_label(&self) -> &str {
        &self.time_label
    }

    /// Data column labels, time excluded (`ncol` of them). Labels may repeat (OpenSim's own
    /// files sometimes do); lookups by label return the first.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// Number of rows.
    pub fn nrow(&self) -> usize {
        self.time.len()
    }

    /// Number of data columns (time excluded).
    pub fn ncol(&self) -> usize {
        self.labels.len()
    }

    /// The time column (s), length `nrow`.
    pub fn time(&self) -> &[f64] {
        &self.time
    }

    /// All values row by row (`nrow × ncol`).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Row `i` (length `ncol`), or `None` past the end.
    pub fn row(&self, i: usize) -> Option<&[f64]> {
        let n = self.labels.len();
        self.values.get(i * n..(i + 1) * n)
    }

    /// Index of the column labelled `label`.
    ///
    /// # Errors
    /// [`MotionError::UnknownLabel`] naming the file.
    pub fn column_index(&self, label: &str) -> Result<usize> {
        self.labels
            .iter()
            .position(|l| l == label)
            .ok_or_else(|| MotionError::UnknownLabel {
                path: self.source.clone(),
                label: label.to_string(),
            })
    }

    /// Index of the column of a model coordinate, accepting both the plain name
    /// (`knee_angle_r`, Storage files) and the state path (`/jointset/knee_r/knee_angle_r/value`,
    /// TimeSeriesTable files).
    pub fn coordinate_column(&self, coordinate: &str) -> Option<usize> {
        self.labels
            .iter()
            .position(|l| l == coordinate)
            .or_else(|| {
                self.labels.iter().position(|l| {
                    l.strip_suffix("/value")
                        .and_then(|p| p.rsplit('/').next())
                        .is_some_and(|n| n == coordinate)
                })
            })
    }

    /// Iterator over column `j` (length `nrow`; empty if `j >= ncol`).
    pub fn column(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        let n = self.labels.len();
        let rows = if j < n { self.time.len() } else { 0 };
        (0..rows).map(move |i| self.values[i * n + j])
    }

    /// Column `label` as a vector.
    ///
    /// # Errors
    /// [`MotionError::UnknownLabel`].
    pub fn column_by_label(&self, label: &str) -> Result<Vec<f64>> {
        let j = self.column_index(label)?;
        Ok(self.column(j).collect())
    }

    /// Indices of the columns whose label starts with `prefix`, in file order (OpenSim's
    /// `Storage::getColumnIndicesForIdentifier`).
    pub fn columns_with_prefix(&self, prefix: &str) -> Vec<usize> {
        if prefix.is_empty() {
            return Vec::new();
        }
        self.labels
            .iter()
            .enumerate()
            .filter(|(_, l)| l.starts_with(prefix))
            .map(|(j, _)| j)
            .collect()
    }

    /// Converts the rotational columns from degrees to radians (multiplies by π/180) and clears
    /// the `inDegrees` flag; `is_rotational(label)` says which columns are rotational (the model
    /// knows, the file does not). Does nothing when the table is not in degrees.
    pub fn convert_degrees_to_radians(&mut self, is_rotational: impl Fn(&str) -> bool) {
        if !self.in_degrees {
            return;
        }
        self.scale_columns(is_rotational, std::f64::consts::PI / 180.0);
        self.in_degrees = false;
    }

    /// Converts the rotational columns from radians to degrees and sets the `inDegrees` flag.
    /// Does nothing when the table is already in degrees.
    pub fn convert_radians_to_degrees(&mut self, is_rotational: impl Fn(&str) -> bool) {
        if self.in_degrees {
            return;
        }
        self.scale_columns(is_rotational, 180.0 / std::f64::consts::PI);
        self.in_degrees = true;
    }

    fn scale_columns(&mut self, select: impl Fn(&str) -> bool, factor: f64) {
        let n = self.labels.len();
        let chosen: Vec<usize> = (0..n).filter(|&j| select(&self.labels[j])).collect();
        for row in self.values.chunks_exact_mut(n.max(1)) {
            for &j in &chosen {
                row[j] *= factor;
            }
        }
    }

    /// A copy with extra columns, each a multiple of an existing one: `(label, source column,
    /// factor)`. Used to share one motion coordinate among several model coordinates (one
    /// lumbar angle over five intervertebral joints); units follow the source column.
    ///
    /// # Errors
    /// [`MotionError::InvalidArgument`] for a source column out of range, a non-finite factor,
    /// or a label that is empty, has white space or is already a column.
    pub fn with_scaled_columns(&self, extra: &[(String, usize, f64)]) -> Result<Storage> {
        let ncol = self.labels.len();
        for (label, j, factor) in extra {
            if *j >= ncol || !factor.is_finite() || self.labels.contains(label) {
                return Err(MotionError::InvalidArgument {
                    what: format!("table `{}` new column `{label}`", self.name),
                    message: if self.labels.contains(label) {
                        "a column of that name exists".to_string()
                    } else {
                        format!("{factor} × column {j} of {ncol}")
                    },
                });
            }
        }
        let mut out = self.clone();
        out.labels.extend(extra.iter().map(|(l, _, _)| l.clone()));
        out.values = Vec::with_capacity(self.time.len() * (ncol + extra.len()));
        for row in self.values.chunks(ncol.max(1)).take(self.time.len()) {
            out.values.extend_from_slice(row);
            out.values.extend(extra.iter().map(|&(_, j, f)| f * row[j]));
        }
        out.validate()?;
        Ok(out)
    }

    /// The rows with `t0 ≤ time ≤ t1`, as a new table (same name, header and labels).
    pub fn time_window(&self, t0: f64, t1: f64) -> Storage {
        let start = self.time.partition_point(|&t| t < t0);
        let end = self.time.partition_point(|&t| t <= t1).max(start);
        let n = self.labels.len();
        Storage {
            time: self.time[start..end].to_vec(),
            values: self.values[start * n..end * n].to_vec(),
            ..self.clone_header()
        }
    }

    fn clone_header(&self) -> Storage {
        Storage {
            name: self.name.clone(),
            header: self.header.clone(),
            in_degrees: self.in_degrees,
            time_label: self.time_label.clone(),
            labels: self.labels.clone(),
            time: Vec::new(),
            values: Vec::new(),
            source: self.source.clone(),
            warnings: self.warnings.clone(),
        }
    }

    /// Replaces time and values (same labels), e.g. after padding or resampling; checks them.
    pub(crate) fn replace_data(&mut self, time: Vec<f64>, values: Vec<f64>) -> Result<()> {
        self.time = time;
        self.values = values;
        self.validate()
    }

    /// Writes the table as an OpenSim Storage `.sto` file (`version=1`, `nRows`, `nColumns`,
    /// `inDegrees`, the other header key–values, `endheader`, tab-separated labels and rows;
    /// numbers in shortest round-trip form). OpenSim 4.6 reads the result with `Storage` and
    /// `TimeSeriesTable`.
    ///
    /// The file is written to a temporary file in the same directory and renamed over `path`, so
    /// readers never see a partial file. The table's own source file is never overwritten.
    ///
    /// # Errors
    /// [`MotionError::OverwriteInput`] when `path` is the file this table was read from;
    /// [`MotionError::Io`].
    pub fn write_sto(&self, path: impl AsRef<Path>) -> Result<()> {
        self.write_sto_protecting(path, &[])
    }

    /// As [`Storage::write_sto`], also refusing to replace any of `inputs` (the model, setup and
    /// data files a tool read).
    ///
    /// # Errors
    /// As [`Storage::write_sto`].
    pub fn write_sto_protecting(&self, path: impl AsRef<Path>, inputs: &[&Path]) -> Result<()> {
        let path = path.as_ref();
        refuse_overwriting_input(
            path,
            self.source
                .as_deref()
                .into_iter()
                .chain(inputs.iter().copied()),
        )?;
        let text = self.to_sto_string();
        write_atomic(path, text.as_bytes())
    }

    /// The `.sto` text [`Storage::write_sto`] writes.
    pub fn to_sto_string(&self) -> String {
        let ncol = self.labels.len();
        let mut s = String::with_capacity(64 + self.values.len() * 24);
        let name = if self.name.trim().is_empty() {
            "Storage"
        } else {
            self.name.trim()
        };
        // `writeln!` on a String cannot fail
        // the name line must not read back as a key=value entry
        let _ = writeln!(s, "{}", name.replace(['\n', '\r'], " ").replace('=', "_"));
        let _ = writeln!(s, "version=1");
        let _ = writeln!(s, "nRows={}", self.time.len());
        let _ = writeln!(s, "nColumns={}", ncol + 1);
        let _ = writeln!(
            s,
            "inDegrees={}",
            if self.in_degrees { "yes" } else { "no" }
        );
        for (k, v) in &self.header {
            if RESERVED_KEYS.contains(&k.as_str())
                || k.is_empty()
                || k.contains(['=', ' ', '\t'])
                || v.contains(['\n', '\r'])
            {
                continue;
            }
            let _ = writeln!(s, "{k}={v}");
        }
        let _ = writeln!(s, "endheader");
        s.push_str(&self.time_label);
        for l in &self.labels {
            s.push('\t');
            s.push_str(l);
        }
        s.push('\n');
        for (i, &t) in self.time.iter().enumerate() {
            push_number(&mut s, t);
            for &v in &self.values[i * ncol..(i + 1) * ncol] {
                s.push('\t');
                push_number(&mut s, v);
            }
            s.push('\n');
        }
        s
    }
}

/// Splits a line into fields: at tabs when there are any (blank fields preserved), otherwise at
/// runs of white space.
pub(crate) fn split_fields(line: &str) -> Box<dyn Iterator<Item = &str> + '_> {
    if line.contains('\t') {
        Box::new(line.split('\t'))
    } else {
        Box::new(line.split_whitespace())
    }
}

/// Parses one numeric field; NaN and infinities are refused.
pub(crate) fn parse_value(field: &str) -> std::result::Result<f64, &'static str> {
    match field.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err("value is not finite:"),
        Err(_) => Err("not a number:"),
    }
}

/// Shortest text that reads back to the same f64 (plain notation in [1e-4, 1e15), exponent
/// notation outside), which `strtod` and OpenSim accept.
fn push_number(s: &mut String, v: f64) {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) {
        let _ = write!(s, "{v}");
    } else {
        let _ = write!(s, "{v:e}");
    }
}

/// Refuses `path` as an output when it names the same existing file as one of `inputs`
/// (compared after resolving links and `..`), so a tool never replaces what it read.
///
/// # Errors
/// [`MotionError::OverwriteInput`] naming `path`.
pub fn refuse_overwriting_input<'a>(
    path: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<()> {
    let Ok(target) = path.canonicalize() else {
        // a file that does not exist yet cannot be an input
        return Ok(());
    };
    if inputs
        .into_iter()
        .any(|p| p.canonicalize().is_ok_and(|p| p == target))
    {
        return Err(MotionError::OverwriteInput {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

/// Writes `bytes` to a temporary file beside `path` (flushed to disk), then renames it over
/// `path`: readers never see a partial file, and a failed write leaves neither name behind.
///
/// # Errors
/// [`MotionError::Io`] naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |source| MotionError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_string());
    let tmp = dir.join(format!(".{file_name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}
