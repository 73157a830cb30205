//! Innervation table: each muscle of a model mapped to its nerve and spinal roots (ventral or
//! dorsal rami), and the ramus × wire connectivity `C` of study B built from it.
//!
//! The bundled table is `assets/neuro/innervation.csv` (columns and sources:
//! `assets/neuro/README.md`). One row per wire (muscle of an OpenSim model): `model`, `muscle`
//! (exact model name), `side` (`r`/`l`), `anatomical_muscle`, `nerve`, `division`
//! (`ventral`/`dorsal` ramus), `roots` (segments, `;`-separated, e.g. `L2;L3;L4`), `basis`,
//! `evidence`, `source`, `url`, `note`.
//!
//! The rami follow the paper (Nakamura et al. 2006): 31 spinal segments (C1–C8, T1–T12, L1–L5,
//! S1–S5, Co1) × ventral/dorsal × right/left = 124 rami, named like `L3_ventral_r`. Rami that
//! reach exactly the same wires can be merged into groups with [`ramus_groups`] (the paper
//! merges its 124 rami into 94 groups this way).
//!
//! ```
//! use apps::neuromuscular::innervation::{InnervationTable, Ramus};
//! let csv = "model,muscle,side,anatomical_muscle,nerve,division,roots,basis,evidence,source,url,note\n\
//!            m,vaslat_r,r,vastus lateralis,femoral,ventral,L2;L3;L4,nerve,retrieved,\"Gray 1918, p. 955\",,\n";
//! let table = InnervationTable::parse(csv, "inline.csv").unwrap();
//! let wiring = table.connectivity("m", &["vaslat_r", "unknown_r"]).unwrap();
//! assert_eq!(wiring.unmatched, vec!["unknown_r".to_string()]);
//! let l3: Ramus = "L3_ventral_r".parse().unwrap();
//! assert!(wiring.connectivity.is_connected(l3.index(), 0));
//! assert_eq!(wiring.connectivity.nramus(), 124);
//! ```

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use neuro::Connectivity;
use serde::{Deserialize, Serialize};

/// An error reading an innervation table or building the connectivity from it.
#[derive(Debug, thiserror::Error)]
pub enum InnervationError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The CSV text is malformed (quoting).
    #[error("{}:{line}:{column}: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Character column (1-based).
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The header lacks a required column.
    #[error("{}:1: header has no column `{name}`", path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The required column.
        name: &'static str,
    },
    /// A record has a different number of fields than the header.
    #[error("{}:{line}: {found} fields, the header has {expected}", path.display())]
    FieldCount {
        /// The file.
        path: PathBuf,
        /// Line of the record's start (1-based).
        line: usize,
        /// Fields in the header.
        expected: usize,
        /// Fields in the record.
        found: usize,
    },
    /// A field has an invalid value.
    #[error("{}:{line}: column {column} `{name}`: {message} (value {value:?})", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// Line of the record's start (1-based).
        line: usize,
        /// Field number (1-based).
        column: usize,
        /// Column name.
        name: &'static str,
        /// The offending value.
        value: String,
        /// What is wrong.
        message: String,
    },
    /// Two rows for the same model and muscle.
    #[error("{}:{line}: duplicate row for model `{model}` muscle `{muscle}` (first at line {first})", path.display())]
    DuplicateRow {
        /// The file.
        path: PathBuf,
        /// Line of the second row.
        line: usize,
        /// Line of the first row.
        first: usize,
        /// Model.
        model: String,
        /// Muscle.
        muscle: String,
    },
    /// A wire name appears twice in the wire list given to [`InnervationTable::connectivity`].
    #[error("wire `{name}` appears twice in the wire list (indices {first} and {second})")]
    DuplicateWire {
        /// Wire name.
        name: String,
        /// First index.
        first: usize,
        /// Second index.
        second: usize,
    },
    /// The connectivity could not be built.
    #[error(transparent)]
    Neuro(#[from] neuro::NeuroError),
}

/// Result alias of this module.
pub type Result<T, E = InnervationError> = std::result::Result<T, E>;

/// Body side of a wire or ramus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Side {
    /// Right (`r`).
    #[serde(rename = "r")]
    Right,
    /// Left (`l`).
    #[serde(rename = "l")]
    Left,
}

