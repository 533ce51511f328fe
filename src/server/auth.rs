//! Optional access control: with `--api-keys-file`, every `/v1/*` request
//! needs `Authorization: Bearer <key>`. Keys are kept only as SHA-256
//! digests and a presented key is compared with every one of them in
//! constant time, so neither timing nor memory dumps give a key away, and
//! no key is ever logged (the request log records method and path only).

use std::path::Path;

use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;

use super::Shared;
use super::problem::Problem;

/// Shorter keys are refused at start-up: guessable over a lab network.
pub const MIN_KEY_LEN: usize = 16;

/// The accepted keys, as digests.
pub struct ApiKeys(Vec<[u8; 32]>);

impl ApiKeys {
    /// Reads one key per line; blank lines and lines starting with `#` are
    /// skipped, surrounding whitespace is not part of a key.
    pub fn load(path: &Path) -> Result<ApiKeys, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("--api-keys-file {}: {e}", path.display()))?;
        ApiKeys::parse(&text).map_err(|e| format!("--api-keys-file {}: {e}", path.display()))
    }

    pub fn parse(text: &str) -> Result<ApiKeys, String> {
        let mut keys = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let key = line.trim();
            if key.is_empty() || key.starts_with('#') {
                continue;
            }
            if key.len() < MIN_KEY_LEN || key.chars().any(|c| !c.is_ascii_graphic()) {
                return Err(format!(
                    "line {}: a key must be at least {MIN_KEY_LEN} printable ASCII characters without spaces (got {} characters)",
                    i + 1,
                    key.chars().count()
                ));
            }
            keys.push(Sha256::digest(key.as_bytes()).into());
        }
        if keys.is_empty() {
            return Err("no keys in the file (one per line; # starts a comment)".into());
        }
        Ok(ApiKeys(keys))
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether `key` is one of the keys. Every digest is compared, whatever
    /// matches, so the time taken says nothing about which key (if any).
    pub fn accepts(&self, key: &str) -> bool {
        let d: [u8; 32] = Sha256::digest(key.as_bytes()).into();
        let mut any = subtle::Choice::from(0);
        for k in &self.0 {
            any |= k.ct_eq(&d);
        }
        any.into()
    }
}

fn unauthorized(detail: &str) -> Response {
    // `track` adds `Connection: close` to refusals.
    let mut r = Problem::new(
        StatusCode::UNAUTHORIZED,
        "unauthorized",
        "API key required",
        detail,
    )
    .into_response();
    r.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static("Bearer realm=\"prot2prot\""),
    );
    r
}

/// Middleware on the protected routes (a no-op when no keys are set).
pub async fn require_key(State(state): State<Shared>, req: Request, next: Next) -> Response {
    let Some(keys) = &state.api_keys else {
        return next.run(req).await;
    };
    let Some(refusal) = check(&state, keys, &req) else {
        return next.run(req).await;
    };
    // Read (and drop) the upload first, within the body limits: a client
    // still sending its file would otherwise meet a closed connection (a
    // broken pipe) instead of this answer.
    let limit = state.config.max_body_bytes;
    let _ = tokio::time::timeout(
        state.config.body_read_timeout(),
        axum::body::to_bytes(req.into_body(), limit),
    )
    .await;
    refusal
}

/// The refusal of a request without an accepted key, if it is refused.
fn check(state: &Shared, keys: &ApiKeys, req: &Request) -> Option<Response> {
    let failed = |reason: &str| {
        state
            .metrics
            .auth_failures
            .with_label_values(&[reason])
            .inc()
    };
    let Some(value) = req.headers().get(header::AUTHORIZATION) else {
        failed("missing");
        return Some(unauthorized(
            "send `Authorization: Bearer <key>`; this service requires an API key",
        ));
    };
    let token = value.to_str().ok().and_then(|v| {
        v.strip_prefix("Bearer ")
            .or_else(|| v.strip_prefix("bearer "))
    });
    let Some(token) = token else {
        failed("malformed");
        return Some(unauthorized(
            "the Authorization header must be `Bearer <key>`",
        ));
    };
    if keys.accepts(token.trim()) {
        return None;
    }
    failed("rejected");
    Some(
        Problem::new(
            StatusCode::FORBIDDEN,
            "forbidden",
            "API key not accepted",
            "the key is not one of this service's keys; ask its operator for one",
        )
        .into_response(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_skip_comments_and_compare() {
        let k =
            ApiKeys::parse("# lab keys\n\n  0123456789abcdef  \nsecond-key-for-ci-0001\n").unwrap();
        assert_eq!(k.len(), 2);
        assert!(k.accepts("0123456789abcdef"));
        assert!(k.accepts("second-key-for-ci-0001"));
        assert!(!k.accepts("0123456789abcdeF"));
        assert!(!k.accepts(""));
    }

    #[test]
    fn short_spaced_or_no_keys_are_refused_with_the_line() {
        let e = ApiKeys::parse("0123456789abcdef\nshort\n").err().unwrap();
        assert!(e.contains("line 2") && e.contains("16"), "{e}");
        let e = ApiKeys::parse("has a space in it ok\n").err().unwrap();
        assert!(e.contains("line 1"), "{e}");
        assert!(ApiKeys::parse("# nothing\n\n").is_err());
    }
}
