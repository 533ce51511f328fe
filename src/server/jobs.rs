//! Animation jobs: an animation is rendered in the background, one frame
//! per render-queue permit, so single renders queue between its frames
//! (the queue is FIFO) instead of waiting for the whole job. Jobs are kept
//! in memory with their progress and, once finished, their result, within
//! a byte and time budget.

use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::body::Bytes;
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::Shared;
use super::options::{Job as RenderJob, RenderOptions};
use super::problem::Problem;
use super::queue::Rejected;
use super::render::{self, Source};
use crate::animation::{self, AnimationSpec, encode::Format};
use crate::pipeline::RenderRequest;

/// `POST /v1/animations` JSON body: a structure (by ID or inline), the
/// render options of `/v1/render`, and the animation.
#[derive(Debug, Deserialize)]
pub struct AnimationRequest {
    pub pdb_id: Option<String>,
    pub structure: Option<String>,
    #[serde(default)]
    pub animation: AnimationSpec,
    #[serde(default)]
    pub format: Format,
    pub fps: Option<u32>,
    #[serde(flatten)]
    pub options: RenderOptions,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum State {
    Queued,
    Running,
    Done,
    Failed,
    Cancelled,
}

struct Progress {
    state: State,
    done: usize,
    total: usize,
    error: Option<Problem>,
    result: Option<Bytes>,
    started: Option<Instant>,
    finished: Option<Instant>,
}

pub struct AnimationJob {
    pub id: String,
    client: IpAddr,
    format: Format,
    cancel: AtomicBool,
    progress: Mutex<Progress>,
}

/// What `GET /v1/animations/{id}` answers.
#[derive(Serialize)]
pub struct Status {
    pub id: String,
    pub state: State,
    pub frames_done: usize,
    pub frames_total: usize,
    pub elapsed_s: f64,
    /// Remaining seconds at the rate so far (running jobs).
    pub eta_s: Option<f64>,
    pub media_type: &'static str,
    pub result: Option<String>,
    pub result_bytes: Option<usize>,
    pub error: Option<String>,
}

impl AnimationJob {
    fn lock(&self) -> std::sync::MutexGuard<'_, Progress> {
        self.progress.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn status(&self) -> Status {
        let p = self.lock();
        let elapsed = p.started.map_or(0.0, |s| {
            p.finished
                .unwrap_or_else(Instant::now)
                .duration_since(s)
                .as_secs_f64()
        });
        let eta = (p.state == State::Running && p.done > 0)
            .then(|| elapsed / p.done as f64 * (p.total - p.done) as f64);
        Status {
            id: self.id.clone(),
            state: p.state,
            frames_done: p.done,
            frames_total: p.total,
            elapsed_s: elapsed,
            eta_s: eta,
            media_type: self.format.media_type(),
            result: p
                .result
                .as_ref()
                .map(|_| format!("/v1/animations/{}/result", self.id)),
            result_bytes: p.result.as_ref().map(Bytes::len),
            error: p.error.as_ref().map(|e| e.detail.clone()),
        }
    }

    /// The finished file, or why there is none.
    pub fn result(&self) -> Result<(Bytes, &'static str, &'static str), Problem> {
        let p = self.lock();
        match (&p.result, p.state) {
            (Some(b), _) => Ok((b.clone(), self.format.media_type(), self.format.extension())),
            (None, State::Failed) => Err(p.error.clone().unwrap_or_else(|| {
                Problem::new(
                    StatusCode::CONFLICT,
                    "job-failed",
                    "Animation failed",
                    "no detail",
                )
            })),
            (None, state) => Err(Problem::new(
                StatusCode::CONFLICT,
                "job-not-done",
                "Animation not finished",
                format!(
                    "job {} is {state:?} ({} of {} frames); poll /v1/animations/{}",
                    self.id, p.done, p.total, self.id
                ),
            )
            .retry_after(1)),
        }
    }

    fn active(&self) -> bool {
        matches!(self.lock().state, State::Queued | State::Running)
    }
}

/// Limits on animation jobs (flags of the service).
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub max_frames: usize,
    pub max_pixels: u64,
    pub per_client: usize,
    pub result_bytes: usize,
    pub retention: Duration,
}

