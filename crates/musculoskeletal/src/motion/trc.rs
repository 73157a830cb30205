//! `.trc` marker trajectories (PathFileType 4, X/Y/Z): header, marker names, positions in
//! metres with a per-marker validity flag for blank (missing) entries.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::error::{MotionError, Result};
use super::storage::{parse_value, split_fields};

/// Marker trajectories from a `.trc` file. Positions are in metres (the file's `Units` are
/// converted); a marker that is blank (or `NaN`) in a frame is marked invalid and its position
/// stored as zero, so no NaN is ever handed on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarkerData {
    /// Header key–values of the second and third lines (`DataRate`, `CameraRate`,
    /// `NumFrames`, `NumMarkers`, `Units`, `OrigDataRate`, …), as written.
    pub header: Vec<(String, String)>,
    /// `DataRate` (Hz).
    pub data_rate: f64,
    /// The unit the file was written in (`mm`, `cm` or `m`).
    pub units: String,
    /// Marker names, `nmarker` of them.
    pub marker_names: Vec<String>,
    /// `Frame#` column, length `nframe`.
    pub frame_numbers: Vec<i64>,
    /// Time column (s), length `nframe`.
    pub time: Vec<f64>,
    /// Positions (m), `nframe × nmarker`, frame by frame; zero where invalid.
    pub positions: Vec<Vector3<f64>>,
    /// Validity, `nframe × nmarker`; `false` where the file leaves the marker blank.
    pub valid: Vec<bool>,
    /// The file read.
    pub source: Option<PathBuf>,
}

impl MarkerData {
    /// Reads a `.trc` file.
    ///
    /// # Errors
    /// [`MotionError::Io`]; [`MotionError::Syntax`] for a missing header line or a marker with
    /// only some of X, Y, Z blank; [`MotionError::Header`] for unknown `Units` or a
    /// `NumMarkers` that disagrees with the names; [`MotionError::ColumnCount`] for a row with
    /// too few or too many fields; [`MotionError::BadValue`] for a non-numeric field.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| MotionError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses `.trc` text; `path` names the source in errors.
    ///
    /// # Errors
    /// As [`MarkerData::from_file`].
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let syntax = |line: usize, message: String| MotionError::Syntax {
            path: path.to_path_buf(),
            line,
            message,
        };
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() < 5 {
            return Err(syntax(
                lines.len().max(1),
                "a .trc file needs 5 header lines".into(),
            ));
        }
        if !lines[0].trim_start().starts_with("PathFileType") {
            return Err(syntax(
                1,
                "first line must start with `PathFileType`".into(),
            ));
        }
        // lines 2 and 3: keys and values
        let keys: Vec<&str> = lines[1].split_whitespace().collect();
        let vals: Vec<&str> = lines[2].split_whitespace().collect();
        if keys.len() != vals.len() {
            return Err(syntax(
                3,
                format!("{} header values for {} keys", vals.len(), keys.len()),
            ));
        }
        let header: Vec<(String, String)> = keys
            .iter()
            .zip(&vals)
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let get = |key: &str| {
            header
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
        };
        let header_err = |key: &str, message: String| MotionError::Header {
            path: path.to_path_buf(),
            line: 3,
            key: key.to_string(),
            message,
        };
        let data_rate = match get("DataRate") {
            Some(v) => parse_value(v).map_err(|_| header_err("DataRate", format!("`{v}`")))?,
            None => return Err(header_err("DataRate", "missing".into())),
        };
        let units = get("Units").unwrap_or("mm").to_string();
        let scale = match units.to_ascii_lowercase().as_str() {
            "mm" | "millimeters" | "millimetres" => 1e-3,
            "cm" | "centimeters" | "centimetres" => 1e-2,
            "m" | "meters" | "metres" => 1.0,
            _ => {
                return Err(header_err(
                    "Units",
                    format!("unknown unit `{units}` (mm, cm or m)"),
                ));
            }
        };

