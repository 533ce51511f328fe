//! The HTTP service as a real process over real HTTP: renders from upload,
//! inline text, PDB ID through a local mirror, GET; every error status
//! with its problem+json body; ETag/304; metrics; the queue rejecting when
//! full; SIGTERM with a render in flight; schemathesis against the spec.

mod common;

use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::routing::get;

struct Server {
    child: Child,
    base: String,
}

impl Server {
    async fn start(extra: &[&str]) -> Server {
        Server::start_with(&common::test_models(), extra).await
    }

    /// A server on the models in `models`.
    async fn start_with(models: &std::path::Path, extra: &[&str]) -> Server {
        Server::launch(models, extra, None).await
    }

    /// With `log = Some((level, path))` the service logs at `level` to
    /// `path` (stdout) and `path.err` (stderr); otherwise nowhere.
    async fn launch(
        models: &std::path::Path,
        extra: &[&str],
        log: Option<(&str, &std::path::Path)>,
    ) -> Server {
        prot2prot::server::fetch::install_tls_provider();
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let mut cmd = Command::new(common::bin());
        cmd.arg("serve")
            .args(["--bind", &format!("127.0.0.1:{port}")])
            .args(["--models", models.to_str().unwrap()])
            .args(extra)
            .current_dir(common::root());
        match log {
            Some((level, path)) => cmd
                .env("PROT2PROT_LOG", level)
                .stdout(std::fs::File::create(path).unwrap())
                .stderr(std::fs::File::create(path.with_extension("err")).unwrap()),
            None => cmd.stdout(Stdio::null()).stderr(Stdio::null()),
        };
        let mut child = cmd.spawn().unwrap();
        let base = format!("http://127.0.0.1:{port}");
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(30) {
            if let Some(status) = child.try_wait().unwrap() {
                panic!("serve {extra:?} exited with {status}");
            }
            if let Ok(r) = reqwest::get(format!("{base}/healthz")).await
                && r.status() == 200
            {
                return Server { child, base };
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let _ = child.kill();
        let _ = child.wait();
        panic!("server did not come up on {base}");
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A local structure mirror serving ../shared/structures: `/ok/...` files,
/// `/slow/...` after 3 s, `/garbage/...` not a structure. Counts requests.
async fn mirror() -> (String, Arc<AtomicUsize>) {
    prot2prot::server::fetch::install_tls_provider();
    let hits = Arc::new(AtomicUsize::new(0));
    async fn ok(State(h): State<Arc<AtomicUsize>>, Path(p): Path<String>) -> (StatusCode, Vec<u8>) {
        h.fetch_add(1, Ordering::SeqCst);
        // Let concurrent requests pile up on the same download.
        tokio::time::sleep(Duration::from_millis(300)).await;
        match std::fs::read(common::structure(&p)) {
            Ok(b) if !p.contains("..") => (StatusCode::OK, b),
            _ => (StatusCode::NOT_FOUND, b"no such entry".to_vec()),
        }
    }
    async fn slow(Path(p): Path<String>) -> Vec<u8> {
        tokio::time::sleep(Duration::from_secs(3)).await;
        std::fs::read(common::structure(&p)).unwrap_or_default()
    }
    async fn garbage() -> &'static str {
        "<html><body>Service temporarily unavailable</body></html>"
    }
    let app = axum::Router::new()
        .route("/ok/{*p}", get(ok))
        .route("/slow/{*p}", get(slow))
        .route("/garbage/{*p}", get(garbage))
        .with_state(hits.clone());
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
    (format!("http://{addr}"), hits)
}

async fn problem(r: reqwest::Response, status: u16) -> serde_json::Value {
    assert_eq!(r.status().as_u16(), status, "{:?}", r.headers());
    assert_eq!(
        r.headers()["content-type"],
        "application/problem+json",
        "status {status}"
    );
    let body: serde_json::Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_eq!(body["status"], status);
    assert!(body["title"].as_str().is_some_and(|t| !t.is_empty()));
    assert!(
        body["detail"].as_str().is_some_and(|t| t.len() > 10),
        "{body}"
    );
    body
}

async fn metrics_text(c: &reqwest::Client, s: &Server) -> String {
    c.get(s.url("/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// The problem's `detail` names what it should.
fn assert_detail(p: &serde_json::Value, needle: &str) {
    let detail = p["detail"].as_str().unwrap_or_default();
    assert!(detail.contains(needle), "{needle:?} not in {p}");
}

/// GET `path` and its JSON body.
async fn get_json(c: &reqwest::Client, s: &Server, path: &str) -> serde_json::Value {
    c.get(s.url(path))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

/// The value of the first metric line starting with `prefix`.
fn metric(text: &str, prefix: &str) -> f64 {
    text.lines()
        .find(|l| l.starts_with(prefix))
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{prefix} missing in metrics:\n{text}"))
}

fn png_size(bytes: &[u8]) -> (u32, u32) {
    image::load_from_memory(bytes)
        .unwrap()
        .to_rgb8()
        .dimensions()
}

/// examples/5iy4.pdb (6099 atoms) as text.
fn example_pdb() -> String {
    std::fs::read_to_string(common::structure("examples/5iy4.pdb")).unwrap()
}

/// A server with its own local [`mirror`] as PDB mirror and a fresh fetch
/// cache. In `extra`, `{mirror}` stands for the mirror's base URL.
struct Mirrored {
    server: Server,
    cache: tempfile::TempDir,
    hits: Arc<AtomicUsize>,
}

async fn mirrored_server(extra: &[&str]) -> Mirrored {
    let (mirror, hits) = mirror().await;
    let cache = tempfile::tempdir().unwrap();
    let mut args = vec![
        "--pdb-mirror".to_string(),
        format!("{mirror}/ok/train/{{id_lower}}.cif.gz"),
        "--fetch-cache".to_string(),
        cache.path().to_str().unwrap().to_string(),
    ];
    args.extend(extra.iter().map(|a| a.replace("{mirror}", &mirror)));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let server = Server::start(&args).await;
    Mirrored {
        server,
        cache,
        hits,
    }
}

/// 1BD2 by ID through the mirror, test style, 256 px, fitted.
const ID_GET: &str = "/v1/render?pdb_id=1BD2&style=test&size=256&viewport=%7B%22fit%22%3Atrue%7D";

/// A multipart upload of examples/5iy4.pdb with options: test style, 256 px,
/// a fitted viewport and a color.
async fn upload_with_options(c: &reqwest::Client, s: &Server) -> reqwest::Response {
    let form = reqwest::multipart::Form::new()
        .part(
            "structure",
            reqwest::multipart::Part::bytes(example_pdb().into_bytes()).file_name("5iy4.pdb"),
        )
        .text(
            "options",
            r##"{"style": "test", "size": 256, "viewport": {"fit": true}, "color": "#33aa55"}"##,
        );
    c.post(s.url("/v1/render"))
        .multipart(form)
        .send()
        .await
        .unwrap()
}

/// examples/5iy4.pdb as inline text in a JSON body, asking for a 200 px sketch.
async fn inline_sketch(c: &reqwest::Client, s: &Server) -> reqwest::Response {
    let body = serde_json::json!({"structure": example_pdb(), "output": "sketch", "size": 200});
    c.post(s.url("/v1/render"))
        .json(&body)
        .send()
        .await
        .unwrap()
}

#[tokio::test]
async fn multipart_upload_with_options_renders_a_png_with_render_headers() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let r = upload_with_options(&c, &s).await;
    assert_eq!(r.status(), 200);
    let h = r.headers().clone();
    assert_eq!(h["content-type"], "image/png");
    assert_eq!(h["x-model-id"], "test-unet");
    assert_eq!(h["x-atom-count"], "6099");
    let vp = h["x-viewport"].to_str().unwrap();
    assert!(
        prot2prot::viewport::Viewport::parse(vp).is_ok() && !vp.contains("fit"),
        "{vp}"
    );
    assert!(
        h["x-render-time-ms"]
            .to_str()
            .unwrap()
            .parse::<f64>()
            .unwrap()
            > 0.0
    );
    assert!(h["etag"].to_str().unwrap().starts_with('"'));
    assert_eq!(png_size(&r.bytes().await.unwrap()), (256, 256));
}

#[tokio::test]
async fn inline_json_structure_renders_a_sketch_without_a_model() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let r = inline_sketch(&c, &s).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["x-model-id"], "sketch");
    assert_eq!(png_size(&r.bytes().await.unwrap()), (200, 200));
}

#[tokio::test]
async fn ids_are_fetched_once_through_their_mirror_into_the_disk_cache() {
    // AlphaFold IDs through their own template (the local mirror serves a
    // stand-in file for any ID).
    let m = mirrored_server(&[
        "--alphafold-mirror",
        "{mirror}/ok/train/1bd2.cif.gz?entry={id}",
    ])
    .await;
    let (s, c) = (&m.server, reqwest::Client::new());
    // PDB IDs: four concurrent requests, one download.
    let get = s.url(ID_GET);
    let reqs = (0..4).map(|_| c.get(&get).send());
    let rs = futures_util::future::join_all(reqs).await;
    for r in rs {
        assert_eq!(r.unwrap().status(), 200);
    }
    assert_eq!(
        m.hits.load(Ordering::SeqCst),
        1,
        "one download for concurrent requests"
    );
    assert!(
        m.cache.path().join("1BD2.cif.gz").is_file(),
        "cached on disk"
    );
    let r = c
        .get(s.url("/v1/render?pdb_id=af-p69905-f1&output=sketch&size=128"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(m.cache.path().join("AF-P69905-F1.cif.gz").is_file());
}

#[tokio::test]
async fn a_repeat_is_a_png_cache_hit_with_the_same_etag_and_if_none_match_gives_304() {
    let m = mirrored_server(&[]).await;
    let (s, c) = (&m.server, reqwest::Client::new());
    let get = s.url(ID_GET);
    assert_eq!(c.get(&get).send().await.unwrap().status(), 200);
    let r = c.get(&get).send().await.unwrap();
    assert_eq!(r.headers()["x-cache"], "hit");
    let etag = r.headers()["etag"].clone();
    let r = c
        .get(&get)
        .header("if-none-match", etag.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 304);
    assert_eq!(r.headers()["etag"], etag);
    // JSON body by ID gives the same image and ETag.
    let r = c
        .post(s.url("/v1/render"))
        .json(&serde_json::json!({"pdb_id": "1bd2", "style": "test", "size": 256, "viewport": "{\"fit\":true}"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["etag"], etag);
}

#[tokio::test]
async fn styles_readyz_and_metrics_report_the_test_models_backend() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let st: serde_json::Value = serde_json::from_slice(
        &c.get(s.url("/v1/styles"))
            .send()
            .await
            .unwrap()
            .bytes()
            .await
            .unwrap(),
    )
    .unwrap();
    assert_eq!(st["styles"][0]["style"], "test");
    // The test model records no bf16 tolerance: OpenVINO f32 serves it,
    // or the CPU EP where the plugin does not serve this CPU.
    let openvino = common::openvino_serves_this_cpu();
    let ep = if openvino { "openvino" } else { "cpu" };
    assert_eq!(
        st["styles"][0]["models"][0]["backend"],
        serde_json::json!({"ep": ep, "precision": "f32"})
    );
    let ready = c.get(s.url("/readyz")).send().await.unwrap();
    assert_eq!(ready.status(), 200);
    let ready: serde_json::Value = ready.json().await.unwrap();
    let m0 = &ready["models"][0];
    assert_eq!(
        (m0["ep"].as_str(), m0["precision"].as_str()),
        (Some(ep), Some("f32")),
        "{ready}"
    );
    assert_eq!(m0["reference"]["passed"], true, "{ready}");
    let why = if openvino {
        m0["fallbacks"][0]
            .as_str()
            .unwrap()
            .contains("no bf16 tolerance")
    } else {
        ready["openvino_unavailable"]
            .as_str()
            .is_some_and(|e| e.contains(common::NOT_SERVED_BY_OPENVINO))
    };
    assert!(why, "why the better backends were passed over: {ready}");
    let m = metrics_text(&c, &s).await;
    assert!(
        m.contains(&format!(
            r#"prot2prot_model_backend_info{{ep="{ep}",model="test-unet",precision="f32"}} 1"#
        )),
        "{m}"
    );
}

#[tokio::test]
async fn metrics_count_renders_304s_cache_hits_stages_and_fetches() {
    let m = mirrored_server(&[]).await;
    let (s, c) = (&m.server, reqwest::Client::new());
    // Seven 200s: a colorized upload, a sketch, 1BD2 fetched from the mirror
    // and rendered, four repeats of it from the PNG cache; then one 304.
    assert_eq!(upload_with_options(&c, s).await.status(), 200);
    assert_eq!(inline_sketch(&c, s).await.status(), 200);
    let mut etag = None;
    for _ in 0..5 {
        let r = c.get(s.url(ID_GET)).send().await.unwrap();
        assert_eq!(r.status(), 200);
        etag = Some(r.headers()["etag"].clone());
    }
    let r = c
        .get(s.url(ID_GET))
        .header("if-none-match", etag.unwrap())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 304);

    let m = metrics_text(&c, s).await;
    let value = |prefix: &str| metric(&m, prefix);
    assert!(value("prot2prot_http_requests_total{route=\"/v1/render\",status=\"200\"}") >= 7.0);
    assert_eq!(
        value("prot2prot_http_requests_total{route=\"/v1/render\",status=\"304\"}"),
        1.0
    );
    assert!(value("prot2prot_png_cache_hits_total") >= 2.0);
    assert!(value("prot2prot_render_stage_duration_seconds_count{stage=\"inference\"}") >= 2.0);
    assert!(value("prot2prot_render_stage_duration_seconds_count{stage=\"colorize\"}") >= 1.0);
    assert!(value("prot2prot_structure_fetches_total{result=\"mirror\"}") >= 1.0);
    assert!(m.contains("prot2prot_render_queue_depth"));
}

#[tokio::test]
async fn new_views_of_one_structure_parse_it_once() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let text = example_pdb();
    let render = |x: f32, hydrogens: bool| {
        let body = serde_json::json!({"structure": text, "style": "test", "size": 256,
            "viewport": {"euler": {"x": x}, "fit": true}, "hydrogens": hydrogens});
        c.post(s.url("/v1/render")).json(&body).send()
    };
    for x in [0.0, 10.0, 20.0] {
        let r = render(x, true).await.unwrap();
        assert_eq!(r.status(), 200);
        assert_eq!(
            r.headers()["x-cache"],
            "miss",
            "a new viewport is a new render"
        );
    }
    // Other filters: another parse.
    let r = render(0.0, false).await.unwrap();
    assert_eq!(r.status(), 200, "{:?}", r.text().await);
    let m = metrics_text(&c, &s).await;
    let value = |prefix: &str| metric(&m, prefix);
    assert_eq!(
        value(r#"prot2prot_structure_cache_total{result="hit"}"#),
        2.0
    );
    assert_eq!(
        value(r#"prot2prot_structure_cache_total{result="miss"}"#),
        2.0
    );
    assert_eq!(
        value(r#"prot2prot_render_stage_duration_seconds_count{stage="load"}"#),
        2.0
    );
}

#[tokio::test]
async fn malformed_requests_are_problem_json_400_404_415() {
    let m = mirrored_server(&[]).await;
    let (s, c) = (&m.server, reqwest::Client::new());
    let post = |v: serde_json::Value| c.post(s.url("/v1/render")).json(&v).send();

    // 400: unreadable structure, malformed JSON, missing source.
    problem(
        post(serde_json::json!({"structure": "hello world", "style": "test", "size": 256}))
            .await
            .unwrap(),
        400,
    )
    .await;
    let r = c
        .post(s.url("/v1/render"))
        .header("content-type", "application/json")
        .body("{")
        .send()
        .await
        .unwrap();
    problem(r, 400).await;
    problem(
        post(serde_json::json!({"style": "test"})).await.unwrap(),
        400,
    )
    .await;
    // 404: unknown ID at the mirror; unknown endpoint.
    let b = problem(
        c.get(s.url("/v1/render?pdb_id=9ZZZ&style=test&size=256"))
            .send()
            .await
            .unwrap(),
        404,
    )
    .await;
    assert!(b["detail"].as_str().unwrap().contains("9ZZZ"));
    problem(c.get(s.url("/v2/nothing")).send().await.unwrap(), 404).await;
    // 415: wrong media type.
    let r = c
        .post(s.url("/v1/render"))
        .header("content-type", "text/plain")
        .body("ATOM")
        .send()
        .await
        .unwrap();
    problem(r, 415).await;
}

#[tokio::test]
async fn a_body_over_the_limit_is_413_problem_json_before_it_is_read() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let s = Server::start(&["--max-body-bytes", "200000"]).await;
    // Declared by Content-Length, the body is refused before it is read; a
    // client still uploading would see a closed socket, so this request sends
    // only the head (raw TCP) and reads the answer.
    let addr = s
        .url("")
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string();
    let mut tcp = tokio::net::TcpStream::connect(&addr).await.unwrap();
    let head = format!(
        "POST /v1/render HTTP/1.1\r\nhost: {addr}\r\ncontent-type: application/json\r\n\
         content-length: 5000000\r\nconnection: close\r\n\r\n"
    );
    tcp.write_all(head.as_bytes()).await.unwrap();
    let mut raw = Vec::new();
    tcp.read_to_end(&mut raw).await.unwrap();
    let text = String::from_utf8_lossy(&raw);
    assert!(text.starts_with("HTTP/1.1 413"), "{text}");
    assert!(text.contains("application/problem+json"), "{text}");
    assert!(text.contains("the limit is 200000 bytes"), "{text}");
}

#[tokio::test]
async fn invalid_options_and_ids_are_422_invalid_options() {
    let m = mirrored_server(&[]).await;
    let (s, c) = (&m.server, reqwest::Client::new());
    // 422: invalid options of every kind, and IDs that are not IDs.
    for q in [
        "pdb_id=../../etc/passwd",
        "pdb_id=http%3A%2F%2Fevil%2F1abc",
        "pdb_id=1BD2&style=nope",
        "pdb_id=1BD2&style=test&size=100",
        "pdb_id=1BD2&style=test&size=256&viewport=%7B%22dist%22%3A0%7D",
        "pdb_id=1BD2&style=test&size=256&viewport=%7B%22rotation%22%3A%5B%5B2%2C0%2C0%5D%2C%5B0%2C1%2C0%5D%2C%5B0%2C0%2C1%5D%5D%7D",
        "pdb_id=1BD2&style=test&size=256&color=red",
        "pdb_id=1BD2&style=test&size=256&color_strength=0.4",
        "pdb_id=1BD2&style=test&size=256&frame=7",
        "pdb_id=1BD2&bogus=1",
    ] {
        let b = problem(
            c.get(s.url(&format!("/v1/render?{q}")))
                .send()
                .await
                .unwrap(),
            422,
        )
        .await;
        assert_eq!(b["type"], "/problems/invalid-options", "{q}: {b}");
    }
}

#[tokio::test]
async fn a_down_slow_or_garbage_mirror_is_502_with_retry_after_and_not_cached() {
    let (mirror, _) = mirror().await;
    let c = reqwest::Client::new();
    for (template, extra) in [
        ("http://127.0.0.1:9/{id}.cif.gz".to_string(), None),
        (
            format!("{mirror}/slow/train/{{id_lower}}.cif.gz"),
            Some("1000"),
        ),
        (format!("{mirror}/garbage/train/{{id_lower}}.cif.gz"), None),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let mut args = vec![
            "--pdb-mirror",
            &template,
            "--fetch-cache",
            dir.path().to_str().unwrap(),
        ];
        if let Some(ms) = extra {
            args.extend(["--fetch-timeout-ms", ms]);
        }
        let bad = Server::start(&args).await;
        let r = c
            .get(bad.url("/v1/render?pdb_id=1BD2&style=test&size=256"))
            .send()
            .await
            .unwrap();
        assert!(r.headers().contains_key("retry-after"));
        problem(r, 502).await;
        assert!(
            !dir.path().join("1BD2.cif.gz").exists(),
            "a failed fetch is not cached"
        );
    }
}

#[tokio::test]
async fn offline_mode_serves_only_the_cache() {
    let cache = tempfile::tempdir().unwrap();
    std::fs::copy(
        common::structure("train/1bd2.cif.gz"),
        cache.path().join("1BD2.cif.gz"),
    )
    .unwrap();
    let s = Server::start(&["--offline", "--fetch-cache", cache.path().to_str().unwrap()]).await;
    let c = reqwest::Client::new();
    let r = c
        .get(s.url("/v1/render?pdb_id=1bd2&style=test&size=256"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let b = problem(
        c.get(s.url("/v1/render?pdb_id=5IY4&style=test&size=256"))
            .send()
            .await
            .unwrap(),
        404,
    )
    .await;
    assert!(b["detail"].as_str().unwrap().contains("offline"), "{b}");
}

#[tokio::test]
async fn a_full_queue_rejects_fast_with_retry_after() {
    let s = Server::start(&["--render-workers", "1", "--queue", "0"]).await;
    let c = reqwest::Client::new();
    let text = example_pdb();
    // Distinct requests (no cache hits), each heavy enough to overlap.
    let reqs = (0..6).map(|i| {
        c.post(s.url("/v1/render"))
            .json(&serde_json::json!({
                "structure": text, "style": "test", "size": 1024,
                "color": "#ff0000", "color_blend": 24,
                "viewport": {"euler": {"x": i * 10}},
            }))
            .send()
    });
    let rs = futures_util::future::join_all(reqs).await;
    let mut ok = 0;
    let mut rejected = 0;
    for r in rs {
        let r = r.unwrap();
        match r.status().as_u16() {
            200 => ok += 1,
            503 => {
                assert!(r.headers().contains_key("retry-after"));
                let b = problem(r, 503).await;
                assert_eq!(b["type"], "/problems/queue-full");
                rejected += 1;
            }
            other => panic!("unexpected status {other}"),
        }
    }
    assert!(ok >= 1 && rejected >= 1, "ok {ok}, rejected {rejected}");
}

#[tokio::test]
async fn sigterm_finishes_the_render_in_flight_then_exits() {
    let mut s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let text = example_pdb();
    let req = c
        .post(s.url("/v1/render"))
        .json(&serde_json::json!({
            "structure": text, "style": "test", "size": 1024,
            "color": "#ff0000", "color_blend": 32,
        }))
        .send();
    let pending = tokio::spawn(req);
    tokio::time::sleep(Duration::from_millis(300)).await;
    let pid = s.child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let r = pending.await.unwrap().unwrap();
    assert_eq!(r.status(), 200, "the in-flight render completes");
    assert_eq!(png_size(&r.bytes().await.unwrap()), (1024, 1024));
    let t = Instant::now();
    loop {
        if let Some(status) = s.child.try_wait().unwrap() {
            assert!(status.success(), "{status}");
            break;
        }
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "did not exit after SIGTERM"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(
        reqwest::get(s.url("/healthz")).await.is_err(),
        "stopped accepting"
    );
}

/// The service serves openapi.yaml; Schemathesis (PyPI) checks the
/// responses against it, bounded in examples and time.
#[tokio::test]
async fn serves_openapi_yaml_and_responses_match_it() {
    // Animation jobs it starts stay tiny.
    let m = mirrored_server(&[
        "--max-animation-frames",
        "4",
        "--max-animation-pixels",
        "300000",
    ])
    .await;
    let s = &m.server;
    let spec = reqwest::get(s.url("/openapi.yaml"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(spec.starts_with("openapi: 3.1.0"));
    let st = common::root().join(".venv/bin/schemathesis");
    // Its cache (.schemathesis/) goes to a scratch folder, not the repository.
    let scratch = tempfile::tempdir().unwrap();
    let out = tokio::process::Command::new(st)
        .current_dir(scratch.path())
        .arg("run")
        .arg(common::root().join("openapi.yaml"))
        .args(["--url", &s.base])
        .args(["--max-examples", "15", "--checks", "not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance,response_headers_conformance"])
        .args(["--request-timeout", "20", "--max-response-time", "20"])
        .args(["--seed", "1", "--no-color"])
        .env("SCHEMATHESIS_HOOKS", "")
        .output();
    let out = tokio::time::timeout(Duration::from_secs(300), out)
        .await
        .expect("schemathesis finished within 5 minutes")
        .expect("schemathesis runs (make setup installs it)");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "schemathesis found problems:\n{text}");
}

async fn start_animation(
    c: &reqwest::Client,
    s: &Server,
    animation: serde_json::Value,
    format: &str,
) -> reqwest::Response {
    let body = serde_json::json!({"structure": example_pdb(), "style": "test", "size": 64,
        "viewport": {"fit": true}, "animation": animation, "format": format});
    c.post(s.url("/v1/animations"))
        .json(&body)
        .send()
        .await
        .unwrap()
}

/// Starts an animation that must be accepted; returns its Location.
async fn submit(
    c: &reqwest::Client,
    s: &Server,
    animation: serde_json::Value,
    format: &str,
) -> String {
    let r = start_animation(c, s, animation, format).await;
    assert_eq!(r.status(), 202);
    r.headers()["location"].to_str().unwrap().to_string()
}

async fn wait_done(c: &reqwest::Client, s: &Server, location: &str) -> serde_json::Value {
    let t = Instant::now();
    loop {
        let st: serde_json::Value = c
            .get(s.url(location))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if st["state"] != "queued" && st["state"] != "running" {
            return st;
        }
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "job did not finish: {st}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test]
async fn an_animation_job_runs_reports_progress_and_serves_its_file() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let location = submit(
        &c,
        &s,
        serde_json::json!({"kind": "turntable", "frames": 5}),
        "gif",
    )
    .await;
    let first: serde_json::Value = c
        .get(s.url(&location))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(first["frames_total"], 5);
    let st = wait_done(&c, &s, &location).await;
    assert_eq!(st["state"], "done", "{st}");
    assert_eq!(st["frames_done"], 5);
    let r = c
        .get(s.url(st["result"].as_str().unwrap()))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "image/gif");
    let bytes = r.bytes().await.unwrap();
    let mut dec = gif::DecodeOptions::new()
        .read_info(std::io::Cursor::new(bytes))
        .unwrap();
    let mut n = 0;
    while dec.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    assert_eq!(n, 5, "the file holds every planned frame");
    // Deleting forgets it.
    assert_eq!(
        c.delete(s.url(&location)).send().await.unwrap().status(),
        204
    );
    assert_eq!(c.get(s.url(&location)).send().await.unwrap().status(), 404);
}

#[tokio::test]
async fn a_cancelled_animation_stops_and_has_no_result() {
    let s = Server::start(&["--max-jobs-per-client", "1"]).await;
    let c = reqwest::Client::new();
    let location = submit(
        &c,
        &s,
        serde_json::json!({"kind": "rock", "frames": 200}),
        "apng",
    )
    .await;
    // Its result is not there before it finishes.
    let early = c
        .get(s.url(&format!("{location}/result")))
        .send()
        .await
        .unwrap();
    assert_eq!(early.status(), 409);
    // One unfinished job per client (this server's limit): a second is refused.
    let second = start_animation(
        &c,
        &s,
        serde_json::json!({"kind": "still", "frames": 1}),
        "gif",
    )
    .await;
    let p = problem(second, 429).await;
    assert_detail(&p, "--max-jobs-per-client");
    assert_eq!(
        c.delete(s.url(&location)).send().await.unwrap().status(),
        204
    );
    assert_eq!(c.get(s.url(&location)).send().await.unwrap().status(), 404);
    assert_eq!(
        c.get(s.url(&format!("{location}/result")))
            .send()
            .await
            .unwrap()
            .status(),
        404
    );
}

#[tokio::test]
async fn animation_limits_are_4xx_naming_the_limit() {
    let s = Server::start(&[
        "--max-animation-frames",
        "10",
        "--max-animation-pixels",
        "100000",
    ])
    .await;
    let c = reqwest::Client::new();
    let r = start_animation(
        &c,
        &s,
        serde_json::json!({"kind": "turntable", "frames": 11}),
        "gif",
    )
    .await;
    let p = problem(r, 422).await;
    assert_detail(&p, "--max-animation-frames");
    // 64 × 64 × 30 > 100 000 pixels.
    let r = start_animation(
        &c,
        &s,
        serde_json::json!({"kind": "still", "frames": 1}),
        "gif",
    )
    .await;
    assert_eq!(r.status(), 202);
    let body = serde_json::json!({"structure": example_pdb(), "style": "test", "size": 256,
        "animation": {"kind": "turntable", "frames": 2}});
    let p = problem(
        c.post(s.url("/v1/animations"))
            .json(&body)
            .send()
            .await
            .unwrap(),
        422,
    )
    .await;
    assert_detail(&p, "--max-animation-pixels");
    let p = problem(
        start_animation(&c, &s, serde_json::json!({"kind": "spin"}), "gif").await,
        422,
    )
    .await;
    assert_detail(&p, "kind");
}

#[tokio::test]
async fn an_animation_of_an_unreadable_structure_fails_with_the_reason() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let body = serde_json::json!({"structure": "not a structure at all", "style": "test", "size": 64,
        "animation": {"kind": "turntable", "frames": 3}});
    let r = c
        .post(s.url("/v1/animations"))
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let st = wait_done(&c, &s, &location).await;
    assert_eq!(st["state"], "failed", "{st}");
    assert!(
        st["error"].as_str().unwrap().contains("not a PDB or mmCIF"),
        "{st}"
    );
    // Its result is the problem, as problem+json.
    let p = problem(
        c.get(s.url(&format!("{location}/result")))
            .send()
            .await
            .unwrap(),
        400,
    )
    .await;
    assert_detail(&p, "not a PDB or mmCIF");
}

#[tokio::test]
async fn an_animation_can_be_uploaded_as_multipart() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let form = |options: &str| {
        reqwest::multipart::Form::new()
            .part(
                "structure",
                reqwest::multipart::Part::bytes(example_pdb().into_bytes()).file_name("5iy4.pdb"),
            )
            .text("options", options.to_string())
    };
    let opts = r#"{"style": "test", "size": 64, "animation": {"kind": "zoom", "frames": 3}, "format": "zip"}"#;
    let r = c
        .post(s.url("/v1/animations"))
        .multipart(form(opts))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let st = wait_done(&c, &s, &location).await;
    assert_eq!(
        (st["state"].as_str(), st["frames_done"].as_u64()),
        (Some("done"), Some(3)),
        "{st}"
    );
    let r = c
        .get(s.url(&format!("{location}/result")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["content-type"], "application/zip");
    // The structure is the file part, not an options field.
    let both = r#"{"style": "test", "pdb_id": "1abc"}"#;
    let p = problem(
        c.post(s.url("/v1/animations"))
            .multipart(form(both))
            .send()
            .await
            .unwrap(),
        400,
    )
    .await;
    assert_detail(&p, "`structure` part");
    // A misspelt field is named with its path.
    let bad = r#"{"style": "test", "animation": {"kinds": "zoom"}}"#;
    let p = problem(
        c.post(s.url("/v1/animations"))
            .multipart(form(bad))
            .send()
            .await
            .unwrap(),
        422,
    )
    .await;
    assert_detail(&p, "animation");
}

/// examples/5iy4.pdb inline with the test style at 256 px from 200 Å, plus
/// `extra` options, with an optional Accept header.
async fn render_5iy4(
    c: &reqwest::Client,
    s: &Server,
    extra: serde_json::Value,
    accept: Option<&str>,
) -> reqwest::Response {
    let mut body = serde_json::json!({"structure": example_pdb(), "style": "test", "size": 256,
        "viewport": {"dist": 200}});
    for (k, v) in extra.as_object().unwrap() {
        body[k] = v.clone();
    }
    let mut req = c.post(s.url("/v1/render")).json(&body);
    if let Some(a) = accept {
        req = req.header("accept", a);
    }
    req.send().await.unwrap()
}

/// The same view sketched here, with `layers`.
fn sketch_5iy4(layers: &prot2prot::sketch::Layers) -> prot2prot::sketch::Sketch {
    let s = example_structure();
    let v = prot2prot::viewport::Viewport::parse(r#"{"dist": 200}"#).unwrap();
    prot2prot::pipeline::sketch(
        &s,
        0,
        &v,
        256,
        prot2prot::sketch::SketchMode::Precise,
        layers,
    )
    .unwrap()
    .sketch
}

fn example_structure() -> prot2prot::structure::Structure {
    prot2prot::structure::Structure::from_bytes(
        example_pdb().as_bytes(),
        "5iy4.pdb",
        &Default::default(),
        &Default::default(),
    )
    .unwrap()
}

async fn image_of(r: reqwest::Response, media_type: &str) -> image::DynamicImage {
    assert_eq!(r.status(), 200, "{:?}", r.headers());
    assert_eq!(r.headers()["content-type"], media_type);
    assert_eq!(r.headers()["vary"], "accept");
    image::load_from_memory(&r.bytes().await.unwrap()).unwrap()
}

#[tokio::test]
async fn the_format_option_or_accept_picks_png_webp_or_jpeg_and_keys_the_cache() {
    let m = mirrored_server(&[]).await;
    let (s, c) = (&m.server, reqwest::Client::new());
    use serde_json::json;
    let png_r = render_5iy4(&c, s, json!({}), None).await;
    let png_etag = png_r.headers()["etag"].clone();
    let png = image_of(png_r, "image/png").await.to_rgb8();
    // WebP is lossless: the same pixels, under its own ETag; a repeat is
    // a cache hit of the WebP.
    let webp_r = render_5iy4(&c, s, json!({"format": "webp"}), None).await;
    assert_ne!(webp_r.headers()["etag"], png_etag);
    let webp_etag = webp_r.headers()["etag"].clone();
    assert_eq!(image_of(webp_r, "image/webp").await.to_rgb8(), png);
    let again = render_5iy4(&c, s, json!({}), Some("image/webp")).await;
    assert_eq!(
        (&again.headers()["x-cache"], &again.headers()["etag"]),
        (
            &reqwest::header::HeaderValue::from_static("hit"),
            &webp_etag
        )
    );
    assert_eq!(image_of(again, "image/webp").await.to_rgb8(), png);
    // JPEG by Accept, quality 90 by default: close to the PNG; a lower
    // quality is smaller and another cache entry.
    let jpeg = image_of(
        render_5iy4(&c, s, json!({}), Some("image/jpeg")).await,
        "image/jpeg",
    )
    .await
    .to_rgb8();
    let mean_diff = jpeg
        .as_raw()
        .iter()
        .zip(png.as_raw())
        .map(|(a, b)| a.abs_diff(*b) as f64)
        .sum::<f64>()
        / png.as_raw().len() as f64;
    // (The test model's output is high-frequency noise, JPEG's worst case.)
    assert!(0.0 < mean_diff && mean_diff < 10.0, "{mean_diff}");
    let size = |r: reqwest::Response| async move {
        assert_eq!(r.headers()["content-type"], "image/jpeg");
        r.bytes().await.unwrap().len()
    };
    let q20 = size(render_5iy4(&c, s, json!({"format": "jpeg", "quality": 20}), None).await).await;
    let q95 = size(render_5iy4(&c, s, json!({"format": "jpeg", "quality": 95}), None).await).await;
    assert!(q20 * 2 < q95, "{q20} vs {q95}");
    // The option wins over Accept; wildcards give PNG.
    for (extra, accept, media_type) in [
        (json!({"format": "png"}), "image/jpeg", "image/png"),
        (json!({}), "image/*", "image/png"),
        (json!({}), "*/*", "image/png"),
        (json!({}), "image/png;q=0.2, image/jpeg;q=0.9", "image/jpeg"),
    ] {
        let r = render_5iy4(&c, s, extra, Some(accept)).await;
        assert_eq!(r.headers()["content-type"], media_type, "{accept}");
    }
    // GET carries them too.
    let r = c
        .get(s.url(&format!("{ID_GET}&format=jpeg&quality=50")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["content-type"], "image/jpeg");
    // Nothing acceptable: 406; quality off JPEG or out of range: 422.
    let p = problem(render_5iy4(&c, s, json!({}), Some("text/html")).await, 406).await;
    assert_detail(&p, "image/png, image/webp, image/jpeg");
    let p = problem(
        render_5iy4(&c, s, json!({"format": "png", "quality": 80}), None).await,
        422,
    )
    .await;
    assert_detail(&p, "applies to JPEG only");
    let p = problem(
        render_5iy4(&c, s, json!({"quality": 80}), Some("image/webp")).await,
        422,
    )
    .await;
    assert_detail(&p, "quality");
    let p = problem(
        render_5iy4(&c, s, json!({"format": "jpeg", "quality": 0}), None).await,
        422,
    )
    .await;
    assert_detail(&p, "between 1 and 100");
    let p = problem(
        render_5iy4(&c, s, json!({"format": "gif"}), None).await,
        422,
    )
    .await;
    assert_detail(&p, r#"format: expected one of png, webp, jpeg, got "gif""#);
}

#[tokio::test]
async fn a_transparent_background_takes_its_alpha_from_the_sketch_coverage() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    use serde_json::json;
    let opaque = image_of(render_5iy4(&c, &s, json!({}), None).await, "image/png")
        .await
        .to_rgb8();
    let img = image_of(
        render_5iy4(&c, &s, json!({"background": "transparent"}), None).await,
        "image/png",
    )
    .await;
    assert!(
        matches!(img, image::DynamicImage::ImageRgba8(_)),
        "{:?}",
        img.color()
    );
    let rgba = img.to_rgba8();
    let layers = prot2prot::sketch::Layers {
        coverage: true,
        ..Default::default()
    };
    let coverage = sketch_5iy4(&layers).coverage.unwrap();
    let mut partial = 0;
    for ((t, a), o) in rgba.pixels().zip(coverage.pixels()).zip(opaque.pixels()) {
        // The alpha is the sketch's coverage, and over white a covered
        // pixel is the opaque render again (to a level of rounding) unless
        // the render is darker than white allows there (then black).
        assert_eq!(t.0[3], a.0[0]);
        let alpha = t.0[3] as f32 / 255.0;
        for k in (0..3).filter(|_| alpha > 0.0) {
            let back = t.0[k] as f32 * alpha + 255.0 * (1.0 - alpha);
            if o.0[k] as f32 >= 255.0 * (1.0 - alpha) {
                assert!(
                    (back - o.0[k] as f32).abs() <= 1.0,
                    "{t:?} over white vs {o:?}"
                );
            } else {
                assert_eq!(t.0[k], 0, "{t:?} for {o:?}");
            }
        }
        partial += (0 < t.0[3] && t.0[3] < 255) as usize;
    }
    assert!(partial > 100, "anti-aliased edges: {partial}");
    // WebP carries the same alpha; JPEG has none.
    let webp = image_of(
        render_5iy4(
            &c,
            &s,
            json!({"background": "transparent", "format": "webp"}),
            None,
        )
        .await,
        "image/webp",
    )
    .await;
    assert_eq!(webp.to_rgba8(), rgba);
    let p = problem(
        render_5iy4(
            &c,
            &s,
            json!({"background": "transparent", "format": "jpeg"}),
            None,
        )
        .await,
        422,
    )
    .await;
    assert_detail(&p, "no alpha channel");
    let p = problem(
        render_5iy4(
            &c,
            &s,
            json!({"background": "transparent"}),
            Some("image/jpeg"),
        )
        .await,
        406,
    )
    .await;
    assert_detail(&p, "transparent background needs alpha");
    let r = render_5iy4(
        &c,
        &s,
        json!({"background": "transparent"}),
        Some("image/jpeg, */*;q=0.1"),
    )
    .await;
    assert_eq!(r.headers()["content-type"], "image/png");
    let p = problem(
        render_5iy4(
            &c,
            &s,
            json!({"background": "transparent", "output": "sketch"}),
            None,
        )
        .await,
        422,
    )
    .await;
    assert_detail(&p, "output render");
    // Animations are opaque.
    let body = serde_json::json!({"structure": example_pdb(), "style": "test", "size": 64,
        "background": "transparent", "animation": {"kind": "still"}});
    let r = c
        .post(s.url("/v1/animations"))
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_detail(&problem(r, 422).await, "background");
}

/// Sizes other than a model's own (above, and below by downscaling) are
/// served where the manifest's measured SSIM admits them, refused with 422
/// where it does not, and listed in /v1/styles.
#[tokio::test]
async fn scaled_sizes_follow_the_measured_quality() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&common::test_models(), dir.path());
    let path = dir.path().join("manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let entry = &mut manifest["models"][0];
    entry["sizes"] = serde_json::json!([512]);
    entry["scaling"] = serde_json::json!({"multiple_of": 256, "min_ssim": 0.8});
    entry["quality"] = serde_json::json!({"by_size": {
        "256": {"ssim": 0.82}, "512": {"ssim": 0.9}, "1024": {"ssim": 0.85}, "2048": {"ssim": 0.7}}});
    std::fs::write(&path, manifest.to_string()).unwrap();
    let s = Server::start_with(dir.path(), &[]).await;
    let c = reqwest::Client::new();
    use serde_json::json;
    // A scaled size is the listed size's render, resampled.
    let listed = image_of(
        render_5iy4(&c, &s, json!({"size": 512}), None).await,
        "image/png",
    )
    .await;
    for size in [256u32, 768, 1024] {
        let img = image_of(
            render_5iy4(&c, &s, json!({"size": size}), None).await,
            "image/png",
        )
        .await;
        let want = prot2prot::pipeline::resize(listed.to_rgb8(), size).unwrap();
        assert!(
            img.to_rgb8() == want,
            "{size}² is not the 512² render resampled"
        );
    }
    // 1536 lies between 1024 (0.85) and 2048 (0.7): the worse is below 0.8.
    let p = problem(render_5iy4(&c, &s, json!({"size": 1536}), None).await, 422).await;
    assert_detail(&p, "measured at 2048² (SSIM 0.700");
    let p = problem(render_5iy4(&c, &s, json!({"size": 640}), None).await, 422).await;
    assert_detail(&p, "steps of 256");
    let st = get_json(&c, &s, "/v1/styles").await;
    let style = &st["styles"][0];
    assert_eq!(style["sizes"], json!([256, 512, 768, 1024]), "{st}");
    assert_eq!(style["scaled_sizes"], json!([256, 768, 1024]), "{st}");
    assert_eq!(style["ssim_by_size"]["2048"], 0.7, "{st}");
    assert_eq!(style["models"][0]["scaling"]["min_ssim"], 0.8, "{st}");
}

/// A style with a floor shadow (the test model renamed chalk_shadow):
/// outside the molecule the alpha is the render's darkness, in black.
#[tokio::test]
async fn a_floor_shadow_stays_as_partial_black_outside_the_molecule() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&common::test_models(), dir.path());
    let manifest = dir.path().join("manifest.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(
        &manifest,
        text.replace(r#""style": "test""#, r#""style": "chalk_shadow""#),
    )
    .unwrap();
    let s = Server::start_with(dir.path(), &[]).await;
    let c = reqwest::Client::new();
    use serde_json::json;
    let opaque = image_of(
        render_5iy4(&c, &s, json!({"style": "chalk_shadow"}), None).await,
        "image/png",
    )
    .await
    .to_rgb8();
    let rgba = image_of(
        render_5iy4(
            &c,
            &s,
            json!({"style": "chalk_shadow", "background": "transparent"}),
            None,
        )
        .await,
        "image/png",
    )
    .await
    .to_rgba8();
    let layers = prot2prot::sketch::Layers {
        coverage: true,
        ..Default::default()
    };
    let coverage = sketch_5iy4(&layers).coverage.unwrap();
    let mut shadowed = 0;
    for ((t, a), o) in rgba.pixels().zip(coverage.pixels()).zip(opaque.pixels()) {
        if a.0[0] > 0 {
            assert_eq!(t.0[3], a.0[0], "inside, the coverage rules");
        } else {
            let luminance =
                0.2126 * o.0[0] as f32 + 0.7152 * o.0[1] as f32 + 0.0722 * o.0[2] as f32;
            let want = (255.0 - luminance).round() as i32;
            assert_eq!(t.0[..3], [0, 0, 0]);
            assert!((t.0[3] as i32 - want).abs() <= 1, "{t:?} for {o:?}");
            shadowed += (t.0[3] > 0) as usize;
        }
    }
    assert!(
        shadowed > 0,
        "the test model's background is not pure white"
    );
}

#[tokio::test]
async fn colors_tint_only_their_selections_and_bad_selectors_name_the_field() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    use serde_json::json;
    let plain = image_of(render_5iy4(&c, &s, json!({}), None).await, "image/png")
        .await
        .to_rgb8();
    let entries = json!([{"chains": ["A"], "color": "#ff0000", "strength": 1, "blend": 0}]);
    let r = render_5iy4(&c, &s, json!({"colors": entries}), None).await;
    let etag = r.headers()["etag"].clone();
    let tinted = image_of(r, "image/png").await.to_rgb8();
    // Chain A's mask, drawn here.
    let structure = example_structure();
    let selections = prot2prot::selection::Selections {
        color_by: None,
        colors: prot2prot::selection::parse_colors(&entries).unwrap(),
    };
    let groups = selections.resolve(&structure.frames[0]).unwrap().unwrap();
    let layers = prot2prot::sketch::Layers {
        groups: Some(prot2prot::sketch::Groups {
            of_atom: &groups.of_atom,
            count: groups.tints.len(),
        }),
        ..Default::default()
    };
    let mask = sketch_5iy4(&layers).masks.remove(0);
    let (mut inside, mut changed) = (0, 0);
    for ((t, p), m) in tinted.pixels().zip(plain.pixels()).zip(mask.pixels()) {
        if m.0[0] == 0 {
            assert_eq!(t, p, "no tint outside chain A (blend 0)");
        } else {
            inside += 1;
            changed += (t != p) as usize;
        }
    }
    assert!(
        inside > 1000 && changed * 2 > inside,
        "{changed} of {inside}"
    );
    // The same entries as JSON text (as GET sends them) are the same image.
    let r = render_5iy4(&c, &s, json!({"colors": entries.to_string()}), None).await;
    assert_eq!(r.headers()["etag"], etag);
    // color_by chain, under entries, in a multipart options part.
    let form = reqwest::multipart::Form::new()
        .part(
            "structure",
            reqwest::multipart::Part::bytes(example_pdb().into_bytes()).file_name("5iy4.pdb"),
        )
        .text(
            "options",
            json!({"style": "test", "size": 256, "viewport": {"dist": 200}, "color_by": "chain",
                "colors": [{"elements": ["N"], "color": "#000"}], "format": "webp"})
            .to_string(),
        );
    let r = c
        .post(s.url("/v1/render"))
        .multipart(form)
        .send()
        .await
        .unwrap();
    let by_chain = image_of(r, "image/webp").await.to_rgb8();
    assert_ne!(by_chain, plain);
    // Bad selectors: 422 naming the entry and field, never a 500.
    for (colors, needle) in [
        (
            json!([{"chains": ["A"], "color": "#fff"}, {"residues": "B10", "color": "#fff"}]),
            r#"colors[1].residues: expected CHAIN:START-END, got \"B10\""#,
        ),
        (
            json!([{"chains": ["Z"], "color": "#fff"}]),
            r#"colors[0].chains: chain \"Z\" is not among"#,
        ),
        (
            json!([{"chains": ["A"], "elements": ["C"], "color": "#fff"}]),
            "colors[0]: give exactly one of",
        ),
        (
            json!([{"elements": ["C"], "color": "#ggg"}]),
            "colors[0].color",
        ),
        (json!("[{"), "colors is not valid JSON"),
    ] {
        let p = problem(
            render_5iy4(&c, &s, json!({"colors": colors}), None).await,
            422,
        )
        .await;
        assert_detail(&p, &needle.replace("\\\"", "\""));
    }
    let p = problem(
        render_5iy4(&c, &s, json!({"color_by": "residue"}), None).await,
        422,
    )
    .await;
    assert_detail(&p, r#"color_by: expected one of chain, got "residue""#);
}

#[tokio::test]
async fn atoms_are_centred_filtered_and_project_like_the_render() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let atoms = |opts: &'static str| {
        let form = reqwest::multipart::Form::new()
            .part(
                "structure",
                reqwest::multipart::Part::bytes(example_pdb().into_bytes()).file_name("5iy4.pdb"),
            )
            .text("options", opts);
        c.post(s.url("/v1/atoms")).multipart(form).send()
    };
    let r = atoms("{}").await.unwrap();
    assert_eq!(r.status(), 200);
    let a: serde_json::Value = r.json().await.unwrap();
    assert_eq!(a["format"], "prot2prot-atoms");
    let n = a["atoms"].as_u64().unwrap() as usize;
    let xyz: Vec<f64> = serde_json::from_value(a["xyz"].clone()).unwrap();
    assert_eq!(xyz.len(), 3 * n);
    assert_eq!(a["element"].as_array().unwrap().len(), n);
    for axis in 0..3 {
        let mean = xyz.iter().skip(axis).step_by(3).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "axis {axis} mean {mean}");
    }
    assert_eq!(a["camera"]["focal_px_at_1024"], 1418.5);

    // The render of the same upload draws every atom at a far distance, and
    // its fitted distance is where the atoms, projected with the camera
    // constants, just fill the image.
    let render = |vp: &str| {
        let form = reqwest::multipart::Form::new()
            .part(
                "structure",
                reqwest::multipart::Part::bytes(example_pdb().into_bytes()).file_name("5iy4.pdb"),
            )
            .text(
                "options",
                format!(r#"{{"output": "sketch", "size": 256, "viewport": {vp}}}"#),
            );
        c.post(s.url("/v1/render")).multipart(form).send()
    };
    let r = render(r#"{"dist": 1000}"#).await.unwrap();
    assert_eq!(r.headers()["x-atom-count"].to_str().unwrap(), n.to_string());
    let r = render(r#"{"fit": true}"#).await.unwrap();
    let vp: serde_json::Value =
        serde_json::from_str(r.headers()["x-viewport"].to_str().unwrap()).unwrap();
    let dist = vp["dist"].as_f64().unwrap();
    let f = 1418.5 * 256.0 / 1024.0;
    let radii: Vec<f64> = serde_json::from_value(a["radii"].clone()).unwrap();
    let element: Vec<usize> = serde_json::from_value(a["element"].clone()).unwrap();
    let extent = (0..n)
        .map(|i| {
            let (x, y, z) = (xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2] + dist);
            let r = radii[element[i]] / z * f;
            ((x / z * f).abs() + r).max((y / z * f).abs() + r)
        })
        .fold(0.0f64, f64::max);
    // Half the image less the fit margin (2%), within rounding of the distance.
    assert!((extent - 128.0 * 0.96).abs() < 0.5, "extent {extent} px");

    // Filters apply as in a render; a missing frame is named.
    let no_het: serde_json::Value = atoms(r#"{"chains": ["A"]}"#)
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(no_het["atoms"].as_u64().unwrap() < n as u64);
    let p = problem(atoms(r#"{"frame": 3}"#).await.unwrap(), 422).await;
    assert_detail(&p, "frame");
    let p = problem(c.get(s.url("/v1/atoms")).send().await.unwrap(), 422).await;
    assert_detail(&p, "pdb_id");
}

#[tokio::test]
async fn the_page_and_its_assets_are_served_with_etags() {
    let s = Server::start(&[]).await;
    let c = reqwest::Client::new();
    let r = c.get(s.url("/")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/html")
    );
    let etag = r.headers()["etag"].clone();
    let html = r.text().await.unwrap();
    for asset in ["/web/app.js", "/web/app.css"] {
        assert!(html.contains(asset), "{asset} not linked");
        let r = c.get(s.url(asset)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{asset}");
    }
    let r = c
        .get(s.url("/"))
        .header("if-none-match", etag)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 304);
    let p = problem(c.get(s.url("/web/secret.txt")).send().await.unwrap(), 404).await;
    assert_detail(&p, "/web/secret.txt");
}

#[tokio::test]
async fn binary_cif_uploads_render_and_ids_fetch_as_binary_cif_when_asked() {
    let bcif = std::fs::read(common::root().join("tests/data/1bd2.bcif")).unwrap();
    // A mirror serving 1BD2's BinaryCIF at /<id>.bcif.
    let body = bcif.clone();
    let app = axum::Router::new().route("/1BD2.bcif", get(move || async move { body }));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
    let cache = tempfile::tempdir().unwrap();
    let template = format!("http://{addr}/{{id}}.bcif");
    let s = Server::start(&[
        "--fetch-format",
        "bcif",
        "--pdb-mirror",
        &template,
        "--fetch-cache",
        cache.path().to_str().unwrap(),
    ])
    .await;
    let c = reqwest::Client::new();
    let r = c.get(s.url(ID_GET)).send().await.unwrap();
    assert_eq!(r.status(), 200);
    // The atoms of 1BD2 without waters, as from its mmCIF.
    assert_eq!(r.headers()["x-atom-count"], "6339");
    assert!(cache.path().join("1BD2.bcif").is_file());
    let form = reqwest::multipart::Form::new()
        .part(
            "structure",
            reqwest::multipart::Part::bytes(bcif).file_name("1bd2.bcif"),
        )
        .text(
            "options",
            r#"{"style": "test", "size": 256, "viewport": {"fit": true}}"#,
        );
    let r = c
        .post(s.url("/v1/render"))
        .multipart(form)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["x-atom-count"], "6339");
    assert_eq!(png_size(&r.bytes().await.unwrap()), (256, 256));
}

#[tokio::test]
async fn with_api_keys_v1_needs_a_bearer_key_and_keys_never_reach_the_log() {
    const KEY: &str = "lab-key-5f0c2a9e41d7";
    const WRONG: &str = "not-the-key-8c1e77aa";
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("keys");
    std::fs::write(
        &keys,
        format!("# render backend\n{KEY}\nsecond-key-0000000000\n"),
    )
    .unwrap();
    let log = dir.path().join("service.log");
    let s = Server::launch(
        &common::test_models(),
        &["--api-keys-file", keys.to_str().unwrap()],
        Some(("trace", &log)),
    )
    .await;
    let c = reqwest::Client::new();
    let sketch = || {
        c.post(s.url("/v1/render"))
            .json(&serde_json::json!({"structure": example_pdb(), "output": "sketch", "size": 64}))
    };

    let r = sketch().send().await.unwrap();
    // Refused before its body is read: the connection closes, and says so.
    assert_eq!(r.headers()["connection"], "close");
    assert_eq!(
        r.headers()["www-authenticate"],
        "Bearer realm=\"prot2prot\""
    );
    assert_detail(&problem(r, 401).await, "Authorization: Bearer");
    let r = sketch()
        .header("authorization", format!("Basic {KEY}"))
        .send()
        .await
        .unwrap();
    assert_detail(&problem(r, 401).await, "Bearer <key>");
    let r = sketch().bearer_auth(WRONG).send().await.unwrap();
    assert_detail(&problem(r, 403).await, "not one of");
    let r = sketch().bearer_auth(KEY).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let r = c
        .get(s.url("/v1/styles"))
        .bearer_auth("second-key-0000000000")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    problem(c.get(s.url("/v1/styles")).send().await.unwrap(), 401).await;
    problem(c.get(s.url("/v1/animations/x")).send().await.unwrap(), 401).await;

    // Probes, the spec, the page and (by default) metrics stay open.
    for path in ["/healthz", "/readyz", "/openapi.yaml", "/", "/metrics"] {
        let r = c.get(s.url(path)).send().await.unwrap();
        assert!(r.status().is_success(), "{path}: {}", r.status());
    }
    let m = metrics_text(&c, &s).await;
    assert_eq!(
        metric(&m, "prot2prot_auth_failures_total{reason=\"missing\"}"),
        3.0
    );
    assert_eq!(
        metric(&m, "prot2prot_auth_failures_total{reason=\"rejected\"}"),
        1.0
    );

    drop(s);
    let text = std::fs::read_to_string(&log).unwrap()
        + &std::fs::read_to_string(log.with_extension("err")).unwrap();
    assert!(
        text.contains("/v1/render"),
        "the request log is empty:\n{text}"
    );
    for k in [KEY, WRONG] {
        assert!(!text.contains(k), "key {k} appears in the log");
    }
}

#[tokio::test]
async fn a_bad_api_keys_file_is_a_start_up_error_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("keys");
    std::fs::write(&keys, "good-key-0123456789\nshort\n").unwrap();
    let out = Command::new(common::bin())
        .args(["serve", "--bind", "127.0.0.1:0", "--api-keys-file"])
        .arg(&keys)
        .args(["--models", common::test_models().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("line 2") && err.contains(keys.to_str().unwrap()),
        "{err}"
    );
}

#[tokio::test]
async fn an_unwritable_fetch_cache_degrades_readyz_and_fetches_still_serve() {
    // A cache path under a regular file cannot be created, even by root.
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, b"not a folder").unwrap();
    let cache = blocker.join("structures");
    let (mirror, hits) = mirror().await;
    let s = Server::start(&[
        "--pdb-mirror",
        &format!("{mirror}/ok/train/{{id_lower}}.cif.gz"),
        "--fetch-cache",
        cache.to_str().unwrap(),
    ])
    .await;
    let c = reqwest::Client::new();
    let ready = get_json(&c, &s, "/readyz").await;
    assert_eq!(ready["ready"], true);
    let degraded = ready["degraded"][0].as_str().unwrap();
    assert!(
        degraded.contains("fetch cache") && degraded.contains("structures"),
        "{degraded}"
    );
    for _ in 0..2 {
        let r = c.get(s.url(ID_GET)).send().await.unwrap();
        assert_eq!(r.status(), 200);
    }
    // Uncached: each request went to the mirror.
    assert_eq!(hits.load(Ordering::SeqCst), 2);
}

#[tokio::test]
async fn a_cache_that_stops_accepting_writes_is_reported_then_cleared() {
    let m = mirrored_server(&[]).await;
    let c = reqwest::Client::new();
    let ready = |c: &reqwest::Client| {
        let url = m.server.url("/readyz");
        let c = c.clone();
        async move {
            let v: serde_json::Value = c.get(url).send().await.unwrap().json().await.unwrap();
            v["degraded"].as_array().unwrap().len()
        }
    };
    assert_eq!(ready(&c).await, 0);
    // The folder becomes a file (as a full or remounted disk would refuse writes).
    let cache = m.cache.path().to_path_buf();
    std::fs::remove_dir_all(&cache).unwrap();
    std::fs::write(&cache, b"in the way").unwrap();
    let r = c.get(m.server.url(ID_GET)).send().await.unwrap();
    assert_eq!(r.status(), 200, "the fetch still serves");
    assert_eq!(ready(&c).await, 1);
    std::fs::remove_file(&cache).unwrap();
    std::fs::create_dir(&cache).unwrap();
    let other = ID_GET.replace("1BD2", "3KPR");
    assert_eq!(
        c.get(m.server.url(&other)).send().await.unwrap().status(),
        200
    );
    assert_eq!(ready(&c).await, 0, "a successful write clears it");
}

#[tokio::test]
async fn corrupt_models_or_a_missing_runtime_leave_probes_up_and_readyz_names_why() {
    // A corrupt model, or no ONNX Runtime library: the service starts (so
    // operators can ask it why), /healthz answers and /readyz says which
    // model or library and why.
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&common::test_models(), dir.path());
    let onnx = dir.path().join("test-unet.onnx");
    let mut bytes = std::fs::read(&onnx).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&onnx, bytes).unwrap();
    let good = common::test_models();
    for (models, extra, needles) in [
        (dir.path(), vec![], vec!["test-unet", "sha256"]),
        (
            good.as_path(),
            vec!["--ort-lib", "/nonexistent/libonnxruntime.so"],
            vec!["/nonexistent/libonnxruntime.so", "make setup"],
        ),
    ] {
        let s = Server::start_with(models, &extra).await;
        let p = problem(reqwest::get(s.url("/readyz")).await.unwrap(), 503).await;
        for n in needles {
            assert_detail(&p, n);
        }
        // Renders say the same instead of failing obscurely.
        let r = reqwest::Client::new()
            .post(s.url("/v1/render"))
            .json(&serde_json::json!({"structure": example_pdb(), "style": "test", "size": 64}))
            .send()
            .await
            .unwrap();
        assert!(
            r.status().is_client_error() || r.status() == 503,
            "{}",
            r.status()
        );
    }
}

#[tokio::test]
async fn slow_clients_are_cut_off_by_the_header_and_body_timeouts() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let s = Server::start(&[
        "--header-read-timeout-ms",
        "1000",
        "--body-read-timeout-ms",
        "1000",
    ])
    .await;
    let addr = s.base.trim_start_matches("http://").to_string();

    // Slowloris: a header line every 300 ms never completes the head.
    let mut c = tokio::net::TcpStream::connect(&addr).await.unwrap();
    c.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")
        .await
        .unwrap();
    let t = Instant::now();
    let mut buf = [0u8; 512];
    let closed_after = loop {
        if c.write_all(b"X-Slow: 1\r\n").await.is_err() {
            break t.elapsed();
        }
        match tokio::time::timeout(Duration::from_millis(300), c.read(&mut buf)).await {
            Ok(Ok(0)) | Ok(Err(_)) => break t.elapsed(),
            Ok(Ok(n)) => panic!("answered a request without a head: {:?}", &buf[..n]),
            Err(_) => assert!(
                t.elapsed() < Duration::from_secs(10),
                "still open after 10 s"
            ),
        }
    };
    assert!(
        closed_after >= Duration::from_millis(700),
        "{closed_after:?}"
    );

    // A body trickled at a byte per 200 ms: 408 problem+json.
    let mut c = tokio::net::TcpStream::connect(&addr).await.unwrap();
    c.write_all(
        b"POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n",
    )
    .await
    .unwrap();
    let mut answer = Vec::new();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(10) {
        let _ = c.write_all(b" ").await;
        match tokio::time::timeout(Duration::from_millis(200), c.read(&mut buf)).await {
            Ok(Ok(0)) => break,
            Ok(Ok(n)) => {
                answer.extend_from_slice(&buf[..n]);
                if answer.windows(4).any(|w| w == b"\r\n\r\n") && answer.ends_with(b"}") {
                    break;
                }
            }
            _ => {}
        }
    }
    let text = String::from_utf8_lossy(&answer);
    assert!(text.starts_with("HTTP/1.1 408"), "{text}");
    assert!(text.to_lowercase().contains("connection: close"), "{text}");
    assert!(
        text.contains("application/problem+json") && text.contains("1000 ms"),
        "{text}"
    );

    // Meanwhile and after, normal requests are served.
    assert_eq!(reqwest::get(s.url("/healthz")).await.unwrap().status(), 200);
}