pub struct Jobs {
    map: Mutex<HashMap<String, Arc<AnimationJob>>>,
    counter: AtomicU64,
    limits: Limits,
}

fn limit(field: &str, detail: String) -> Problem {
    Problem::invalid_options(format!("{field}: {detail}"))
}

impl Jobs {
    pub fn new(limits: Limits) -> Jobs {
        Jobs {
            map: Mutex::new(HashMap::new()),
            counter: AtomicU64::new(0),
            limits,
        }
    }

    pub fn get(&self, id: &str) -> Result<Arc<AnimationJob>, Problem> {
        self.sweep();
        let map = self.map.lock().unwrap_or_else(|p| p.into_inner());
        map.get(id).cloned().ok_or_else(|| {
            Problem::new(
                StatusCode::NOT_FOUND,
                "no-such-job",
                "No such animation",
                format!("no animation {id:?} (unknown, deleted, or its result expired)"),
            )
        })
    }

    /// Cancels a job and forgets it (its result too).
    pub fn delete(&self, id: &str) -> Result<(), Problem> {
        let job = self.get(id)?;
        job.cancel.store(true, Ordering::SeqCst);
        {
            let mut p = job.lock();
            if matches!(p.state, State::Queued | State::Running) {
                p.state = State::Cancelled;
                p.finished = Some(Instant::now());
            }
            p.result = None;
        }
        self.map
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(id);
        Ok(())
    }

    /// Drops finished jobs past the retention time, then the oldest finished
    /// results while their bytes exceed the budget.
    fn sweep(&self) {
        let mut map = self.map.lock().unwrap_or_else(|p| p.into_inner());
        let now = Instant::now();
        map.retain(|_, j| {
            j.lock()
                .finished
                .is_none_or(|f| now.duration_since(f) < self.limits.retention)
        });
        let mut done: Vec<(Instant, String, usize)> = map
            .iter()
            .filter_map(|(id, j)| {
                let p = j.lock();
                Some((
                    p.finished?,
                    id.clone(),
                    p.result.as_ref().map_or(0, Bytes::len),
                ))
            })
            .collect();
        done.sort();
        let mut total: usize = done.iter().map(|d| d.2).sum();
        for (_, id, bytes) in done {
            if total <= self.limits.result_bytes {
                break;
            }
            map.remove(&id);
            total -= bytes;
        }
    }

    /// Checks the limits and registers a new job for `client`.
    fn admit(
        &self,
        client: IpAddr,
        spec: &AnimationSpec,
        size: u32,
        format: Format,
    ) -> Result<Arc<AnimationJob>, Problem> {
        let l = self.limits;
        if spec.frames > l.max_frames {
            return Err(limit(
                "animation.frames",
                format!(
                    "{} frames; this service allows at most {} (--max-animation-frames)",
                    spec.frames, l.max_frames
                ),
            ));
        }
        let pixels = u64::from(size) * u64::from(size) * spec.frames as u64;
        if pixels > l.max_pixels {
            return Err(limit(
                "size × size × animation.frames",
                format!(
                    "{pixels} pixels; this service allows at most {} (--max-animation-pixels)",
                    l.max_pixels
                ),
            ));
        }
        self.sweep();
        let mut map = self.map.lock().unwrap_or_else(|p| p.into_inner());
        let running = map
            .values()
            .filter(|j| j.client == client && j.active())
            .count();
        if running >= l.per_client {
            return Err(Problem::new(
                StatusCode::TOO_MANY_REQUESTS,
                "too-many-jobs",
                "Too many animations running",
                format!("{running} of your animations are unfinished; this service allows {} at once (--max-jobs-per-client)", l.per_client),
            )
            .retry_after(5));
        }
        let n = self.counter.fetch_add(1, Ordering::Relaxed);
        let id = hex::encode(&Sha256::digest(format!("{n}/{:?}", Instant::now()))[..8]);
        let job = Arc::new(AnimationJob {
            id: id.clone(),
            client,
            format,
            cancel: AtomicBool::new(false),
            progress: Mutex::new(Progress {
                state: State::Queued,
                done: 0,
                total: spec.frames,
                error: None,
                result: None,
                started: None,
                finished: None,
            }),
        });
        map.insert(id, job.clone());
        Ok(job)
    }
}

