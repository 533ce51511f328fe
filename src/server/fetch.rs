//! Structures by ID: strict validation (nothing but an ID ever reaches the
//! network), download from a configurable mirror with timeouts and a size
//! cap, an on-disk cache with atomic writes, one download per ID however
//! many requests ask at once, and an offline mode that serves the cache.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::Bytes;
use axum::http::StatusCode;
use futures_util::StreamExt;
use tokio::sync::OnceCell;

use super::problem::Problem;

/// A validated structure identifier.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum StructureId {
    /// Classic 4-character or extended `pdb_0000xxxx` PDB ID (canonical:
    /// classic upper case, extended lower case).
    Pdb(String),
    /// AlphaFold DB entry, `AF-<UniProt>-F1`.
    AlphaFold(String),
}

impl StructureId {
    pub fn parse(raw: &str) -> Result<StructureId, Problem> {
        let s = raw.trim();
        let bad = || {
            Problem::invalid_options(format!(
                "invalid structure ID {raw:?}: expected a 4-character PDB ID (e.g. 5IY4), an extended ID (pdb_00005iy4) or an AlphaFold DB ID (AF-P69905-F1)"
            ))
        };
        let alnum = |t: &str| t.chars().all(|c| c.is_ascii_alphanumeric());
        if s.len() == 4 && s.as_bytes()[0].is_ascii_digit() && alnum(s) {
            return Ok(StructureId::Pdb(s.to_ascii_uppercase()));
        }
        let lower = s.to_ascii_lowercase();
        if let Some(rest) = lower.strip_prefix("pdb_") {
            if rest.len() == 8 && alnum(rest) && rest.as_bytes()[4].is_ascii_digit() {
                return Ok(StructureId::Pdb(lower));
            }
            return Err(bad());
        }
        let upper = s.to_ascii_uppercase();
        if let Some(rest) = upper.strip_prefix("AF-")
            && let Some(acc) = rest.strip_suffix("-F1")
            && (6..=10).contains(&acc.len())
            && alnum(acc)
        {
            return Ok(StructureId::AlphaFold(upper));
        }
        Err(bad())
    }

    pub fn as_str(&self) -> &str {
        match self {
            StructureId::Pdb(s) | StructureId::AlphaFold(s) => s,
        }
    }
}

/// The file format asked of the mirrors. Either loads (the format is read
/// from the content); BinaryCIF downloads are smaller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum FetchFormat {
    /// mmCIF text.
    #[default]
    Mmcif,
    /// BinaryCIF.
    Bcif,
}

impl FetchFormat {
    /// The default mirror for PDB IDs: the RCSB file or model service.
    pub fn pdb_template(self) -> &'static str {
        match self {
            FetchFormat::Mmcif => "https://files.rcsb.org/download/{id}.cif.gz",
            FetchFormat::Bcif => "https://models.rcsb.org/{id}.bcif.gz",
        }
    }

    /// The default mirror for AlphaFold DB IDs.
    pub fn alphafold_template(self) -> &'static str {
        match self {
            FetchFormat::Mmcif => "https://alphafold.ebi.ac.uk/files/{id}-model_v4.cif",
            FetchFormat::Bcif => "https://alphafold.ebi.ac.uk/files/{id}-model_v4.bcif",
        }
    }

    /// Cache file suffix, so entries of the two formats never mix.
    fn cache_suffix(self) -> &'static str {
        match self {
            FetchFormat::Mmcif => "cif.gz",
            FetchFormat::Bcif => "bcif",
        }
    }
}

#[derive(Clone, Debug)]
pub struct FetchConfig {
    /// URL template for PDB IDs; `{id}` is the canonical ID, `{id_lower}`
    /// its lower-case form.
    pub pdb_template: String,
    /// URL template for AlphaFold DB IDs (same placeholders).
    pub alphafold_template: String,
    /// What the templates point at; names the cache files.
    pub format: FetchFormat,
    pub cache_dir: PathBuf,
    pub offline: bool,
    pub connect_timeout: Duration,
    pub timeout: Duration,
    pub max_bytes: usize,
}

type Shared = Arc<OnceCell<Result<Bytes, Problem>>>;

pub struct Fetcher {
    config: FetchConfig,
    client: reqwest::Client,
    in_flight: Mutex<HashMap<StructureId, Shared>>,
    /// Why the disk cache cannot be written now (start-up probe or the last
    /// write); fetches still serve, uncached. `/readyz` reports it.
    cache_error: std::sync::Mutex<Option<String>>,
}