impl Side {
    /// Both sides in ramus order.
    pub const ALL: [Side; 2] = [Side::Right, Side::Left];

    /// `r` or `l`.
    pub fn code(self) -> &'static str {
        match self {
            Side::Right => "r",
            Side::Left => "l",
        }
    }
}

/// Ventral (anterior) or dorsal (posterior) ramus of a spinal nerve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Division {
    /// Ventral ramus: limbs, body wall, neck flexors (plexuses).
    Ventral,
    /// Dorsal ramus: the deep (intrinsic) back muscles.
    Dorsal,
}

impl Division {
    /// Both divisions in ramus order.
    pub const ALL: [Division; 2] = [Division::Ventral, Division::Dorsal];

    /// `ventral` or `dorsal`.
    pub fn code(self) -> &'static str {
        match self {
            Division::Ventral => "ventral",
            Division::Dorsal => "dorsal",
        }
    }
}

/// Region of the spinal column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Region {
    /// Cervical, C1–C8.
    Cervical,
    /// Thoracic, T1–T12.
    Thoracic,
    /// Lumbar, L1–L5.
    Lumbar,
    /// Sacral, S1–S5.
    Sacral,
    /// Coccygeal, Co1.
    Coccygeal,
}

impl Region {
    /// All regions, cranial to caudal.
    pub const ALL: [Region; 5] = [
        Region::Cervical,
        Region::Thoracic,
        Region::Lumbar,
        Region::Sacral,
        Region::Coccygeal,
    ];

    /// Segment prefix: `C`, `T`, `L`, `S`, `Co`.
    pub fn prefix(self) -> &'static str {
        match self {
            Region::Cervical => "C",
            Region::Thoracic => "T",
            Region::Lumbar => "L",
            Region::Sacral => "S",
            Region::Coccygeal => "Co",
        }
    }

    /// Number of segments in the region.
    pub fn segment_count(self) -> u8 {
        match self {
            Region::Cervical => 8,
            Region::Thoracic => 12,
            Region::Lumbar | Region::Sacral => 5,
            Region::Coccygeal => 1,
        }
    }

    /// Index of the region's first segment among all 31.
    fn offset(self) -> usize {
        match self {
            Region::Cervical => 0,
            Region::Thoracic => 8,
            Region::Lumbar => 20,
            Region::Sacral => 25,
            Region::Coccygeal => 30,
        }
    }
}

/// One spinal segment (pair of spinal nerves), e.g. `L3`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Segment {
    region: Region,
    number: u8,
}

/// Number of spinal segments (31).
pub const SEGMENT_COUNT: usize = 31;

/// Number of rami: segments × {ventral, dorsal} × {right, left} (124, the paper's count).
pub const RAMUS_COUNT: usize = SEGMENT_COUNT * 4;

impl Segment {
    /// The segment `number` (1-based) of `region`, if it exists.
    pub fn new(region: Region, number: u8) -> Option<Segment> {
        (1..=region.segment_count())
            .contains(&number)
            .then_some(Segment { region, number })
    }

    /// All 31 segments, cranial to caudal.
    pub fn all() -> impl Iterator<Item = Segment> {
        Region::ALL.into_iter().flat_map(|region| {
            (1..=region.segment_count()).map(move |number| Segment { region, number })
        })
    }

    /// Region.
    pub fn region(self) -> Region {
        self.region
    }

    /// Number within the region (1-based).
    pub fn number(self) -> u8 {
        self.number
    }

    /// Position cranial to caudal, 0 (C1) to 30 (Co1).
    pub fn index(self) -> usize {
        self.region.offset() + usize::from(self.number) - 1
    }
}

impl fmt::Display for Segment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}", self.region.prefix(), self.number)
    }
}

impl FromStr for Segment {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        // caudal first, so that "Co" is tried before "C"
        for region in Region::ALL.into_iter().rev() {
            if let Some(num) = s.strip_prefix(region.prefix()) {
                if num.is_empty()
                    || !num.bytes().all(|b| b.is_ascii_digit())
                    || num.starts_with('0')
                {
                    break;
                }
                return num
                    .parse::<u8>()
                    .ok()
                    .and_then(|n| Segment::new(region, n))
                    .ok_or_else(|| format!("no spinal segment {s}"));
            }
        }
        Err(format!(
            "not a spinal segment: {s:?} (expected C1–C8, T1–T12, L1–L5, S1–S5 or Co1)"
        ))
    }
}

