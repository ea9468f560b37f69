//! `--viewer spawn|connect[=URL]|save=FILE|off`.

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use rerun::external::re_uri::RedapUri;

/// Default port of a Rerun viewer's gRPC proxy.
pub const DEFAULT_VIEWER_PORT: u16 = rerun::DEFAULT_SERVER_PORT;

/// Where the traces go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ViewerMode {
    /// Start a viewer (`rerun` on PATH) or, if there is none, save to an .rrd file instead.
    Spawn,
    /// Stream to a viewer already running, here or on another PC (`rerun+http://HOST:PORT/proxy`).
    Connect(String),
    /// Write an .rrd file.
    Save(PathBuf),
    /// No viewer.
    Off,
}

/// A `--viewer` value that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ModeError {
    #[error("unknown viewer mode {0:?}: expected spawn, connect[=URL], save=FILE or off")]
    Unknown(String),
    #[error("`save` needs a file: save=FILE, e.g. save=run.rrd")]
    MissingFile,
    #[error("`connect=` needs a viewer address: connect=HOST[:PORT] or connect=rerun+http://HOST:PORT/proxy (or just `connect` for the local viewer)")]
    MissingUrl,
    #[error("not a Rerun viewer address {url:?}: {reason} (expected HOST[:PORT] or rerun+http://HOST:PORT/proxy)")]
    BadUrl { url: String, reason: String },
    #[error("`{0}` takes no value")]
    UnexpectedValue(&'static str),
}

impl ViewerMode {
    /// The local viewer's address, `rerun+http://127.0.0.1:9876/proxy`.
    pub fn default_connect_url() -> String {
        rerun::DEFAULT_CONNECT_URL.to_owned()
    }

    /// `connect` to the local viewer.
    pub fn connect_local() -> ViewerMode {
        ViewerMode::Connect(ViewerMode::default_connect_url())
    }
}

/// `HOST[:PORT]` or a full URL → the proxy URL the SDK connects to, validated the way the SDK
/// validates it.
pub fn normalize_connect_url(text: &str) -> Result<String, ModeError> {
    let text = text.trim();
    if text.is_empty() {
        return Err(ModeError::MissingUrl);
    }
    let url = if text.contains("://") {
        text.to_owned()
    } else if text.contains(':') {
        format!("rerun+http://{text}/proxy")
    } else {
        format!("rerun+http://{text}:{DEFAULT_VIEWER_PORT}/proxy")
    };
    match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(_)) => Ok(url),
        Ok(_) => Err(ModeError::BadUrl { url, reason: "not a viewer proxy endpoint (it must end in /proxy)".to_owned() }),
        Err(err) => Err(ModeError::BadUrl { url, reason: err.to_string() }),
    }
}

impl FromStr for ViewerMode {
    type Err = ModeError;

    fn from_str(text: &str) -> Result<ViewerMode, ModeError> {
        let text = text.trim();
        let (name, value) = match text.split_once('=') {
            Some((name, value)) => (name.trim(), Some(value)),
            None => (text, None),
        };
        match (name.to_ascii_lowercase().as_str(), value) {
            ("off", None) => Ok(ViewerMode::Off),
            ("off", Some(_)) => Err(ModeError::UnexpectedValue("off")),
            ("spawn", None) => Ok(ViewerMode::Spawn),
            ("spawn", Some(_)) => Err(ModeError::UnexpectedValue("spawn")),
            ("connect", None) => Ok(ViewerMode::connect_local()),
            ("connect", Some(url)) => Ok(ViewerMode::Connect(normalize_connect_url(url)?)),
            ("save", None) => Err(ModeError::MissingFile),
            ("save", Some(file)) if file.trim().is_empty() => Err(ModeError::MissingFile),
            ("save", Some(file)) => Ok(ViewerMode::Save(PathBuf::from(file.trim()))),
            _ => Err(ModeError::Unknown(text.to_owned())),
        }
    }
}

impl fmt::Display for ViewerMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ViewerMode::Spawn => f.write_str("spawn"),
            ViewerMode::Connect(url) => write!(f, "connect={url}"),
            ViewerMode::Save(path) => write!(f, "save={}", path.display()),
            ViewerMode::Off => f.write_str("off"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_mode() {
        assert_eq!("off".parse(), Ok(ViewerMode::Off));
        assert_eq!("spawn".parse(), Ok(ViewerMode::Spawn));
        assert_eq!(" SPAWN ".parse(), Ok(ViewerMode::Spawn));
        assert_eq!("connect".parse(), Ok(ViewerMode::Connect("rerun+http://127.0.0.1:9876/proxy".to_owned())));
        assert_eq!("save=run.rrd".parse(), Ok(ViewerMode::Save(PathBuf::from("run.rrd"))));
        assert_eq!("save=/tmp/a=b.rrd".parse(), Ok(ViewerMode::Save(PathBuf::from("/tmp/a=b.rrd"))));
    }

    #[test]
    fn connect_accepts_host_host_port_and_urls() {
        assert_eq!("connect=rig-pc".parse(), Ok(ViewerMode::Connect("rerun+http://rig-pc:9876/proxy".to_owned())));
        assert_eq!("connect=10.0.0.7:9000".parse(), Ok(ViewerMode::Connect("rerun+http://10.0.0.7:9000/proxy".to_owned())));
        assert_eq!(
            "connect=rerun+http://10.0.0.7:9877/proxy".parse(),
            Ok(ViewerMode::Connect("rerun+http://10.0.0.7:9877/proxy".to_owned()))
        );
    }

    #[test]
    fn rejects_bad_values_with_a_useful_message() {
        assert_eq!("save".parse::<ViewerMode>(), Err(ModeError::MissingFile));
        assert_eq!("save=".parse::<ViewerMode>(), Err(ModeError::MissingFile));
        assert_eq!("connect=".parse::<ViewerMode>(), Err(ModeError::MissingUrl));
        assert_eq!("off=1".parse::<ViewerMode>(), Err(ModeError::UnexpectedValue("off")));
        assert_eq!("spawn=x".parse::<ViewerMode>(), Err(ModeError::UnexpectedValue("spawn")));
        let unknown = "web".parse::<ViewerMode>().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(unknown.contains("spawn, connect[=URL], save=FILE or off"), "{unknown}");
        assert!(matches!("connect=http://x:9/proxy".parse::<ViewerMode>(), Err(ModeError::BadUrl { .. })));
        assert!(matches!("connect=rerun+http://x:9/catalog".parse::<ViewerMode>(), Err(ModeError::BadUrl { .. })));
    }

    #[test]
    fn display_round_trips() {
        for text in ["off", "spawn", "connect=rerun+http://127.0.0.1:9876/proxy", "save=out/run.rrd"] {
            let mode: ViewerMode = text.parse().unwrap_or(ViewerMode::Off);
            assert_eq!(mode.to_string(), text);
        }
    }
}
