//! Where a road's data came from, as data rather than guessed from its file name.
//!
//! A CSV road carries its metadata in a sidecar `<stem>.meta.json` beside it; a JSON road
//! description carries the same record in its `provenance` block. A sidecar may pin the SHA-256
//! of the file it describes: then an edited file is refused (its labels would no longer be
//! true), and a byte-identical copy of a shipped road under another name is recognised and
//! keeps its labels. A road with no metadata is a user road, labelled as such.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::RoadError;

/// Label of a road whose file says nothing about where it came from.
pub const USER_ROAD_LABEL: &str = "user road: provenance not given";

/// Licences that ask for no attribution line; every other licence (including "none stated")
/// must give one, so results built from the data can carry it.
const NO_ATTRIBUTION_LICENCES: [&str; 3] = ["project", "public-domain", "CC0-1.0"];

/// Whether a part of the road is measured, designed, or a stand-in value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DataKind {
    /// Measured or mapped data (survey, GIS linework, OpenStreetMap).
    Real,
    /// Computed from real data by a stated method (e.g. curvature smoothed from vertices).
    Derived,
    /// A design value chosen by whoever made the file (rule-based superelevation, test tracks).
    Synthetic,
    /// A stand-in with no source at all (e.g. z = 0 where no elevation data exists).
    Placeholder,
}

impl DataKind {
    fn as_str(self) -> &'static str {
        match self {
            DataKind::Real => "real",
            DataKind::Derived => "derived",
            DataKind::Synthetic => "synthetic",
            DataKind::Placeholder => "placeholder",
        }
    }
}

/// One part of the road and what kind of data it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part {
    pub kind: DataKind,
    /// How it was obtained, e.g. "Caltrans SHN linework, smoothed to 2 m rms". Default empty.
    #[serde(default)]
    pub note: String,
}

/// The three parts a reader must know the nature of before trusting results on a road.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parts {
    /// Plan geometry: x, y, heading and curvature.
    pub plan: Part,
    /// Vertical profile: z and grade.
    pub profile: Part,
    /// Cross slope.
    pub superelevation: Part,
}

/// What a road's metadata declares. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProvenanceRecord {
    /// Short label for tables and plot footers, e.g. "real x/y (Caltrans), placeholder profile".
    pub label: String,
    /// Dataset, version and processing the file was made by.
    pub source: String,
    /// SPDX identifier where one exists (`ODbL-1.0`, `CC-BY-4.0`, `CC0-1.0`), `public-domain`,
    /// `project` (designed by this project, under its licence), or plain words ("none stated").
    pub licence: String,
    /// The line every result built from this road must carry. Required unless the licence is
    /// `project`, `public-domain` or `CC0-1.0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attribution: Option<String>,
    pub parts: Parts,
}