        // line 4: Frame#, Time, then each name followed by two blank fields
        let names_fields: Vec<&str> = split_fields(lines[3]).map(str::trim).collect();
        if names_fields.len() < 2 || !names_fields[0].starts_with("Frame") {
            return Err(syntax(4, "expected `Frame#\tTime\t<marker names>`".into()));
        }
        let marker_names: Vec<String> = names_fields[2..]
            .iter()
            .filter(|s| !s.is_empty())
            .map(|s| s.to_string())
            .collect();
        let nmarker = marker_names.len();
        if let Some(v) = get("NumMarkers") {
            let n: usize = v
                .parse()
                .map_err(|_| header_err("NumMarkers", format!("`{v}` is not a count")))?;
            if n != nmarker {
                return Err(header_err(
                    "NumMarkers",
                    format!("says {n}, line 4 names {nmarker} markers"),
                ));
            }
        }

        // data rows after the X1 Y1 Z1 line
        let width = 2 + 3 * nmarker;
        let mut frame_numbers = Vec::new();
        let mut time = Vec::new();
        let mut positions = Vec::new();
        let mut valid = Vec::new();
        for (idx, raw) in lines.iter().enumerate().skip(5) {
            let ln = idx + 1;
            let line = raw.trim_end_matches(['\r', '\n']);
            if line.trim().is_empty() {
                continue;
            }
            let mut fields: Vec<&str> = split_fields(line).map(str::trim).collect();
            while fields.len() > width && fields.last().is_some_and(|f| f.is_empty()) {
                fields.pop();
            }
            if fields.len() != width {
                return Err(MotionError::ColumnCount {
                    path: path.to_path_buf(),
                    line: ln,
                    expected: width,
                    found: fields.len(),
                });
            }
            let bad = |column: String, text: &str, message| MotionError::BadValue {
                path: path.to_path_buf(),
                line: ln,
                column,
                text: text.to_string(),
                message,
            };
            let frame = fields[0]
                .parse::<f64>()
                .ok()
                .filter(|f| f.is_finite() && f.fract() == 0.0)
                .ok_or_else(|| bad("Frame#".into(), fields[0], "not a frame number:"))?;
            frame_numbers.push(frame as i64);
            time.push(parse_value(fields[1]).map_err(|m| bad("Time".into(), fields[1], m))?);
            for (k, name) in marker_names.iter().enumerate() {
                let xyz = &fields[2 + 3 * k..5 + 3 * k];
                let missing = |f: &&&str| f.is_empty() || f.eq_ignore_ascii_case("nan");
                let nmissing = xyz.iter().filter(missing).count();
                if nmissing == 3 {
                    positions.push(Vector3::zeros());
                    valid.push(false);
                    continue;
                }
                if nmissing > 0 {
                    return Err(syntax(
                        ln,
                        format!("marker `{name}` has only some of X, Y, Z blank"),
                    ));
                }
                let mut p = Vector3::zeros();
                for (c, f) in xyz.iter().enumerate() {
                    p[c] = scale
                        * parse_value(f)
                            .map_err(|m| bad(format!("{name}.{}", ["X", "Y", "Z"][c]), f, m))?;
                }
                positions.push(p);
                valid.push(true);
            }
        }
        Ok(MarkerData {
            header,
            data_rate,
            units,
            marker_names,
            frame_numbers,
            time,
            positions,
            valid,
            source: Some(path.to_path_buf()),
        })
    }

    /// Number of frames.
    pub fn nframe(&self) -> usize {
        self.time.len()
    }

    /// Number of markers.
    pub fn nmarker(&self) -> usize {
        self.marker_names.len()
    }

    /// Index of a marker by name.
    pub fn marker_index(&self, name: &str) -> Option<usize> {
        self.marker_names.iter().position(|n| n == name)
    }

    /// Position (m) of marker `marker` in frame `frame`, `None` if it is missing there or the
    /// indices are out of range.
    pub fn position(&self, frame: usize, marker: usize) -> Option<Vector3<f64>> {
        if marker >= self.nmarker() {
            return None;
        }
        let k = frame * self.nmarker() + marker;
        match self.valid.get(k) {
            Some(true) => self.positions.get(k).copied(),
            _ => None,
        }
    }
}