/// Where a structure came from, for metrics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    Cache,
    Mirror,
}

/// Installs ring as the process-wide TLS provider (once; a provider set
/// earlier is kept). ring builds with a C compiler alone, aws-lc needs
/// cmake; its deprecation note is about post-quantum key exchange, which a
/// structure download does not need.
pub fn install_tls_provider() {
    #[allow(deprecated)]
    let _ = rustls::crypto::ring::default_provider().install_default();
}

impl Fetcher {
    pub fn new(config: FetchConfig) -> Result<Fetcher, String> {
        install_tls_provider();
        let client = reqwest::Client::builder()
            .connect_timeout(config.connect_timeout)
            .timeout(config.timeout)
            .user_agent(concat!("prot2prot/", env!("CARGO_PKG_VERSION")))
            .build()
            .map_err(|e| format!("HTTP client: {e}"))?;
        let cache_error = probe_writable(&config.cache_dir).err();
        if let Some(e) = &cache_error {
            tracing::warn!(error = %e, "fetch cache not writable: fetched structures will not be cached");
        }
        Ok(Fetcher {
            config,
            client,
            in_flight: Mutex::new(HashMap::new()),
            cache_error: std::sync::Mutex::new(cache_error),
        })
    }

    /// Why the fetch cache cannot be written, if it cannot (degraded, still serving).
    pub fn cache_problem(&self) -> Option<String> {
        self.cache_error.lock().ok().and_then(|e| e.clone())
    }

    fn set_cache_problem(&self, e: Option<String>) {
        if let Ok(mut g) = self.cache_error.lock() {
            *g = e;
        }
    }

    fn cache_path(&self, id: &StructureId) -> PathBuf {
        // IDs are validated alphanumerics (plus '_' and '-'): safe names.
        self.config.cache_dir.join(format!(
            "{}.{}",
            id.as_str(),
            self.config.format.cache_suffix()
        ))
    }

    fn url(&self, id: &StructureId) -> String {
        let t = match id {
            StructureId::Pdb(_) => &self.config.pdb_template,
            StructureId::AlphaFold(_) => &self.config.alphafold_template,
        };
        t.replace("{id}", id.as_str())
            .replace("{id_lower}", &id.as_str().to_ascii_lowercase())
    }

    /// The structure file for `id`, from the disk cache or the mirror.
    pub async fn get(&self, id: &StructureId) -> Result<(Bytes, Origin), Problem> {
        let path = self.cache_path(id);
        if let Ok(b) = tokio::fs::read(&path).await {
            return Ok((Bytes::from(b), Origin::Cache));
        }
        if self.config.offline {
            return Err(Problem::new(
                StatusCode::NOT_FOUND,
                "not-cached",
                "Structure not in the offline cache",
                format!("{} is not cached and the service runs offline", id.as_str()),
            ));
        }
        let cell = {
            let mut map = self.in_flight.lock().unwrap_or_else(|p| p.into_inner());
            map.entry(id.clone()).or_default().clone()
        };
        let result = cell
            .get_or_init(|| async { self.download(id, &path).await })
            .await
            .clone();
        self.in_flight
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(id);
        result.map(|b| (b, Origin::Mirror))
    }