impl ProvenanceRecord {
    /// One line naming each part's kind, e.g. "plan: real; profile: placeholder; ...".
    pub fn parts_line(&self) -> String {
        let p = &self.parts;
        [
            ("plan", &p.plan),
            ("profile", &p.profile),
            ("superelevation", &p.superelevation),
        ]
        .iter()
        .map(|(name, part)| {
            if part.note.is_empty() {
                format!("{name}: {}", part.kind.as_str())
            } else {
                format!("{name}: {} ({})", part.kind.as_str(), part.note)
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
    }

    /// Check what serde cannot: non-empty texts and an attribution where the licence needs one.
    pub fn validate(&self, file: &str) -> Result<(), RoadError> {
        let bad = |field: &str, why: &str| {
            Err(RoadError::Invalid(format!(
                "{file}: provenance `{field}`: {why}"
            )))
        };
        for (field, text) in [
            ("label", &self.label),
            ("source", &self.source),
            ("licence", &self.licence),
        ] {
            if text.trim().is_empty() {
                return bad(field, "must not be empty");
            }
        }
        let needs_attribution = !NO_ATTRIBUTION_LICENCES.contains(&self.licence.as_str());
        match &self.attribution {
            Some(a) if a.trim().is_empty() => bad("attribution", "must not be empty"),
            None if needs_attribution => bad(
                "attribution",
                &format!(
                    "licence `{}` needs an attribution line (only {} need none)",
                    self.licence,
                    NO_ATTRIBUTION_LICENCES.join(", ")
                ),
            ),
            _ => Ok(()),
        }
    }
}

/// A road's provenance: the file or generator it was built from, and what its metadata declares.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Provenance {
    /// The road file, or the generator for roads built in code.
    pub file: String,
    /// `None` for a user road whose file carries no metadata.
    pub record: Option<ProvenanceRecord>,
}

impl Provenance {
    /// The label tables and footers show: the metadata's, or [`USER_ROAD_LABEL`].
    pub fn label(&self) -> &str {
        self.record.as_ref().map_or(USER_ROAD_LABEL, |r| &r.label)
    }

    pub fn attribution(&self) -> Option<&str> {
        self.record.as_ref()?.attribution.as_deref()
    }
}

/// The sidecar `<stem>.meta.json` of a CSV road. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// SHA-256 (hex) of the road file described. Optional; when given, the file must match.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sha256: Option<String>,
    /// Lane width for scoring and the mesh, m. Default 3.6 m (12 ft).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lane_width_m: Option<f64>,
    /// Lanes in the direction of travel. Default 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lane_count: Option<usize>,
    pub provenance: ProvenanceRecord,
}

/// Suffix that marks a metadata sidecar (never a road itself).
pub const SIDECAR_SUFFIX: &str = ".meta.json";

/// The sidecar path of a road file: `dir/stem.csv` → `dir/stem.meta.json`.
pub fn sidecar_path(road_file: &Path) -> PathBuf {
    let stem = road_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    road_file.with_file_name(format!("{stem}{SIDECAR_SUFFIX}"))
}

pub fn is_sidecar(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(SIDECAR_SUFFIX))
}

/// Read and check a sidecar.
pub fn read_sidecar(path: &Path) -> Result<Sidecar, RoadError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| RoadError::Io {
        file: file.clone(),
        source,
    })?;
    let sidecar: Sidecar = serde_json::from_str(&text).map_err(|e| RoadError::Json {
        file: file.clone(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    sidecar.provenance.validate(&file)?;
    if let Some(h) = &sidecar.sha256
        && !(h.len() == 64 && h.chars().all(|c| c.is_ascii_hexdigit()))
    {
        return Err(RoadError::Invalid(format!(
            "{file}: `sha256` must be 64 hex digits, got `{h}`"
        )));
    }
    Ok(sidecar)
}

/// The metadata of a CSV road file with content `bytes`: its own sidecar (which must match the
/// file when it pins a hash), else the sidecar of a shipped road with the same content, else none.
pub fn for_csv(
    road_file: &Path,
    bytes: &[u8],
    shipped_dir: &Path,
) -> Result<Option<Sidecar>, RoadError> {
    let own = sidecar_path(road_file);
    let hash = crate::fsutil::sha256_hex(bytes);
    if own.is_file() {
        let sidecar = read_sidecar(&own)?;
        if let Some(pinned) = &sidecar.sha256
            && !pinned.eq_ignore_ascii_case(&hash)
        {
            return Err(RoadError::Invalid(format!(
                "{}: the metadata {} describes a file with SHA-256 {pinned}, but this file's is \
                 {hash}; the file was edited, so its labels may no longer hold: update the \
                 metadata (and its `sha256`) or remove the `sha256` field",
                road_file.display(),
                own.display()
            )));
        }
        return Ok(Some(sidecar));
    }
    let Ok(entries) = std::fs::read_dir(shipped_dir) else {
        return Ok(None);
    };
    let mut candidates: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| is_sidecar(p))
        .collect();
    candidates.sort();
    for path in candidates {
        // A broken shipped sidecar is reported when that road is loaded, not here.
        if let Ok(sidecar) = read_sidecar(&path)
            && sidecar
                .sha256
                .as_deref()
                .is_some_and(|h| h.eq_ignore_ascii_case(&hash))
        {
            return Ok(Some(sidecar));
        }
    }
    Ok(None)
}