impl TryFrom<String> for Segment {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        s.parse()
    }
}

impl From<Segment> for String {
    fn from(s: Segment) -> String {
        s.to_string()
    }
}

/// One spinal ramus: segment, division and side, e.g. `L3_ventral_r`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Ramus {
    /// Side.
    pub side: Side,
    /// Ventral or dorsal.
    pub division: Division,
    /// Segment.
    pub segment: Segment,
}

impl Ramus {
    /// All 124 rami in index order: right then left; within a side ventral then dorsal; within
    /// a division C1 … Co1.
    pub fn all() -> Vec<Ramus> {
        let mut out = Vec::with_capacity(RAMUS_COUNT);
        for side in Side::ALL {
            for division in Division::ALL {
                out.extend(Segment::all().map(|segment| Ramus {
                    side,
                    division,
                    segment,
                }));
            }
        }
        out
    }

    /// Row of this ramus in `C` (the order of [`Ramus::all`]).
    pub fn index(self) -> usize {
        let side = match self.side {
            Side::Right => 0,
            Side::Left => 1,
        };
        let division = match self.division {
            Division::Ventral => 0,
            Division::Dorsal => 1,
        };
        (side * 2 + division) * SEGMENT_COUNT + self.segment.index()
    }

    /// Name, e.g. `L3_ventral_r`.
    pub fn name(self) -> String {
        self.to_string()
    }
}

impl fmt::Display for Ramus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}_{}_{}",
            self.segment,
            self.division.code(),
            self.side.code()
        )
    }
}

impl FromStr for Ramus {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let mut parts = s.split('_');
        let (Some(seg), Some(div), Some(side), None) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            return Err(format!(
                "not a ramus name: {s:?} (expected e.g. L3_ventral_r)"
            ));
        };
        let segment = seg.parse()?;
        let division = match div {
            "ventral" => Division::Ventral,
            "dorsal" => Division::Dorsal,
            _ => return Err(format!("ramus {s:?}: division must be ventral or dorsal")),
        };
        let side = match side {
            "r" => Side::Right,
            "l" => Side::Left,
            _ => return Err(format!("ramus {s:?}: side must be r or l")),
        };
        Ok(Ramus {
            side,
            division,
            segment,
        })
    }
}

impl TryFrom<String> for Ramus {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        s.parse()
    }
}

impl From<Ramus> for String {
    fn from(r: Ramus) -> String {
        r.to_string()
    }
}

/// What the `roots` of a row are the roots of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RootBasis {
    /// The root values of the supplying nerve (an upper bound for the muscle).
    Nerve,
    /// Root values the source gives for the muscle itself.
    Muscle,
    /// A segmental rule for fascicles of back muscles (documented in the table's README).
    Rule,
}

/// How the source statement of a row was checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Evidence {
    /// The root statement was read in the cited text (or a verbatim copy of it).
    Retrieved,
    /// The statement is known to be in the cited source but was not re-read.
    Recalled,
    /// Derived by the segmental rule in the note.
    Rule,
}

/// One row of the table: a wire of a model and its innervation.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InnervationRow {
    /// Model key (`fullbody`, `gait2392`, `arm26` in the bundled table).
    pub model: String,
    /// Muscle name exactly as in the model.
    pub muscle: String,
    /// Side.
    pub side: Side,
    /// Anatomical muscle, e.g. "vastus lateralis".
    pub anatomical_muscle: String,
    /// Peripheral nerve, e.g. "femoral".
    pub nerve: String,
    /// Ventral or dorsal rami.
    pub division: Division,
    /// Spinal segments whose `division` rami on `side` reach the wire.
    pub roots: Vec<Segment>,
    /// What the roots are the roots of.
    pub basis: RootBasis,
    /// How the statement was checked.
    pub evidence: Evidence,
    /// Source, e.g. "Gray 1918, Neurology: … (p. 955)".
    pub source: String,
    /// URL of the source page, empty if none.
    pub url: String,
    /// Ambiguities and choices.
    pub note: String,
    /// Line of the row in its file (1-based).
    pub line: usize,
}

