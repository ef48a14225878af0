//! Reading a recording back, to check that what the viewer will show is what the trace holds
//! (an .rrd that opens empty must fail CI, not a user).

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufReader;
use std::path::Path;

use re_log_encoding::DecoderApp;
use rerun::archetypes::{Scalars, SeriesLines};
use rerun::log::{Chunk, LogMsg};

use super::{RecordError, SIM_TIME};

/// Row counts of one entity: static rows and temporal rows per timeline.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EntityRows {
    pub static_rows: usize,
    pub timeline_rows: BTreeMap<String, usize>,
}

/// The decoded contents of an .rrd: the recording's chunks and the blueprint's entity paths.
pub struct RecordingContents {
    chunks: Vec<Chunk>,
    entities: BTreeMap<String, EntityRows>,
    blueprint_entities: BTreeSet<String>,
    blueprint_activated: bool,
}

impl RecordingContents {
    pub fn read(path: &Path) -> Result<Self, RecordError> {
        let read_error = |message: String| RecordError::Read {
            path: path.to_path_buf(),
            message,
        };
        let file = std::fs::File::open(path).map_err(|e| read_error(e.to_string()))?;
        let mut contents = Self {
            chunks: Vec::new(),
            entities: BTreeMap::new(),
            blueprint_entities: BTreeSet::new(),
            blueprint_activated: false,
        };
        for msg in DecoderApp::decode_lazy(BufReader::new(file)) {
            let msg = msg.map_err(|e| read_error(e.to_string()))?;
            match msg {
                LogMsg::ArrowMsg(store, arrow) => {
                    let chunk =
                        Chunk::from_arrow_msg(&arrow).map_err(|e| read_error(e.to_string()))?;
                    let entity = chunk.entity_path().to_string();
                    if store.is_blueprint() {
                        contents.blueprint_entities.insert(entity);
                        continue;
                    }
                    let rows = contents.entities.entry(entity).or_default();
                    if chunk.is_static() {
                        rows.static_rows += chunk.num_rows();
                    } else {
                        for name in chunk.timelines().keys() {
                            *rows.timeline_rows.entry(name.to_string()).or_default() +=
                                chunk.num_rows();
                        }
                    }
                    contents.chunks.push(chunk);
                }
                LogMsg::BlueprintActivationCommand(cmd) => {
                    contents.blueprint_activated |= cmd.make_active;
                }
                LogMsg::SetStoreInfo(_) => {}
            }
        }
        Ok(contents)
    }

    /// Entity paths of the recording (not the blueprint), as `/a/b/c`.
    pub fn entity_paths(&self) -> impl Iterator<Item = &str> {
        self.entities.keys().map(String::as_str)
    }

    pub fn rows(&self, entity: &str) -> Option<&EntityRows> {
        self.entities.get(entity)
    }

    /// Entity paths of the blueprint store (`/viewport`, `/view/<id>/…`, `/container/<id>`).
    pub fn blueprint_entities(&self) -> &BTreeSet<String> {
        &self.blueprint_entities
    }

    /// True when the file asks the viewer to activate its blueprint.
    pub fn blueprint_activated(&self) -> bool {
        self.blueprint_activated
    }

    /// The legend name of the series at `entity` (its `SeriesLines` name): the static row
    /// written last (highest row id) wins, as in the viewer; file order does not say which.
    pub fn series_name(&self, entity: &str) -> Option<String> {
        let component = SeriesLines::descriptor_names().component;
        self.chunks
            .iter()
            .filter(|c| c.is_static() && c.entity_path().to_string() == entity)
            .flat_map(|c| {
                let rows = c.iter_component_indices(SIM_TIME.into(), component);
                rows.zip(c.iter_slices::<String>(component))
                    .filter_map(|((_, row), names)| Some((row, names.first()?.to_string())))
                    .collect::<Vec<_>>()
            })
            .max_by_key(|(row, _)| *row)
            .map(|(_, name)| name)
    }

    /// The `Scalars` of `entity` as (raw time on `timeline`, value), sorted by time. Duration
    /// timelines are in ns, `station_mm` in mm.
    pub fn scalars(&self, entity: &str, timeline: &str) -> Vec<(i64, f64)> {
        let component = Scalars::descriptor_scalars().component;
        let mut out: Vec<(i64, f64)> = Vec::new();
        for chunk in self
            .chunks
            .iter()
            .filter(|c| c.entity_path().to_string() == entity)
        {
            let Some((_, times)) = chunk
                .timelines()
                .iter()
                .find(|(n, _)| n.as_str() == timeline)
            else {
                continue;
            };
            let values = chunk.iter_slices::<f64>(component);
            out.extend(
                times
                    .times_raw()
                    .iter()
                    .zip(values)
                    .filter_map(|(&t, v)| v.first().map(|&v| (t, v))),
            );
        }
        out.sort_by_key(|&(t, _)| t);
        out
    }
}
