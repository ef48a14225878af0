//! Where a recording goes: the `--rerun` option and the suite config field.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::RecordError;

/// The gRPC address a viewer started with `rerun` listens on (the SDK's default port 9876).
pub const DEFAULT_VIEWER_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// What to do with a run's recording. Written as `save`, `spawn`, `off`, `connect` (the default
/// viewer address) or `connect=ADDR` where ADDR is `host:port` or a `rerun+http://…/proxy` URL.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum RerunMode {
    /// Write `<out>/<scenario>.rrd` (suite default: a recording per run, viewable later).
    #[default]
    Save,
    /// Start a Rerun viewer (`rerun` on PATH) and stream to it.
    Spawn,
    /// No recording.
    Off,
    /// Stream to a running viewer at this gRPC proxy URL.
    Connect { url: String },
}

impl FromStr for RerunMode {
    type Err = RecordError;

    fn from_str(value: &str) -> Result<Self, Self::Err> {
        let invalid = |reason: &str| RecordError::InvalidMode {
            value: value.to_owned(),
            reason: reason.to_owned(),
        };
        match value.trim() {
            "save" => Ok(Self::Save),
            "spawn" => Ok(Self::Spawn),
            "off" => Ok(Self::Off),
            "connect" => Ok(Self::Connect {
                url: DEFAULT_VIEWER_URL.to_owned(),
            }),
            other => match other.strip_prefix("connect=") {
                Some("") => Err(invalid(
                    "`connect=` needs an address, e.g. connect=127.0.0.1:9876",
                )),
                Some(addr) if addr.contains("://") => Ok(Self::Connect {
                    url: addr.to_owned(),
                }),
                Some(addr) => Ok(Self::Connect {
                    url: format!("rerun+http://{addr}/proxy"),
                }),
                None => Err(invalid(
                    "expected save, spawn, off, connect or connect=ADDR",
                )),
            },
        }
    }
}

impl fmt::Display for RerunMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Save => f.write_str("save"),
            Self::Spawn => f.write_str("spawn"),
            Self::Off => f.write_str("off"),
            Self::Connect { url } => write!(f, "connect={url}"),
        }
    }
}

impl TryFrom<String> for RerunMode {
    type Error = RecordError;
    fn try_from(value: String) -> Result<Self, Self::Error> {
        value.parse()
    }
}

impl From<RerunMode> for String {
    fn from(mode: RerunMode) -> Self {
        mode.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connect_accepts_host_port_and_full_urls() {
        assert_eq!(
            "connect=10.0.0.5:9000".parse::<RerunMode>().unwrap(),
            RerunMode::Connect {
                url: "rerun+http://10.0.0.5:9000/proxy".into()
            }
        );
        let url = "rerun+http://localhost:9877/proxy";
        assert_eq!(
            format!("connect={url}").parse::<RerunMode>().unwrap(),
            RerunMode::Connect { url: url.into() }
        );
        assert_eq!(
            "connect".parse::<RerunMode>().unwrap(),
            RerunMode::Connect {
                url: DEFAULT_VIEWER_URL.into()
            }
        );
    }

    #[test]
    fn mode_round_trips_through_json_and_rejects_unknown_words() {
        for mode in [
            RerunMode::Save,
            RerunMode::Spawn,
            RerunMode::Off,
            RerunMode::Connect {
                url: DEFAULT_VIEWER_URL.into(),
            },
        ] {
            let json = serde_json::to_string(&mode).unwrap();
            assert_eq!(serde_json::from_str::<RerunMode>(&json).unwrap(), mode);
        }
        let err = serde_json::from_str::<RerunMode>("\"record\"").unwrap_err();
        assert!(
            err.to_string().contains("expected save, spawn, off"),
            "{err}"
        );
        assert!("connect=".parse::<RerunMode>().is_err());
    }
}
