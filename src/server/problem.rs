//! RFC 9457 problem details: every error response is
//! `application/problem+json` with a specific title and an actionable
//! detail. Library errors map to statuses here, in one place.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use crate::error::{Error, ModelError, StructureError};

#[derive(Debug, Clone)]
pub struct Problem {
    pub status: StatusCode,
    /// Short, stable identifier of the problem kind (also the `type` path).
    pub slug: &'static str,
    pub title: &'static str,
    pub detail: String,
    pub retry_after_s: Option<u64>,
}

#[derive(Serialize)]
struct Body<'a> {
    #[serde(rename = "type")]
    kind: String,
    title: &'a str,
    status: u16,
    detail: &'a str,
}

impl Problem {
    pub fn new(
        status: StatusCode,
        slug: &'static str,
        title: &'static str,
        detail: impl Into<String>,
    ) -> Problem {
        Problem {
            status,
            slug,
            title,
            detail: detail.into(),
            retry_after_s: None,
        }
    }

    pub fn retry_after(mut self, seconds: u64) -> Problem {
        self.retry_after_s = Some(seconds);
        self
    }

    pub fn invalid_options(detail: impl Into<String>) -> Problem {
        Problem::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-options",
            "Invalid render options",
            detail,
        )
    }

    /// No format the client accepts (the Accept header) can carry the
    /// image.
    pub fn not_acceptable(detail: impl Into<String>) -> Problem {
        Problem::new(
            StatusCode::NOT_ACCEPTABLE,
            "not-acceptable",
            "No acceptable image format",
            detail,
        )
    }

    pub fn bad_request(detail: impl Into<String>) -> Problem {
        Problem::new(
            StatusCode::BAD_REQUEST,
            "bad-request",
            "Malformed request",
            detail,
        )
    }

    /// A failure of ours (a panicked task), never of the request.
    pub fn internal(detail: impl Into<String>) -> Problem {
        Problem::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Render failed",
            detail,
        )
    }

    /// The request's work did not finish within the service's deadline.
    pub fn deadline(deadline_ms: u64) -> Problem {
        Problem::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "deadline",
            "Render deadline exceeded",
            format!("not finished within {deadline_ms} ms; retry later"),
        )
        .retry_after(2)
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let body = serde_json::to_vec(&Body {
            kind: format!("/problems/{}", self.slug),
            title: self.title,
            status: self.status.as_u16(),
            detail: &self.detail,
        })
        .unwrap_or_default();
        let mut r = (self.status, body).into_response();
        r.headers_mut().insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        );
        if let Some(s) = self.retry_after_s {
            r.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        r
    }
}

impl From<StructureError> for Problem {
    fn from(e: StructureError) -> Problem {
        use StructureError as E;
        let detail = e.to_string();
        match e {
            E::TooLarge { .. } | E::TooManyAtoms { .. } | E::TooManyFrames { .. } => Problem::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                "structure-too-large",
                "Structure exceeds a limit",
                detail,
            ),
            E::FrameOutOfRange { .. } => Problem::invalid_options(detail),
            E::Io { .. } => Problem::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "storage",
                "Cannot read a stored structure",
                detail,
            ),
            _ => Problem::new(
                StatusCode::BAD_REQUEST,
                "unreadable-structure",
                "Unreadable structure",
                detail,
            ),
        }
    }
}

impl From<ModelError> for Problem {
    fn from(e: ModelError) -> Problem {
        let detail = e.to_string();
        match e {
            ModelError::UnknownStyle { .. } | ModelError::UnsupportedSize { .. } => {
                Problem::invalid_options(detail)
            }
            ModelError::NoModels { .. }
            | ModelError::Invalid { .. }
            | ModelError::Checksum { .. }
            | ModelError::SketchVersion { .. }
            | ModelError::ReferenceMismatch { .. }
            | ModelError::RuntimeNotFound { .. }
            | ModelError::Backend(_)
            | ModelError::Manifest { .. } => Problem::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "no-model",
                "No usable model for this request",
                detail,
            )
            .retry_after(60),
            ModelError::Runtime(_) => Problem::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "inference",
                "Inference failed",
                detail,
            ),
        }
    }
}

impl From<Error> for Problem {
    fn from(e: Error) -> Problem {
        match e {
            Error::Structure(s) => s.into(),
            Error::Model(m) => m.into(),
            Error::Viewport(v) => Problem::invalid_options(v.to_string()),
            Error::Options { .. } => Problem::invalid_options(e.to_string()),
            Error::Encode(m) => Problem::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "encode",
                "Image encoding failed",
                m,
            ),
        }
    }
}
