//! Service configuration: flags, each with a `PROT2PROT_*` environment
//! variable, and defaults that run on a laptop with the bundled models.

use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, ValueEnum};

use super::fetch::{FetchConfig, FetchFormat};
use crate::models::ModelArgs;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    Text,
    Json,
}

#[derive(Clone, Debug, Args)]
pub struct Config {
    /// Address to listen on.
    #[arg(long, env = "PROT2PROT_BIND", default_value = "127.0.0.1:8080")]
    pub bind: String,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Renders running at once (0 = one per 8 cores, at least one; see `workers`).
    #[arg(long, env = "PROT2PROT_WORKERS", default_value_t = 0)]
    pub render_workers: usize,
    /// Renders allowed to wait for a worker; beyond that requests get 503.
    #[arg(long, env = "PROT2PROT_QUEUE", default_value_t = 16)]
    pub queue: usize,
    /// Per-request deadline for queueing plus rendering, in milliseconds.
    #[arg(long, env = "PROT2PROT_DEADLINE_MS", default_value_t = 30_000)]
    pub deadline_ms: u64,
    /// Largest request body (uploads), in bytes.
    #[arg(long, env = "PROT2PROT_MAX_BODY_BYTES", default_value_t = 64 << 20)]
    pub max_body_bytes: usize,
    /// Largest decompressed structure, in bytes.
    #[arg(long, env = "PROT2PROT_MAX_STRUCTURE_BYTES", default_value_t = 512 << 20)]
    pub max_structure_bytes: usize,
    /// Most atoms in one frame.
    #[arg(long, env = "PROT2PROT_MAX_ATOMS", default_value_t = 2_000_000)]
    pub max_atoms: usize,
    /// Most frames (models) in one file.
    #[arg(long, env = "PROT2PROT_MAX_FRAMES", default_value_t = 1000)]
    pub max_frames: usize,
    /// Largest image size in pixels (renders are further limited to the sizes each model serves).
    #[arg(long, env = "PROT2PROT_MAX_SIZE", default_value_t = 2048)]
    pub max_size: u32,
    /// Bytes of finished PNGs kept in memory.
    #[arg(long, env = "PROT2PROT_CACHE_BYTES", default_value_t = 256 << 20)]
    pub cache_bytes: usize,
    /// Bytes of parsed structures kept in memory (new views of a recent structure skip parsing).
    #[arg(long, env = "PROT2PROT_STRUCTURE_CACHE_BYTES", default_value_t = 256 << 20)]
    pub structure_cache_bytes: usize,
    /// Most frames in one animation job.
    #[arg(long, env = "PROT2PROT_MAX_ANIMATION_FRAMES", default_value_t = 240)]
    pub max_animation_frames: usize,
    /// Most pixels in one animation job (size × size × frames).
    #[arg(long, env = "PROT2PROT_MAX_ANIMATION_PIXELS", default_value_t = 512 * 512 * 240)]
    pub max_animation_pixels: u64,
    /// Unfinished animation jobs allowed per client address.
    #[arg(long, env = "PROT2PROT_MAX_JOBS_PER_CLIENT", default_value_t = 2)]
    pub max_jobs_per_client: usize,
    /// Bytes of finished animations kept for download (oldest dropped first).
    #[arg(long, env = "PROT2PROT_JOB_RESULT_BYTES", default_value_t = 512 << 20)]
    pub job_result_bytes: usize,
    /// Seconds a finished animation is kept for download.
    #[arg(long, env = "PROT2PROT_JOB_RETENTION_S", default_value_t = 900)]
    pub job_retention_s: u64,
    /// File format to ask the mirrors for: mmcif, or bcif (BinaryCIF, smaller downloads); picks the default mirrors.
    #[arg(
        long,
        env = "PROT2PROT_FETCH_FORMAT",
        value_enum,
        default_value = "mmcif"
    )]
    pub fetch_format: FetchFormat,
    /// URL template for PDB IDs ({id}: canonical ID, {id_lower}: lower case) [default: https://files.rcsb.org/download/{id}.cif.gz, with --fetch-format bcif https://models.rcsb.org/{id}.bcif.gz].
    #[arg(long, env = "PROT2PROT_PDB_MIRROR")]
    pub pdb_mirror: Option<String>,
    /// URL template for AlphaFold DB IDs (AF-<UniProt>-F1) [default: https://alphafold.ebi.ac.uk/files/{id}-model_v4.cif, .bcif with --fetch-format bcif].
    #[arg(long, env = "PROT2PROT_ALPHAFOLD_MIRROR")]
    pub alphafold_mirror: Option<String>,
    /// Where fetched structures are cached (default ~/.cache/prot2prot/structures).
    #[arg(long, env = "PROT2PROT_FETCH_CACHE")]
    pub fetch_cache: Option<PathBuf>,
    /// Serve fetched structures from the cache only; never contact the mirror.
    #[arg(long, env = "PROT2PROT_OFFLINE")]
    pub offline: bool,
    /// Mirror connect timeout, in milliseconds.
    #[arg(long, env = "PROT2PROT_FETCH_CONNECT_MS", default_value_t = 5_000)]
    pub fetch_connect_ms: u64,
    /// Mirror total timeout per download, in milliseconds.
    #[arg(long, env = "PROT2PROT_FETCH_TIMEOUT_MS", default_value_t = 30_000)]
    pub fetch_timeout_ms: u64,
    /// Largest download, in bytes.
    #[arg(long, env = "PROT2PROT_FETCH_MAX_BYTES", default_value_t = 200 << 20)]
    pub fetch_max_bytes: usize,
    /// Time a client has to send the request line and headers (ms); slower
    /// clients are disconnected.
    #[arg(
        long,
        env = "PROT2PROT_HEADER_READ_TIMEOUT_MS",
        default_value_t = 10_000
    )]
    pub header_read_timeout_ms: u64,
    /// Time a client has to send the whole request body (ms); then 408.
    #[arg(long, env = "PROT2PROT_BODY_READ_TIMEOUT_MS", default_value_t = 60_000)]
    pub body_read_timeout_ms: u64,
    /// Open connections at most; further clients wait to be accepted.
    #[arg(long, env = "PROT2PROT_MAX_CONNECTIONS", default_value_t = 1024)]
    pub max_connections: usize,
    /// API keys, one per line (`#` comments): with it every `/v1/*` request
    /// needs `Authorization: Bearer <key>`; without it the service is open.
    #[arg(long, env = "PROT2PROT_API_KEYS_FILE")]
    pub api_keys_file: Option<PathBuf>,
    /// With --api-keys-file, also require a key for /metrics.
    #[arg(long, env = "PROT2PROT_PROTECT_METRICS")]
    pub protect_metrics: bool,
    /// Allowed CORS origins, comma-separated ("*" for any); none by default.
    #[arg(long, env = "PROT2PROT_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Option<Vec<String>>,
    /// Log format.
    #[arg(long, env = "PROT2PROT_LOG_FORMAT", value_enum, default_value = "text")]
    pub log_format: LogFormat,
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Config {
    /// Renders at once. Measured on 2 cores (scripts/bench_service.py, README):
    /// one render using both cores for its inference beats two renders of one
    /// core each, in latency and in throughput at concurrency 4 (22.4 vs 16.2
    /// renders/s, OpenVINO bf16). Larger machines get one worker per 8 cores,
    /// since one inference does not use many more threads well.
    pub fn workers(&self) -> usize {
        if self.render_workers > 0 {
            self.render_workers
        } else {
            cores().div_ceil(8)
        }
    }

    /// Intra-op threads per inference: the cores shared among the workers
    /// unless `--threads` says otherwise.
    pub fn threads(&self) -> usize {
        match self.model.session.intra_threads {
            0 => (cores() / self.workers()).max(1),
            n => n,
        }
    }

    pub fn job_limits(&self) -> super::jobs::Limits {
        super::jobs::Limits {
            max_frames: self.max_animation_frames,
            max_pixels: self.max_animation_pixels,
            per_client: self.max_jobs_per_client,
            result_bytes: self.job_result_bytes,
            retention: Duration::from_secs(self.job_retention_s),
        }
    }

    pub fn header_read_timeout(&self) -> Duration {
        Duration::from_millis(self.header_read_timeout_ms)
    }

    pub fn body_read_timeout(&self) -> Duration {
        Duration::from_millis(self.body_read_timeout_ms)
    }

    pub fn deadline(&self) -> Duration {
        Duration::from_millis(self.deadline_ms)
    }

    pub fn fetch_config(&self) -> FetchConfig {
        let cache_dir = self.fetch_cache.clone().unwrap_or_else(|| {
            std::env::var_os("HOME")
                .map(PathBuf::from)
                .unwrap_or_else(std::env::temp_dir)
                .join(".cache/prot2prot/structures")
        });
        FetchConfig {
            pdb_template: self
                .pdb_mirror
                .clone()
                .unwrap_or_else(|| self.fetch_format.pdb_template().into()),
            alphafold_template: self
                .alphafold_mirror
                .clone()
                .unwrap_or_else(|| self.fetch_format.alphafold_template().into()),
            format: self.fetch_format,
            cache_dir,
            offline: self.offline,
            connect_timeout: Duration::from_millis(self.fetch_connect_ms),
            timeout: Duration::from_millis(self.fetch_timeout_ms),
            max_bytes: self.fetch_max_bytes,
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Serve {
        #[command(flatten)]
        config: Config,
    }

    fn fetch(args: &[&str]) -> FetchConfig {
        let argv = std::iter::once("serve").chain(args.iter().copied());
        Serve::try_parse_from(argv).unwrap().config.fetch_config()
    }

    #[test]
    fn the_fetch_format_picks_the_default_mirrors_and_explicit_ones_win() {
        let c = fetch(&[]);
        assert_eq!(c.format, FetchFormat::Mmcif);
        assert_eq!(
            c.pdb_template,
            "https://files.rcsb.org/download/{id}.cif.gz"
        );
        assert!(c.alphafold_template.ends_with("-model_v4.cif"));
        let c = fetch(&["--fetch-format", "bcif"]);
        assert_eq!(c.format, FetchFormat::Bcif);
        assert_eq!(c.pdb_template, "https://models.rcsb.org/{id}.bcif.gz");
        assert!(c.alphafold_template.ends_with("-model_v4.bcif"));
        let c = fetch(&[
            "--fetch-format",
            "bcif",
            "--pdb-mirror",
            "http://m/{id}.bcif",
        ]);
        assert_eq!(c.pdb_template, "http://m/{id}.bcif");
        assert!(c.alphafold_template.ends_with("-model_v4.bcif"));
        assert!(Serve::try_parse_from(["serve", "--fetch-format", "pdb"]).is_err());
    }
}