/// Validates the request, registers the job and starts it; returns it.
pub fn submit(
    state: &Shared,
    client: IpAddr,
    source: Source,
    req: AnimationRequest,
) -> Result<Arc<AnimationJob>, Problem> {
    let render_job = req.options.validate(state.config.max_size)?;
    animation::refuse_transparent(render_job.background)?;
    if render_job.quality.is_some() {
        return Err(limit(
            "quality",
            "applies to JPEG renders; animations are APNG, GIF, MP4 or a zip of PNG frames".into(),
        ));
    }
    req.animation.validate()?;
    let fps = req.fps.unwrap_or(animation::encode::DEFAULT_FPS);
    if !(1..=animation::encode::MAX_FPS).contains(&fps) {
        return Err(limit(
            "fps",
            format!(
                "must be between 1 and {}, got {fps}",
                animation::encode::MAX_FPS
            ),
        ));
    }
    // Fail fast on a style or size no model serves.
    state.models.find(&render_job.style, render_job.size)?;
    let job = state
        .jobs
        .admit(client, &req.animation, render_job.size, req.format)?;
    let (st, j) = (state.clone(), job.clone());
    tokio::spawn(async move {
        let outcome = run(&st, &j, source, render_job, req.animation, fps).await;
        let mut p = j.lock();
        if p.state != State::Cancelled {
            match outcome {
                Ok(bytes) => {
                    p.state = State::Done;
                    p.result = Some(bytes);
                }
                Err(e) => {
                    p.state = State::Failed;
                    p.error = Some(e);
                }
            }
            p.finished = Some(Instant::now());
        }
    });
    Ok(job)
}

fn internal(e: impl std::fmt::Display) -> Problem {
    Problem::new(
        StatusCode::INTERNAL_SERVER_ERROR,
        "internal",
        "Animation failed",
        e.to_string(),
    )
}

fn cancelled() -> Problem {
    Problem::new(
        StatusCode::CONFLICT,
        "cancelled",
        "Animation cancelled",
        "the job was cancelled",
    )
}

async fn run(
    state: &Shared,
    job: &Arc<AnimationJob>,
    source: Source,
    render_job: RenderJob,
    spec: AnimationSpec,
    fps: u32,
) -> Result<Bytes, Problem> {
    let (name, bytes) = render::structure_bytes(state, source).await?;
    let content: [u8; 32] = Sha256::digest(&bytes).into();
    let (st, rj) = (state.clone(), render_job.clone());
    let structure = tokio::task::spawn_blocking(move || {
        render::load_structure(&st, &name, &bytes, content, &rj)
    })
    .await
    .map_err(internal)??;
    let plan = Arc::new(spec.plan(&structure, &render_job.viewport)?);
    {
        let mut p = job.lock();
        p.state = State::Running;
        p.total = plan.len();
        p.started = Some(Instant::now());
    }
    let mut frames = Vec::with_capacity(plan.len());
    for k in 0..plan.len() {
        // One permit per frame: single renders waiting in the queue get
        // their turn between this job's frames.
        let permit = loop {
            if job.cancel.load(Ordering::SeqCst) {
                return Err(cancelled());
            }
            match state.queue.acquire(&state.metrics.queue_depth).await {
                Ok(p) => break p,
                Err(Rejected::Full { .. }) => tokio::time::sleep(Duration::from_millis(200)).await,
                Err(Rejected::Closed) => return Err(cancelled()),
            }
        };
        let (st, plan, s, rj) = (
            state.clone(),
            plan.clone(),
            structure.clone(),
            render_job.clone(),
        );
        let image = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            let req = RenderRequest {
                style: &rj.style,
                size: rj.size,
                viewport: plan[k].viewport,
                frame: plan[k].model,
                colorize: rj.colorize,
                selections: rj.selections.clone(),
                background: rj.background,
            };
            crate::pipeline::render(&s, &st.models, &req).map(|r| r.image)
        })
        .await
        .map_err(internal)??;
        frames.push(image);
        job.lock().done = k + 1;
    }
    let format = job.format;
    tokio::task::spawn_blocking(move || animation::encode::encode(&frames, format, fps))
        .await
        .map_err(internal)?
        .map(Bytes::from)
        .map_err(Problem::from)
}
