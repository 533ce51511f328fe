//! `/v1/atoms`: the atoms of one frame as the camera sees them before any
//! rotation (centred on the frame's mean, as `Scene::build` centres them),
//! with element radii and the camera constants. The web page draws its
//! instant drag preview from this, once per structure and frame; scripts
//! can use it to choose a view. The same inputs and filters as a render.

use std::sync::Arc;

use axum::Json;
use axum::body::Bytes;
use axum::extract::{RawQuery, Request, State};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use sha2::{Digest, Sha256};

use super::Shared;
use super::fetch::StructureId;
use super::handlers::parse_post;
use super::options::{self, Job, Query, RenderOptions};
use super::problem::Problem;
use super::render::{self, Source};
use crate::geometry::{self, CLOSEST_Z, FOCAL_PX_AT_1024};
use crate::scene::centroid;
use crate::structure::{Element, Structure, inspect};
use crate::viewport::{DEFAULT_DIST, DIST_RANGE, FIT_MARGIN};

/// Positions are rounded to this many Å: far below a pixel at any size the
/// preview draws, and it keeps the JSON short.
const POSITION_STEP: f32 = 0.01;

/// Camera constants the page needs to project exactly as the sketch does.
#[derive(Serialize)]
struct Camera {
    focal_px_at_1024: f32,
    closest_z: f32,
    default_dist: f32,
    dist_range: [f32; 2],
    fit_margin: f32,
}

#[derive(Serialize)]
struct Atoms {
    format: &'static str,
    version: u32,
    source: String,
    frames: usize,
    frame: usize,
    atoms: usize,
    /// Distinct elements of the frame; `element[i]` indexes this list.
    elements: Vec<String>,
    /// Van der Waals radius (Å) per entry of `elements`.
    radii: Vec<f32>,
    element: Vec<u16>,
    /// x, y, z per atom in Å, centred on the frame's mean (model axes).
    xyz: Vec<f32>,
    /// The frame's chain ids after the filters, in file order.
    chains: Vec<String>,
    /// The frame's mean in the file's coordinates.
    centre: [f32; 3],
    camera: Camera,
    /// What was read and what the filters dropped.
    report: serde_json::Value,
}

fn atoms_of(structure: &Structure, frame: usize) -> Result<Atoms, Problem> {
    let f = structure.frame(frame)?;
    let c = centroid(&f.positions);
    let mut elements: Vec<Element> = Vec::new();
    let mut element = Vec::with_capacity(f.len());
    for e in &f.elements {
        let i = match elements.iter().position(|k| k == e) {
            Some(i) => i,
            None => {
                elements.push(*e);
                elements.len() - 1
            }
        };
        element.push(i as u16);
    }
    let round = |v: f32| (v / POSITION_STEP).round() * POSITION_STEP;
    let xyz = f
        .positions
        .iter()
        .flat_map(|p| {
            let q = *p - c;
            [round(q.x), round(q.y), round(q.z)]
        })
        .collect();
    let report = serde_json::to_value(inspect(structure))
        .map_err(|e| Problem::bad_request(format!("report: {e}")))?;
    Ok(Atoms {
        format: "prot2prot-atoms",
        version: 1,
        source: structure.source.clone(),
        frames: structure.frames.len(),
        frame,
        atoms: f.len(),
        radii: elements
            .iter()
            .map(|e| geometry::vdw_radius(e.as_str()))
            .collect(),
        elements: elements.iter().map(|e| e.as_str().to_string()).collect(),
        element,
        xyz,
        chains: f.chain_ids.clone(),
        centre: c.to_array(),
        camera: Camera {
            focal_px_at_1024: FOCAL_PX_AT_1024,
            closest_z: CLOSEST_Z,
            default_dist: DEFAULT_DIST,
            dist_range: [*DIST_RANGE.start(), *DIST_RANGE.end()],
            fit_margin: FIT_MARGIN,
        },
        report,
    })
}

async fn respond(state: Shared, source: Source, opts: RenderOptions) -> Result<Response, Problem> {
    let job: Job = opts.validate(state.config.max_size)?;
    let (name, bytes): (String, Bytes) = render::structure_bytes(&state, source).await?;
    let content: [u8; 32] = Sha256::digest(&bytes).into();
    let st = state.clone();
    let deadline = tokio::time::Instant::now() + state.config.deadline();
    let task = tokio::task::spawn_blocking(move || {
        let s: Arc<Structure> = render::load_structure(&st, &name, &bytes, content, &job)?;
        atoms_of(&s, job.frame)
    });
    match tokio::time::timeout_at(deadline, task).await {
        Ok(Ok(r)) => Ok(Json(r?).into_response()),
        Ok(Err(join)) => Err(Problem::internal(format!("atoms task failed: {join}"))),
        Err(_) => Err(Problem::deadline(state.config.deadline_ms)),
    }
}

/// `POST /v1/atoms`: multipart upload or JSON, as `POST /v1/render`.
pub async fn post(State(state): State<Shared>, req: Request) -> Response {
    let r = async {
        let (source, opts) = parse_post(&state, req).await?;
        respond(state, source, opts).await
    };
    r.await.into_response()
}

/// `GET /v1/atoms?pdb_id=…`: the same by ID.
pub async fn get(State(state): State<Shared>, RawQuery(query): RawQuery) -> Response {
    let r = async {
        let q: Query = options::parse_query(query.as_deref())?;
        let (id, opts) = q.into_parts();
        respond(state, Source::Id(StructureId::parse(&id)?), opts).await
    };
    r.await.into_response()
}