impl InnervationRow {
    /// The rami of this row.
    pub fn rami(&self) -> impl Iterator<Item = Ramus> + '_ {
        self.roots.iter().map(|&segment| Ramus {
            side: self.side,
            division: self.division,
            segment,
        })
    }
}

/// The ramus × wire connectivity of one model's wire list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireInnervation {
    /// Rami (rows of `C`), all 124 in [`Ramus::all`] order.
    pub rami: Vec<Ramus>,
    /// Their names, e.g. `L3_ventral_r`.
    pub ramus_names: Vec<String>,
    /// `C`: nramus = 124, nwire = number of wires given.
    pub connectivity: Connectivity,
    /// Wires with no row in the table (their columns of `C` are empty), in wire order.
    pub unmatched: Vec<String>,
}

/// The innervation table: rows by model and muscle.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "Vec<InnervationRow>", into = "Vec<InnervationRow>")]
pub struct InnervationTable {
    rows: Vec<InnervationRow>,
    index: HashMap<(String, String), usize>,
}

impl TryFrom<Vec<InnervationRow>> for InnervationTable {
    type Error = String;
    fn try_from(rows: Vec<InnervationRow>) -> std::result::Result<Self, String> {
        let mut index = HashMap::with_capacity(rows.len());
        for (k, r) in rows.iter().enumerate() {
            if index
                .insert((r.model.clone(), r.muscle.clone()), k)
                .is_some()
            {
                return Err(format!(
                    "duplicate row for model `{}` muscle `{}`",
                    r.model, r.muscle
                ));
            }
        }
        Ok(Self { rows, index })
    }
}

impl From<InnervationTable> for Vec<InnervationRow> {
    fn from(t: InnervationTable) -> Self {
        t.rows
    }
}

const COLUMNS: [&str; 12] = [
    "model",
    "muscle",
    "side",
    "anatomical_muscle",
    "nerve",
    "division",
    "roots",
    "basis",
    "evidence",
    "source",
    "url",
    "note",
];

