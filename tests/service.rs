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
        prot2prot::server::fetch::install_tls_provider();
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let models = common::test_models();
        let mut child = Command::new(common::bin())
            .arg("serve")
            .args(["--bind", &format!("127.0.0.1:{port}")])
            .args(["--models", models.to_str().unwrap()])
            .args(extra)
            .current_dir(common::root())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let base = format!("http://127.0.0.1:{port}");
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(30) {
            if let Ok(r) = reqwest::get(format!("{base}/healthz")).await {
                if r.status() == 200 {
                    return Server { child, base };
                }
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
async fn styles_readyz_and_metrics_report_openvino_f32_for_the_test_model() {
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
    // The test model records no bf16 tolerance: OpenVINO f32 serves it.
    assert_eq!(
        st["styles"][0]["models"][0]["backend"],
        serde_json::json!({"ep": "openvino", "precision": "f32"})
    );
    let ready = c.get(s.url("/readyz")).send().await.unwrap();
    assert_eq!(ready.status(), 200);
    let ready: serde_json::Value = ready.json().await.unwrap();
    let m0 = &ready["models"][0];
    assert_eq!(
        (m0["ep"].as_str(), m0["precision"].as_str()),
        (Some("openvino"), Some("f32")),
        "{ready}"
    );
    assert_eq!(m0["reference"]["passed"], true, "{ready}");
    assert!(
        m0["fallbacks"][0]
            .as_str()
            .unwrap()
            .contains("no bf16 tolerance"),
        "{ready}"
    );
    let m = metrics_text(&c, &s).await;
    assert!(
        m.contains(
            r#"prot2prot_model_backend_info{ep="openvino",model="test-unet",precision="f32"} 1"#
        ),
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