    async fn download(&self, id: &StructureId, path: &PathBuf) -> Result<Bytes, Problem> {
        let url = self.url(id);
        let mirror = |detail: String| {
            Problem::new(
                StatusCode::BAD_GATEWAY,
                "mirror-failed",
                "Structure mirror failed",
                format!("{}: {detail}", id.as_str()),
            )
            .retry_after(30)
        };
        tracing::info!(id = id.as_str(), %url, "fetching structure");
        let resp = self
            .client
            .get(&url)
            .send()
            .await
            .map_err(|e| mirror(format!("request failed: {}", error_chain(&e))))?;
        match resp.status() {
            s if s.is_success() => {}
            reqwest::StatusCode::NOT_FOUND | reqwest::StatusCode::GONE => {
                return Err(Problem::new(
                    StatusCode::NOT_FOUND,
                    "unknown-id",
                    "Unknown structure ID",
                    format!("the mirror has no entry {}", id.as_str()),
                ));
            }
            s => return Err(mirror(format!("mirror answered HTTP {s}"))),
        }
        if resp
            .content_length()
            .is_some_and(|n| n as usize > self.config.max_bytes)
        {
            return Err(too_big(id, self.config.max_bytes));
        }
        let mut body = Vec::new();
        let mut stream = resp.bytes_stream();
        while let Some(chunk) = stream.next().await {
            let chunk =
                chunk.map_err(|e| mirror(format!("download interrupted: {}", error_chain(&e))))?;
            if body.len() + chunk.len() > self.config.max_bytes {
                return Err(too_big(id, self.config.max_bytes));
            }
            body.extend_from_slice(&chunk);
        }
        // Only structures are cached: a mirror that returns garbage must
        // not poison the cache.
        let looks_right = body.starts_with(&[0x1f, 0x8b])
            || crate::structure::is_binary_cif(&body)
            || crate::structure::detect_format(&String::from_utf8_lossy(
                &body[..body.len().min(1 << 16)],
            ))
            .is_some();
        if !looks_right {
            return Err(mirror(
                "the mirror returned something that is not a structure file".into(),
            ));
        }
        match write_atomic(path, &body).await {
            Ok(()) => self.set_cache_problem(None),
            Err(e) => {
                tracing::warn!(path = %path.display(), error = %e, "cannot cache structure");
                self.set_cache_problem(Some(format!(
                    "fetch cache {}: cannot write {}: {e}",
                    self.config.cache_dir.display(),
                    path.display()
                )));
            }
        }
        Ok(Bytes::from(body))
    }
}

fn too_big(id: &StructureId, max: usize) -> Problem {
    Problem::new(
        StatusCode::PAYLOAD_TOO_LARGE,
        "structure-too-large",
        "Structure exceeds a limit",
        format!(
            "{} is larger than the fetch limit of {max} bytes",
            id.as_str()
        ),
    )
}

fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(c) = src {
        s.push_str(": ");
        s.push_str(&c.to_string());
        src = c.source();
    }
    s
}

/// Creates the cache folder and writes and removes a probe file in it.
fn probe_writable(dir: &std::path::Path) -> Result<(), String> {
    let probe = dir.join(format!(".probe-{}", std::process::id()));
    std::fs::create_dir_all(dir)
        .and_then(|()| std::fs::write(&probe, b"probe"))
        .and_then(|()| std::fs::remove_file(&probe))
        .map_err(|e| format!("fetch cache {}: {e}", dir.display()))
}

/// Writes via a temporary file and rename, so a crash never leaves a
/// truncated cache entry.
async fn write_atomic(path: &PathBuf, data: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        tokio::fs::create_dir_all(dir).await?;
    }
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    tokio::fs::write(&tmp, data).await?;
    tokio::fs::rename(&tmp, path).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cache_files_are_named_by_the_fetch_format() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let config = |format: FetchFormat| FetchConfig {
            pdb_template: format.pdb_template().into(),
            alphafold_template: String::new(),
            format,
            cache_dir: dir.to_path_buf(),
            offline: true,
            connect_timeout: Duration::from_secs(1),
            timeout: Duration::from_secs(1),
            max_bytes: 1,
        };
        let id = StructureId::parse("1bd2").unwrap();
        let path = |format| Fetcher::new(config(format)).unwrap().cache_path(&id);
        assert_eq!(path(FetchFormat::Mmcif), dir.join("1BD2.cif.gz"));
        assert_eq!(path(FetchFormat::Bcif), dir.join("1BD2.bcif"));
        let f = Fetcher::new(config(FetchFormat::Bcif)).unwrap();
        assert_eq!(f.url(&id), "https://models.rcsb.org/1BD2.bcif.gz");
    }

    #[test]
    fn ids_are_validated_strictly() {
        let ok = |s: &str| StructureId::parse(s).unwrap().as_str().to_string();
        assert_eq!(ok("5iy4"), "5IY4");
        assert_eq!(ok(" 1BD2 "), "1BD2");
        assert_eq!(ok("PDB_00005IY4"), "pdb_00005iy4");
        assert_eq!(ok("af-p69905-f1"), "AF-P69905-F1");
        for bad in [
            "",
            "5iy",
            "5iy44",
            "abcd",
            "../etc",
            "5iy/",
            "http://x/5iy4",
            "pdb_5iy4",
            "pdb_0000abcd",
            "AF-P69905-F2",
            "AF--F1",
            "5IY4.cif",
            "5i y4",
            "1ab\u{e9}",
        ] {
            assert!(StructureId::parse(bad).is_err(), "{bad:?} accepted");
        }
    }
}