impl InnervationTable {
    /// Reads a table from a CSV file.
    ///
    /// # Errors
    /// [`InnervationError::Io`] if unreadable, else as [`InnervationTable::parse`].
    pub fn from_csv(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| InnervationError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses CSV text (RFC 4180: `,` separators, `"` quoting with `""` escapes, quoted fields
    /// may hold commas and newlines; blank lines are skipped). The header names the columns in
    /// any order; unknown columns are ignored. `path` is used in error messages.
    ///
    /// # Errors
    /// [`InnervationError::Syntax`], [`InnervationError::MissingColumn`],
    /// [`InnervationError::FieldCount`], [`InnervationError::Field`] (unknown side, division,
    /// basis or evidence, an invalid or repeated segment, an empty required field),
    /// [`InnervationError::DuplicateRow`].
    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let records = parse_csv(text, path)?;
        let Some((header, body)) = records.split_first() else {
            return Err(InnervationError::MissingColumn {
                path: path.to_path_buf(),
                name: COLUMNS[0],
            });
        };
        let mut col = [0usize; COLUMNS.len()];
        for (k, name) in COLUMNS.iter().enumerate() {
            col[k] = header
                .fields
                .iter()
                .position(|h| h.trim() == *name)
                .ok_or_else(|| InnervationError::MissingColumn {
                    path: path.to_path_buf(),
                    name,
                })?;
        }
        let mut rows = Vec::with_capacity(body.len());
        let mut index = HashMap::with_capacity(body.len());
        for rec in body {
            if rec.fields.len() != header.fields.len() {
                return Err(InnervationError::FieldCount {
                    path: path.to_path_buf(),
                    line: rec.line,
                    expected: header.fields.len(),
                    found: rec.fields.len(),
                });
            }
            let field = |k: usize| rec.fields[col[k]].trim();
            let bad = |k: usize, message: String| InnervationError::Field {
                path: path.to_path_buf(),
                line: rec.line,
                column: col[k] + 1,
                name: COLUMNS[k],
                value: rec.fields[col[k]].clone(),
                message,
            };
            let required = |k: usize| -> Result<String> {
                let v = field(k);
                if v.is_empty() {
                    Err(bad(k, "must not be empty".into()))
                } else {
                    Ok(v.to_string())
                }
            };
            let model = required(0)?;
            let muscle = required(1)?;
            let side = match field(2) {
                "r" => Side::Right,
                "l" => Side::Left,
                _ => return Err(bad(2, "side must be r or l".into())),
            };
            let anatomical_muscle = required(3)?;
            let nerve = required(4)?;
            let division = match field(5) {
                "ventral" => Division::Ventral,
                "dorsal" => Division::Dorsal,
                _ => return Err(bad(5, "division must be ventral or dorsal".into())),
            };
            let mut roots: Vec<Segment> = Vec::new();
            for tok in field(6).split(';') {
                let seg: Segment = tok.trim().parse().map_err(|m| bad(6, m))?;
                if roots.contains(&seg) {
                    return Err(bad(6, format!("segment {seg} listed twice")));
                }
                roots.push(seg);
            }
            let basis = match field(7) {
                "nerve" => RootBasis::Nerve,
                "muscle" => RootBasis::Muscle,
                "rule" => RootBasis::Rule,
                _ => return Err(bad(7, "basis must be nerve, muscle or rule".into())),
            };
            let evidence = match field(8) {
                "retrieved" => Evidence::Retrieved,
                "recalled" => Evidence::Recalled,
                "rule" => Evidence::Rule,
                _ => {
                    return Err(bad(
                        8,
                        "evidence must be retrieved, recalled or rule".into(),
                    ));
                }
            };
            let source = required(9)?;
            let key = (model.clone(), muscle.clone());
            if let Some(&first) = index.get(&key) {
                let first_row: &InnervationRow = &rows[first];
                return Err(InnervationError::DuplicateRow {
                    path: path.to_path_buf(),
                    line: rec.line,
                    first: first_row.line,
                    model,
                    muscle,
                });
            }
            index.insert(key, rows.len());
            rows.push(InnervationRow {
                model,
                muscle,
                side,
                anatomical_muscle,
                nerve,
                division,
                roots,
                basis,
                evidence,
                source,
                url: field(10).to_string(),
                note: field(11).to_string(),
                line: rec.line,
            });
        }
        Ok(Self { rows, index })
    }

    /// All rows in file order.
    pub fn rows(&self) -> &[InnervationRow] {
        &self.rows
    }

    /// The rows of `model`, in file order.
    pub fn rows_for_model<'a>(
        &'a self,
        model: &'a str,
    ) -> impl Iterator<Item = &'a InnervationRow> + 'a {
        self.rows.iter().filter(move |r| r.model == model)
    }

    /// The model keys, in order of first appearance.
    pub fn models(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for r in &self.rows {
            if !out.contains(&r.model.as_str()) {
                out.push(&r.model);
            }
        }
        out
    }

    /// The row of `muscle` in `model`.
    pub fn row(&self, model: &str, muscle: &str) -> Option<&InnervationRow> {
        self.index
            .get(&(model.to_string(), muscle.to_string()))
            .map(|&k| &self.rows[k])
    }

    /// The ramus × wire connectivity `C` for `wires` (the model's muscle order): column j
    /// connects to the rami of the row of `wires[j]` in `model`. Wires without a row get an
    /// empty column and are listed in [`WireInnervation::unmatched`]; the caller decides
    /// whether that is an error.
    ///
    /// # Errors
    /// [`InnervationError::DuplicateWire`] for a wire name given twice.
    pub fn connectivity<S: AsRef<str>>(&self, model: &str, wires: &[S]) -> Result<WireInnervation> {
        let mut seen: HashMap<&str, usize> = HashMap::with_capacity(wires.len());
        let mut pairs = Vec::new();
        let mut unmatched = Vec::new();
        for (j, w) in wires.iter().enumerate() {
            let w = w.as_ref();
            if let Some(&first) = seen.get(w) {
                return Err(InnervationError::DuplicateWire {
                    name: w.to_string(),
                    first,
                    second: j,
                });
            }
            seen.insert(w, j);
            match self.row(model, w) {
                Some(row) => pairs.extend(row.rami().map(|r| (r.index(), j))),
                None => unmatched.push(w.to_string()),
            }
        }
        let rami = Ramus::all();
        let ramus_names = rami.iter().map(|r| r.name()).collect();
        let connectivity = Connectivity::from_pairs(RAMUS_COUNT, wires.len(), &pairs)?;
        Ok(WireInnervation {
            rami,
            ramus_names,
            connectivity,
            unmatched,
        })
    }
}

/// Groups of rami that innervate exactly the same non-empty set of wires, each group ascending,
/// groups ordered by their first ramus. Rami reaching no wire are left out. This is the paper's
/// merging of its 124 rami into 94 groups "by combining those governing the same set of
/// muscles".
pub fn ramus_groups(connectivity: &Connectivity) -> Vec<Vec<usize>> {
    let mut by_wires: HashMap<Vec<usize>, usize> = HashMap::new();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for r in 0..connectivity.nramus() {
        let wires: Vec<usize> = connectivity
            .ramus_entries(r)
            .iter()
            .map(|&e| connectivity.entry_wire(e))
            .collect();
        if wires.is_empty() {
            continue;
        }
        match by_wires.get(&wires) {
            Some(&g) => groups[g].push(r),
            None => {
                by_wires.insert(wires, groups.len());
                groups.push(vec![r]);
            }
        }
    }
    groups
}

/// One CSV record: its fields and the line it starts on.
struct Record {
    line: usize,
    fields: Vec<String>,
}

/// RFC 4180 CSV reader with line/column positions in errors.
fn parse_csv(text: &str, path: &Path) -> Result<Vec<Record>> {
    let syntax = |line: usize, column: usize, message: &str| InnervationError::Syntax {
        path: path.to_path_buf(),
        line,
        column,
        message: message.to_string(),
    };
    let mut records = Vec::new();
    let mut fields: Vec<String> = Vec::new();
    let mut field = String::new();
    let mut line = 1;
    let mut column = 0;
    let mut record_line = 1;
    // state: at field start / in unquoted field / in quoted field / just after a closing quote
    #[derive(PartialEq)]
    enum State {
        Start,
        Unquoted,
        Quoted,
        AfterQuote,
    }
    let mut state = State::Start;
    let mut quote_open = (0, 0);
    let mut chars = text.chars().peekable();
    let end_record =
        |fields: &mut Vec<String>, field: &mut String, records: &mut Vec<Record>, at: usize| {
            fields.push(std::mem::take(field));
            let done = std::mem::take(fields);
            // a blank line is one empty field: skip it
            if !(done.len() == 1 && done[0].trim().is_empty()) {
                records.push(Record {
                    line: at,
                    fields: done,
                });
            }
        };
    while let Some(c) = chars.next() {
        column += 1;
        match state {
            State::Quoted => {
                if c == '"' {
                    if chars.peek() == Some(&'"') {
                        chars.next();
                        column += 1;
                        field.push('"');
                    } else {
                        state = State::AfterQuote;
                    }
                } else if c == '\r' && chars.peek() == Some(&'\n') {
                    // CRLF inside a quoted field is kept as LF
                } else {
                    if c == '\n' {
                        line += 1;
                        column = 0;
                    }
                    field.push(c);
                }
            }
            _ => match c {
                ',' => {
                    fields.push(std::mem::take(&mut field));
                    state = State::Start;
                }
                '\r' if chars.peek() == Some(&'\n') => {}
                '\n' => {
                    end_record(&mut fields, &mut field, &mut records, record_line);
                    line += 1;
                    column = 0;
                    record_line = line;
                    state = State::Start;
                }
                ' ' | '\t' if state == State::Start => field.push(c),
                '"' if state == State::Start => {
                    field.clear();
                    quote_open = (line, column);
                    state = State::Quoted;
                }
                '"' => {
                    return Err(syntax(
                        line,
                        column,
                        "quote inside an unquoted field (quote the whole field and double inner quotes)",
                    ));
                }
                _ if state == State::AfterQuote => {
                    if !c.is_whitespace() {
                        return Err(syntax(
                            line,
                            column,
                            "text after a closing quote (expected `,` or end of line)",
                        ));
                    }
                }
                _ => {
                    field.push(c);
                    state = State::Unquoted;
                }
            },
        }
    }
    if state == State::Quoted {
        return Err(syntax(
            quote_open.0,
            quote_open.1,
            "quoted field is not closed before the end of the file",
        ));
    }
    if !(fields.is_empty() && field.is_empty()) {
        end_record(&mut fields, &mut field, &mut records, record_line);
    }
    Ok(records)
}
